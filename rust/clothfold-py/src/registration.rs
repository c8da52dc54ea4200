//! Bindings of `clothfold_core::registration`.

use clothfold_core::registration::{
    icp as core_icp, kabsch as core_kabsch, min_error, rewards as core_rewards,
    ring_permutations as core_ring, ErrorMethod, IcpOptions, Restarts, Rigid,
};
use clothfold_core::validate::{at_most, ArrayView, MAX_ITERATIONS, MAX_RESTARTS, MAX_RING};
use clothfold_core::Error;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::arrays::{count, Borrowed};
use crate::errors::{run, to_py, IntoPy};

/// The outcome of one ICP registration.
#[pyclass(name = "IcpResult", module = "clothfold._core", frozen)]
pub struct IcpResult {
    transform: [f64; 16],
    /// Mean nearest-neighbour distance after alignment (metres).
    #[pyo3(get)]
    mean_error: f64,
    /// Root-mean-square nearest-neighbour distance after alignment (metres).
    #[pyo3(get)]
    rmse: f64,
    /// Transform updates made by the winning start.
    #[pyo3(get)]
    iterations: usize,
    /// Whether the winning start met the tolerance.
    #[pyo3(get)]
    converged: bool,
    /// Index of the winning start (0: centroid alignment).
    #[pyo3(get)]
    start: usize,
}

#[pymethods]
impl IcpResult {
    /// The 4 × 4 homogeneous transform mapping source onto target.
    #[getter]
    fn transform<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        homogeneous(py, &self.transform)
    }

    fn __repr__(&self) -> String {
        format!(
            "IcpResult(mean_error={:.6e}, rmse={:.6e}, iterations={}, converged={}, start={})",
            self.mean_error, self.rmse, self.iterations, self.converged, self.start
        )
    }
}

fn homogeneous<'py>(py: Python<'py>, m: &[f64; 16]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_slice(py, m).reshape([4, 4])
}

fn options(max_iterations: i64, tolerance: f64, trim: f64, restarts: i64) -> PyResult<IcpOptions> {
    let restarts = match restarts {
        -1 => Restarts::Auto,
        -2 => Restarts::All,
        n => Restarts::Count(at_most("restarts", count("restarts", n)?, MAX_RESTARTS).py_err()?),
    };
    let max_iterations = count("max_iterations", max_iterations)?;
    Ok(IcpOptions {
        max_iterations: at_most("max_iterations", max_iterations, MAX_ITERATIONS).py_err()?,
        tolerance,
        trim,
        restarts,
    })
}

fn cloud(argument: &str, array: &Borrowed<'_>) -> PyResult<Vec<nalgebra::Point3<f64>>> {
    ArrayView::new(array.data(), array.shape())
        .cloud(argument, 0)
        .py_err()
}

/// Best rigid transform for labelled correspondences, as a 4 × 4 matrix.
#[pyfunction]
#[pyo3(signature = (source, target, weights=None))]
fn kabsch<'py>(
    py: Python<'py>,
    source: &Bound<'py, PyAny>,
    target: &Bound<'py, PyAny>,
    weights: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let src = cloud("source", &Borrowed::new("source", source)?)?;
    let dst = cloud("target", &Borrowed::new("target", target)?)?;
    let w = weights.map(|w| Borrowed::new("weights", w)).transpose()?;
    if let Some(w) = &w {
        if w.shape().len() != 1 {
            return Err(to_py(Error::shape(
                "weights",
                "(N,)",
                clothfold_core::validate::format_shape(w.shape()),
            )));
        }
    }
    let wd = w.as_ref().map(|w| w.data());
    let fit: Rigid = run(py, || core_kabsch(&src, &dst, wd))?;
    homogeneous(py, &fit.to_row_major())
}

/// Point-to-point ICP of `source` onto `target`; `restarts = -1` means "auto".
#[pyfunction]
#[pyo3(signature = (source, target, max_iterations, tolerance, trim, restarts))]
fn icp(
    py: Python<'_>,
    source: &Bound<'_, PyAny>,
    target: &Bound<'_, PyAny>,
    max_iterations: i64,
    tolerance: f64,
    trim: f64,
    restarts: i64,
) -> PyResult<IcpResult> {
    let src = cloud("source", &Borrowed::new("source", source)?)?;
    let dst = cloud("target", &Borrowed::new("target", target)?)?;
    let opts = options(max_iterations, tolerance, trim, restarts)?;
    let r = run(py, || core_icp(&src, &dst, &opts))?;
    Ok(IcpResult {
        transform: r.transform.to_row_major(),
        mean_error: r.mean_error,
        rmse: r.rmse,
        iterations: r.iterations,
        converged: r.converged,
        start: r.start,
    })
}

#[allow(clippy::too_many_arguments)]
fn method(
    name: &str,
    max_iterations: i64,
    tolerance: f64,
    trim: f64,
    restarts: i64,
    permutations: Option<PyReadonlyArray2<'_, i64>>,
    k: usize,
) -> PyResult<ErrorMethod> {
    match name {
        "icp" => Ok(ErrorMethod::Icp(options(
            max_iterations,
            tolerance,
            trim,
            restarts,
        )?)),
        "labelled" => {
            let perms = match permutations {
                None => vec![(0..k).collect()],
                Some(p) => {
                    let a = p.as_array();
                    let mut rows = Vec::with_capacity(a.nrows());
                    for row in a.rows() {
                        let r: Result<Vec<usize>, _> =
                            row.iter().map(|&v| usize::try_from(v)).collect();
                        rows.push(r.map_err(|_| {
                            to_py(Error::invalid("permutations", "entries must be >= 0"))
                        })?);
                    }
                    rows
                }
            };
            Ok(ErrorMethod::Labelled(perms))
        }
        other => Err(to_py(Error::invalid(
            "method",
            format!("must be 'icp' or 'labelled', got {other:?}"),
        ))),
    }
}

