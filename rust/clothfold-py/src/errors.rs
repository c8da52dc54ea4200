//! The one place where core errors become Python exceptions.
//!
//! The exception classes are defined in Python (`clothfold.exceptions`), so users import them
//! from where they import everything else; each is built with the message and the name of the
//! argument at fault (or the frame, for simulation failures).

use clothfold_core::Error;
use pyo3::prelude::*;
use pyo3::IntoPyObjectExt;

/// Converts a core [`Error`] into the matching `clothfold.exceptions` instance.
pub fn to_py(err: Error) -> PyErr {
    Python::attach(|py| build(py, &err).unwrap_or_else(|e| e))
}

fn build(py: Python<'_>, err: &Error) -> PyResult<PyErr> {
    let module = py.import("clothfold.exceptions")?;
    let argument = err.argument().into_bound_py_any(py)?;
    let (class, detail) = match err {
        Error::Shape { .. } => ("ShapeError", argument),
        Error::NonFinite { .. } => ("NonFiniteError", argument),
        Error::Degenerate { .. } => ("DegenerateInputError", argument),
        Error::InvalidArgument { .. } => ("InvalidArgumentError", argument),
        Error::Simulation { frame, .. } => ("SimulationError", frame.into_bound_py_any(py)?),
    };
    let instance = module.getattr(class)?.call1((err.to_string(), detail))?;
    Ok(PyErr::from_value(instance))
}

/// `?`-friendly conversion of core results.
pub trait IntoPy<T> {
    /// Maps the error side through [`to_py`].
    fn py_err(self) -> PyResult<T>;
}

impl<T> IntoPy<T> for Result<T, Error> {
    fn py_err(self) -> PyResult<T> {
        self.map_err(to_py)
    }
}

/// Runs core `work` with the GIL released, mapping its error through [`to_py`] and any panic to
/// `clothfold.exceptions.InternalError`, so no panic reaches Python. Every binding calls the core
/// through here.
pub fn run<T, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce() -> Result<T, Error> + Send,
{
    let outcome = py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(work)));
    match outcome {
        Ok(result) => result.map_err(to_py),
        Err(payload) => Err(panic_to_py(py, payload.as_ref())),
    }
}

/// The text of a panic payload (a `&str` or a `String`, as `panic!` makes them).
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_owned()
    }
}

fn panic_to_py(py: Python<'_>, payload: &(dyn std::any::Any + Send)) -> PyErr {
    let message = format!(
        "internal error in the native core: {}",
        panic_message(payload)
    );
    let built = py
        .import("clothfold.exceptions")
        .and_then(|m| m.getattr("InternalError"))
        .and_then(|class| class.call1((message,)));
    match built {
        Ok(instance) => PyErr::from_value(instance),
        Err(e) => e,
    }
}

/// Panics inside [`run`] with `message`: lets the tests check that a core panic arrives in
/// Python as `InternalError` (private; not part of the API).
#[pyfunction]
pub fn _panic_probe(py: Python<'_>, message: String) -> PyResult<()> {
    run(py, move || -> Result<(), Error> { panic!("{message}") })
}
