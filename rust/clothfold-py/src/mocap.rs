//! Bindings of `clothfold_core::mocap`: labelling, edges, gap filling and the whole cleaning.

use clothfold_core::mocap::{
    clean as core_clean, fill_edges as core_fill_edges, fill_pca as core_fill_pca,
    fill_spline as core_fill_spline, fit_edge as core_fit_edge, towel_edges as core_towel_edges,
    track_markers as core_track, visible_cameras as core_visible, CleanOptions, FillMethod, Layout,
    PcaOptions, SplineOptions, TrackingOptions,
};
use clothfold_core::validate::{format_shape, ArrayView};
use clothfold_core::Error;
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::arrays::{count, Borrowed};
use crate::errors::{run, to_py, IntoPy};

type F64Array<'py> = Bound<'py, PyArrayDyn<f64>>;
type I64Array<'py> = Bound<'py, PyArrayDyn<i64>>;
type U8Array<'py> = Bound<'py, PyArrayDyn<u8>>;

fn f64_array<'py>(py: Python<'py>, v: Vec<f64>, shape: &[usize]) -> PyResult<F64Array<'py>> {
    PyArray1::from_vec(py, v).reshape(shape.to_vec())
}

fn i64_array<'py>(py: Python<'py>, v: Vec<i64>, shape: &[usize]) -> PyResult<I64Array<'py>> {
    PyArray1::from_vec(py, v).reshape(shape.to_vec())
}

fn u8_array<'py>(py: Python<'py>, v: Vec<u8>, shape: &[usize]) -> PyResult<U8Array<'py>> {
    PyArray1::from_vec(py, v).reshape(shape.to_vec())
}

/// `(T, K, 3)` points: returns `(T, K)`.
fn stack_shape(argument: &str, shape: &[usize]) -> PyResult<(usize, usize)> {
    clothfold_core::validate::shape(argument, shape, &[None, None, Some(3)], "(T, K, 3)")
        .py_err()?;
    Ok((shape[0], shape[1]))
}

fn times_1d(times: &Borrowed<'_>) -> PyResult<()> {
    clothfold_core::validate::shape("times", times.shape(), &[None], "(T,)").py_err()
}

fn methods_vec(methods: &PyReadonlyArrayDyn<'_, u8>, t: usize, k: usize) -> PyResult<Vec<u8>> {
    if methods.shape() != [t, k] {
        return Err(to_py(Error::shape(
            "methods",
            format!("({t}, {k})"),
            format_shape(methods.shape()),
        )));
    }
    let v: Vec<u8> = methods.as_array().iter().copied().collect();
    if let Some(i) = v.iter().position(|&m| m > FillMethod::Missing as u8) {
        return Err(to_py(Error::invalid(
            "methods",
            format!("invalid method code {} at flat index {i}", v[i]),
        )));
    }
    Ok(v)
}

/// Labels raw points (T, P, 3) as K markers: (points (T, K, 3), source (T, K), ghosts (T,)).
#[pyfunction]
#[pyo3(signature = (points, n_markers, max_jump, gate_growth, max_gate, predict_velocity))]
fn track_markers<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    n_markers: i64,
    max_jump: f64,
    gate_growth: f64,
    max_gate: f64,
    predict_velocity: bool,
) -> PyResult<(F64Array<'py>, I64Array<'py>, I64Array<'py>)> {
    let raw = Borrowed::new("points", points)?;
    let (t, p) = stack_shape("points", raw.shape())?;
    let k = count("n_markers", n_markers)?;
    let opts = TrackingOptions {
        max_jump,
        gate_growth,
        max_gate,
        predict_velocity,
    };
    let data = raw.data();
    let r = run(py, || core_track(data, t, p, k, &opts))?;
    let ghosts: Vec<i64> = r.ghosts.iter().map(|&g| i64::from(g)).collect();
    Ok((
        f64_array(py, r.points, &[t, k, 3])?,
        i64_array(py, r.source, &[t, k])?,
        i64_array(py, ghosts, &[t])?,
    ))
}