/// Smallest error between `final` (K, 3) and the training frames (S, K, 3), and its index.
#[pyfunction]
#[pyo3(signature = (training_finals, final_frame, method_name, max_iterations, tolerance, trim, restarts, permutations=None))]
#[allow(clippy::too_many_arguments)]
fn min_icp_error(
    py: Python<'_>,
    training_finals: &Bound<'_, PyAny>,
    final_frame: &Bound<'_, PyAny>,
    method_name: &str,
    max_iterations: i64,
    tolerance: f64,
    trim: f64,
    restarts: i64,
    permutations: Option<PyReadonlyArray2<'_, i64>>,
) -> PyResult<(f64, usize)> {
    let training = Borrowed::new("training_finals", training_finals)?;
    let (frames, s, k) = ArrayView::new(training.data(), training.shape())
        .clouds("training_finals")
        .py_err()?;
    let current = cloud("final", &Borrowed::new("final", final_frame)?)?;
    let m = method(
        method_name,
        max_iterations,
        tolerance,
        trim,
        restarts,
        permutations,
        k,
    )?;
    let r = run(py, || min_error(&frames, s, k, &current, &m))?;
    Ok((r.error, r.index))
}

/// Errors `(C,)` and the indices `(C,)` of the training frames that gave them.
type ErrorsAndIndices<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<i64>>);

/// Batch of [`min_icp_error`] over finals (C, K, 3), in parallel: (errors (C,), indices (C,)).
#[pyfunction]
#[pyo3(signature = (training_finals, finals, method_name, max_iterations, tolerance, trim, restarts, permutations=None))]
#[allow(clippy::too_many_arguments)]
fn min_errors<'py>(
    py: Python<'py>,
    training_finals: &Bound<'py, PyAny>,
    finals: &Bound<'py, PyAny>,
    method_name: &str,
    max_iterations: i64,
    tolerance: f64,
    trim: f64,
    restarts: i64,
    permutations: Option<PyReadonlyArray2<'py, i64>>,
) -> PyResult<ErrorsAndIndices<'py>> {
    let training = Borrowed::new("training_finals", training_finals)?;
    let (frames, s, k) = ArrayView::new(training.data(), training.shape())
        .clouds("training_finals")
        .py_err()?;
    let finals = Borrowed::new("finals", finals)?;
    let (currents, _, kc) = ArrayView::new(finals.data(), finals.shape())
        .clouds("finals")
        .py_err()?;
    if kc != k {
        return Err(to_py(Error::shape(
            "finals",
            format!("(C, {k}, 3) like training_finals"),
            clothfold_core::validate::format_shape(finals.shape()),
        )));
    }
    let m = method(
        method_name,
        max_iterations,
        tolerance,
        trim,
        restarts,
        permutations,
        k,
    )?;
    let r = run(py, || core_rewards(&frames, s, k, &currents, &m))?;
    let errors: Vec<f64> = r.iter().map(|m| m.error).collect();
    let indices: Vec<i64> = r.iter().map(|m| m.index as i64).collect();
    Ok((
        PyArray1::from_vec(py, errors),
        PyArray1::from_vec(py, indices),
    ))
}

/// Relabelings of a ring of `n` markers that map it onto itself, as rows of an (P, n) array.
#[pyfunction]
fn ring_permutations<'py>(
    py: Python<'py>,
    n: i64,
    corners: Vec<i64>,
) -> PyResult<Bound<'py, PyArray2<i64>>> {
    let n = at_most("n", count("n", n)?, MAX_RING).py_err()?;
    if n < 3 {
        return Err(to_py(Error::invalid("n", format!("must be >= 3, got {n}"))));
    }
    let mut cs = Vec::with_capacity(corners.len());
    for c in corners {
        let c = count("corners", c)?;
        if c >= n {
            return Err(to_py(Error::invalid(
                "corners",
                format!("index {c} is out of range for {n} markers"),
            )));
        }
        cs.push(c);
    }
    let rows: Vec<Vec<i64>> = run(py, || {
        Ok(core_ring(n, &cs)
            .into_iter()
            .map(|p| p.into_iter().map(|v| v as i64).collect())
            .collect())
    })?;
    PyArray2::from_vec2(py, &rows).map_err(|e| to_py(Error::invalid("corners", e.to_string())))
}

/// Adds this module's functions and classes to `clothfold._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<IcpResult>()?;
    m.add_function(wrap_pyfunction!(kabsch, m)?)?;
    m.add_function(wrap_pyfunction!(icp, m)?)?;
    m.add_function(wrap_pyfunction!(min_icp_error, m)?)?;
    m.add_function(wrap_pyfunction!(min_errors, m)?)?;
    m.add_function(wrap_pyfunction!(ring_permutations, m)?)?;
    Ok(())
}
