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