/// Ring order and corners of a towel's markers from one complete frame (K, 3).
#[pyfunction]
fn towel_edges(frame: &Bound<'_, PyAny>) -> PyResult<(Vec<usize>, Vec<usize>)> {
    let f = Borrowed::new("frame", frame)?;
    let pts = ArrayView::new(f.data(), f.shape())
        .cloud("frame", 0)
        .py_err()?;
    let layout = run(frame.py(), || core_towel_edges(&pts))?;
    Ok((layout.order, layout.corners.to_vec()))
}

fn corners4(corners: &[usize]) -> PyResult<[usize; 4]> {
    if corners.len() != 4 {
        return Err(to_py(Error::invalid(
            "corners",
            format!("must hold 4 ring positions, got {}", corners.len()),
        )));
    }
    Ok([corners[0], corners[1], corners[2], corners[3]])
}

/// The paper's per-edge reconstruction: (points, methods, failures, attempts).
#[pyfunction]
#[pyo3(signature = (points, methods, corners, min_points, max_extrapolation))]
fn fill_edges<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    methods: PyReadonlyArrayDyn<'py, u8>,
    corners: Vec<usize>,
    min_points: i64,
    max_extrapolation: i64,
) -> PyResult<(F64Array<'py>, U8Array<'py>, usize, usize)> {
    let p = Borrowed::new("points", points)?;
    let (t, k) = stack_shape("points", p.shape())?;
    let mut m = methods_vec(&methods, t, k)?;
    let mut v = p.data().to_vec();
    let c = corners4(&corners)?;
    let n = count("min_edge_points", min_points)?;
    let x = count("max_extrapolation", max_extrapolation)?;
    let r = run(py, || core_fill_edges(&mut v, &mut m, t, k, &c, n, x))?;
    Ok((
        f64_array(py, v, &[t, k, 3])?,
        u8_array(py, m, &[t, k])?,
        r.failures,
        r.attempts,
    ))
}

/// Temporal polynomial fill: (points, methods, filled).
#[pyfunction]
#[pyo3(signature = (times, points, methods, degree, context, max_gap))]
#[allow(clippy::too_many_arguments)]
fn fill_spline<'py>(
    py: Python<'py>,
    times: &Bound<'py, PyAny>,
    points: &Bound<'py, PyAny>,
    methods: PyReadonlyArrayDyn<'py, u8>,
    degree: i64,
    context: i64,
    max_gap: i64,
) -> PyResult<(F64Array<'py>, U8Array<'py>, usize)> {
    let tm = Borrowed::new("times", times)?;
    times_1d(&tm)?;
    let p = Borrowed::new("points", points)?;
    let (t, k) = stack_shape("points", p.shape())?;
    if tm.shape()[0] != t {
        return Err(to_py(Error::shape(
            "points",
            format!("({}, K, 3) matching times", tm.shape()[0]),
            format_shape(p.shape()),
        )));
    }
    let mut m = methods_vec(&methods, t, k)?;
    let opts = SplineOptions {
        degree: count("degree", degree)?,
        context: count("context", context)?,
        max_gap: count("max_gap", max_gap)?,
    };
    let mut v = p.data().to_vec();
    let times = tm.data();
    let n = run(py, || core_fill_spline(times, &mut v, &mut m, k, &opts))?;
    Ok((f64_array(py, v, &[t, k, 3])?, u8_array(py, m, &[t, k])?, n))
}

/// PCA fill from the other markers: (points, methods, filled).
#[pyfunction]
#[pyo3(signature = (points, methods, variance, max_gap, window, min_complete))]
fn fill_pca<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    methods: PyReadonlyArrayDyn<'py, u8>,
    variance: f64,
    max_gap: i64,
    window: i64,
    min_complete: i64,
) -> PyResult<(F64Array<'py>, U8Array<'py>, usize)> {
    let p = Borrowed::new("points", points)?;
    let (t, k) = stack_shape("points", p.shape())?;
    let mut m = methods_vec(&methods, t, k)?;
    let opts = PcaOptions {
        variance,
        max_gap: count("max_gap", max_gap)?,
        window: count("window", window)?,
        min_complete: count("min_complete", min_complete)?,
    };
    let mut v = p.data().to_vec();
    let n = run(py, || core_fill_pca(&mut v, &mut m, t, k, &opts))?;
    Ok((f64_array(py, v, &[t, k, 3])?, u8_array(py, m, &[t, k])?, n))
}

