//! Bindings of `clothfold_core::trajectory`: resampling and the fixed-length layout.

use clothfold_core::trajectory::{
    resample as core_resample, resample_at as core_resample_at, to_fixed as core_to_fixed,
    Interpolation,
};
use clothfold_core::validate::format_shape;
use clothfold_core::Error;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;

use crate::arrays::{count, Borrowed};
use crate::errors::{run, IntoPy};

/// Times (T,) and values (T, D): returns D.
fn series(times: &Borrowed<'_>, values: &Borrowed<'_>) -> PyResult<usize> {
    clothfold_core::validate::shape("times", times.shape(), &[None], "(T,)").py_err()?;
    let t = times.shape()[0];
    clothfold_core::validate::shape("values", values.shape(), &[Some(t), None], "(T, D)")
        .map_err(|_| {
            Error::shape(
                "values",
                format!("({t}, D) matching times"),
                format_shape(values.shape()),
            )
        })
        .py_err()?;
    Ok(values.shape()[1])
}

/// Values (T, D) interpolated at new times (M,): (M, D).
#[pyfunction]
fn resample_at<'py>(
    py: Python<'py>,
    times: &Bound<'py, PyAny>,
    values: &Bound<'py, PyAny>,
    new_times: &Bound<'py, PyAny>,
    method: &str,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (tm, v) = (
        Borrowed::new("times", times)?,
        Borrowed::new("values", values)?,
    );
    let d = series(&tm, &v)?;
    let nt = Borrowed::new("new_times", new_times)?;
    clothfold_core::validate::shape("new_times", nt.shape(), &[None], "(M,)").py_err()?;
    clothfold_core::validate::elements("new_times", nt.shape()[0], d).py_err()?;
    let m = Interpolation::parse(method).py_err()?;
    let (a, b, c) = (tm.data(), v.data(), nt.data());
    let out = run(py, || core_resample_at(a, b, d, c, m))?;
    PyArray1::from_vec(py, out).reshape([nt.shape()[0], d])
}

/// New times (M,) and values (M, D).
type TimesAndValues<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);

/// Values (T, D) resampled at `rate` Hz: (new times (M,), values (M, D)).
#[pyfunction]
fn resample<'py>(
    py: Python<'py>,
    times: &Bound<'py, PyAny>,
    values: &Bound<'py, PyAny>,
    rate: f64,
    method: &str,
) -> PyResult<TimesAndValues<'py>> {
    let (tm, v) = (
        Borrowed::new("times", times)?,
        Borrowed::new("values", values)?,
    );
    let d = series(&tm, &v)?;
    let m = Interpolation::parse(method).py_err()?;
    let (a, b) = (tm.data(), v.data());
    let (nt, out) = run(py, || core_resample(a, b, d, rate, m))?;
    let n = nt.len();
    Ok((
        PyArray1::from_vec(py, nt),
        PyArray1::from_vec(py, out).reshape([n, d])?,
    ))
}

/// The paper's fixed layout of values (T, D): (n, 1 + D), rows `[t, v…]`.
#[pyfunction]
fn to_fixed<'py>(
    py: Python<'py>,
    times: &Bound<'py, PyAny>,
    values: &Bound<'py, PyAny>,
    n: i64,
    method: &str,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (tm, v) = (
        Borrowed::new("times", times)?,
        Borrowed::new("values", values)?,
    );
    let d = series(&tm, &v)?;
    let n = count("n", n)?;
    let m = Interpolation::parse(method).py_err()?;
    let (a, b) = (tm.data(), v.data());
    let out = run(py, || core_to_fixed(a, b, d, n, m))?;
    PyArray1::from_vec(py, out).reshape([n, d + 1])
}

/// Adds this module's functions to `clothfold._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(resample_at, m)?)?;
    m.add_function(wrap_pyfunction!(resample, m)?)?;
    m.add_function(wrap_pyfunction!(to_fixed, m)?)?;
    Ok(())
}
