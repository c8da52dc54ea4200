//! The native module `clothfold._core`: array conversion, GIL release and error mapping around
//! `clothfold-core`. No numerics live here.

use pyo3::prelude::*;

mod arrays;
mod errors;
mod mocap;
mod registration;
mod sim;
mod trajectory;

/// The module's functions and classes, one `register` per concern.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    registration::register(m)?;
    mocap::register(m)?;
    trajectory::register(m)?;
    sim::register(m)?;
    m.add_function(wrap_pyfunction!(errors::_panic_probe, m)?)?;
    Ok(())
}