/// Result of [`clean`]: points, methods, source, ghosts, order, corners (empty for a free
/// layout), edge failures and edge attempts.
type CleanTuple<'py> = (
    F64Array<'py>,
    U8Array<'py>,
    I64Array<'py>,
    I64Array<'py>,
    Vec<usize>,
    Vec<usize>,
    usize,
    usize,
);

/// The whole cleaning of raw points (T, P, 3) at times (T,).
#[pyfunction]
#[pyo3(signature = (times, points, n_markers, max_jump, gate_growth, max_gate, predict_velocity, layout, corners, methods, min_edge_points, max_extrapolation, degree, context, spline_max_gap, max_gap, pca_variance, pca_window, pca_min_complete))]
#[allow(clippy::too_many_arguments)]
fn clean<'py>(
    py: Python<'py>,
    times: &Bound<'py, PyAny>,
    points: &Bound<'py, PyAny>,
    n_markers: i64,
    max_jump: f64,
    gate_growth: f64,
    max_gate: f64,
    predict_velocity: bool,
    layout: &str,
    corners: Option<Vec<usize>>,
    methods: Vec<String>,
    min_edge_points: i64,
    max_extrapolation: i64,
    degree: i64,
    context: i64,
    spline_max_gap: i64,
    max_gap: i64,
    pca_variance: f64,
    pca_window: i64,
    pca_min_complete: i64,
) -> PyResult<CleanTuple<'py>> {
    let tm = Borrowed::new("times", times)?;
    times_1d(&tm)?;
    let raw = Borrowed::new("points", points)?;
    let (t, p) = stack_shape("points", raw.shape())?;
    if tm.shape()[0] != t {
        return Err(to_py(Error::shape(
            "points",
            format!("({}, P, 3) matching times", tm.shape()[0]),
            format_shape(raw.shape()),
        )));
    }
    let layout = match layout {
        "towel" => Layout::Towel {
            corners: corners.as_deref().map(corners4).transpose()?,
        },
        "free" => Layout::Free,
        other => {
            return Err(to_py(Error::invalid(
                "layout",
                format!("must be 'towel' or 'free', got {other:?}"),
            )))
        }
    };
    let methods: Vec<FillMethod> = methods
        .iter()
        .map(|m| FillMethod::parse_fill(m))
        .collect::<Result<_, _>>()
        .py_err()?;
    let max_gap = count("max_gap", max_gap)?;
    let opts = CleanOptions {
        n_markers: count("n_markers", n_markers)?,
        tracking: TrackingOptions {
            max_jump,
            gate_growth,
            max_gate,
            predict_velocity,
        },
        layout,
        methods,
        min_edge_points: count("min_edge_points", min_edge_points)?,
        max_extrapolation: count("max_extrapolation", max_extrapolation)?,
        spline: SplineOptions {
            degree: count("degree", degree)?,
            context: count("context", context)?,
            max_gap: count("spline_max_gap", spline_max_gap)?,
        },
        pca: PcaOptions {
            variance: pca_variance,
            max_gap,
            window: count("pca_window", pca_window)?,
            min_complete: count("pca_min_complete", pca_min_complete)?,
        },
    };
    let k = opts.n_markers;
    let (times, data) = (tm.data(), raw.data());
    let r = run(py, || core_clean(times, data, p, &opts))?;
    let ghosts: Vec<i64> = r.ghosts.iter().map(|&g| i64::from(g)).collect();
    Ok((
        f64_array(py, r.points, &[t, k, 3])?,
        u8_array(py, r.methods, &[t, k])?,
        i64_array(py, r.source, &[t, k])?,
        i64_array(py, ghosts, &[t])?,
        r.order,
        r.corners.map(|c| c.to_vec()).unwrap_or_default(),
        r.edge_failures,
        r.edge_attempts,
    ))
}

/// (T, K, C) mask: which cameras (C, 3) see each marker (T, K, 3) past the mesh vertices (T, N, 3) / triangles (F, 3).
#[pyfunction]
fn visible_cameras<'py>(
    py: Python<'py>,
    markers: &Bound<'py, PyAny>,
    cameras: &Bound<'py, PyAny>,
    vertices: &Bound<'py, PyAny>,
    triangles: PyReadonlyArrayDyn<'py, i64>,
    clearance: f64,
) -> PyResult<Bound<'py, PyArrayDyn<bool>>> {
    let mk = Borrowed::new("markers", markers)?;
    let (t, k) = stack_shape("markers", mk.shape())?;
    let cam = Borrowed::new("cameras", cameras)?;
    clothfold_core::validate::shape("cameras", cam.shape(), &[None, Some(3)], "(C, 3)").py_err()?;
    let vx = Borrowed::new("vertices", vertices)?;
    let (tv, nv) = stack_shape("vertices", vx.shape())?;
    if tv != t {
        return Err(to_py(Error::shape(
            "vertices",
            format!("({t}, N, 3) matching markers"),
            format_shape(vx.shape()),
        )));
    }
    if triangles.shape().len() != 2 || triangles.shape()[1] != 3 {
        return Err(to_py(Error::shape(
            "triangles",
            "(F, 3)",
            format_shape(triangles.shape()),
        )));
    }
    let tris: Vec<usize> = triangles
        .as_array()
        .iter()
        .map(|&i| usize::try_from(i))
        .collect::<Result<_, _>>()
        .map_err(|_| to_py(Error::invalid("triangles", "vertex indices must be >= 0")))?;
    let (m, c, v) = (mk.data(), cam.data(), vx.data());
    let counts = run(py, || core_visible(m, t, k, c, v, nv, &tris, clearance))?;
    let n_cam = cam.shape()[0];
    PyArray1::from_vec(py, counts).reshape(vec![t, k, n_cam])
}

/// Plane, 2-D coordinates and cubics of one edge's present markers (n, 3) at `positions` (n,):
/// (centre (3,), axes (3, 3) rows along/across/normal, flat (n, 2), (x0, h), curve (4,),
/// offset (4,)), or None when the fit fails.
type EdgeFitTuple<'py> = (
    Vec<f64>,
    Vec<Vec<f64>>,
    Vec<[f64; 2]>,
    (f64, f64),
    Vec<f64>,
    Vec<f64>,
);

/// The paper's fit of one edge, for figures: see [`clothfold_core::mocap::fit_edge`].
#[pyfunction]
fn fit_edge<'py>(
    points: &Bound<'py, PyAny>,
    positions: Vec<usize>,
    min_points: i64,
) -> PyResult<Option<EdgeFitTuple<'py>>> {
    let p = Borrowed::new("points", points)?;
    let pts = ArrayView::new(p.data(), p.shape())
        .cloud("points", 0)
        .py_err()?;
    if positions.len() != pts.len() || positions.windows(2).any(|w| w[1] <= w[0]) {
        return Err(to_py(Error::invalid(
            "positions",
            "must be increasing, one per point",
        )));
    }
    let present: Vec<(usize, nalgebra::Vector3<f64>)> = positions
        .iter()
        .zip(&pts)
        .map(|(&j, q)| (j, q.coords))
        .collect();
    let n = count("min_points", min_points)?;
    let fit = run(points.py(), || Ok(core_fit_edge(&present, n)))?;
    Ok(fit.map(|f| {
        (
            f.centre.iter().copied().collect(),
            f.axes.iter().map(|a| a.iter().copied().collect()).collect(),
            f.flat,
            f.x_scale,
            f.curve,
            f.offset,
        )
    }))
}

/// Adds this module's functions to `clothfold._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(track_markers, m)?)?;
    m.add_function(wrap_pyfunction!(towel_edges, m)?)?;
    m.add_function(wrap_pyfunction!(fill_edges, m)?)?;
    m.add_function(wrap_pyfunction!(fill_spline, m)?)?;
    m.add_function(wrap_pyfunction!(fill_pca, m)?)?;
    m.add_function(wrap_pyfunction!(clean, m)?)?;
    m.add_function(wrap_pyfunction!(visible_cameras, m)?)?;
    m.add_function(wrap_pyfunction!(fit_edge, m)?)?;
    Ok(())
}
