//! Bindings of `clothfold_core::cloth`: a simulation is described by a dict of plain values and
//! float64 / int64 arrays (built by `clothfold.sim`), converted by [`spec`], run with the GIL
//! released.

use clothfold_core::cloth::{
    grid as core_grid, simulate as core_simulate, simulate_many as core_many, Job, Plane, SimOutput,
};
use clothfold_core::Error;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::arrays::count;
use crate::errors::{to_py, IntoPy};

mod spec;

use spec::{cloth, job};

fn stack<'py>(py: Python<'py>, data: Vec<f64>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, data).reshape(shape)?.into_any())
}

fn output<'py>(py: Python<'py>, r: SimOutput, n: usize, k: usize) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let t = r.frames;
    d.set_item("times", PyArray1::from_vec(py, r.times))?;
    d.set_item("markers", stack(py, r.markers, &[t, k, 3])?)?;
    d.set_item(
        "positions",
        r.positions.map(|p| stack(py, p, &[t, n, 3])).transpose()?,
    )?;
    d.set_item(
        "velocities",
        r.velocities.map(|p| stack(py, p, &[t, n, 3])).transpose()?,
    )?;
    let flat =
        |v: &[nalgebra::Vector3<f64>]| v.iter().flat_map(|p| [p.x, p.y, p.z]).collect::<Vec<f64>>();
    d.set_item(
        "final_positions",
        stack(py, flat(&r.final_state.x), &[n, 3])?,
    )?;
    d.set_item(
        "final_velocities",
        stack(py, flat(&r.final_state.v), &[n, 3])?,
    )?;
    let s = PyDict::new(py);
    s.set_item("substeps", r.stats.substeps)?;
    s.set_item("max_strain", r.stats.max_strain)?;
    s.set_item("contacts", r.stats.contacts)?;
    s.set_item("self_contacts", r.stats.self_contacts)?;
    s.set_item("cg_iterations", r.stats.cg_iterations)?;
    s.set_item("wall_time", r.stats.wall_time)?;
    d.set_item("stats", s)?;
    Ok(d)
}

/// Runs one simulation described by `spec` (see `clothfold.sim`); returns a dict of arrays.
#[pyfunction]
fn simulate<'py>(py: Python<'py>, spec: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    let j = job(spec)?;
    let (n, k) = (j.cloth.mesh.len(), j.options.markers.len());
    let r = py
        .detach(|| core_simulate(&j.cloth, &j.scene, &j.grasps, &j.options))
        .py_err()?;
    output(py, r, n, k)
}

/// Runs independent simulations in parallel with the GIL released; raises the first failure.
#[pyfunction]
fn simulate_many<'py>(
    py: Python<'py>,
    specs: &Bound<'py, PyList>,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let jobs: Vec<Job> = specs.iter().map(|s| job(&s)).collect::<PyResult<_>>()?;
    let results = py.detach(|| core_many(&jobs));
    let mut out = Vec::with_capacity(jobs.len());
    for (j, r) in jobs.iter().zip(results) {
        out.push(output(
            py,
            r.py_err()?,
            j.cloth.mesh.len(),
            j.options.markers.len(),
        )?);
    }
    Ok(out)
}

/// Vertices `(nx ny, 3)` and triangles `(F, 3)` of a grid sheet.
#[pyfunction]
#[allow(clippy::type_complexity)]
fn cloth_grid<'py>(
    py: Python<'py>,
    width: f64,
    height: f64,
    nx: i64,
    ny: i64,
    origin: [f64; 3],
    plane: &str,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let (nx, ny) = (count("nx", nx)?, count("ny", ny)?);
    let (v, t) =
        core_grid(width, height, nx, ny, origin, Plane::parse(plane).py_err()?).py_err()?;
    let f = t.len() / 3;
    let t: Vec<i64> = t.into_iter().map(|i| i as i64).collect();
    Ok((
        stack(py, v, &[nx * ny, 3])?,
        PyArray1::from_vec(py, t).reshape([f, 3])?.into_any(),
    ))
}

/// The particle masses and springs the simulator builds for a cloth description: a dict with
/// `mass (N,)`, `pairs (S, 2)`, `rest (S,)`, `stiffness (S,)`, `damping (S,)`, `kinds (S,)`.
#[pyfunction]
fn cloth_springs<'py>(
    py: Python<'py>,
    cloth_spec: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = cloth_spec
        .cast::<PyDict>()
        .map_err(|_| to_py(Error::invalid("cloth", "must be a dict")))?;
    let c = cloth(d)?;
    let out = PyDict::new(py);
    let s = &c.springs;
    out.set_item("mass", PyArray1::from_vec(py, c.mesh.mass.clone()))?;
    let pairs: Vec<i64> = s.iter().flat_map(|x| [x.i as i64, x.j as i64]).collect();
    out.set_item(
        "pairs",
        PyArray1::from_vec(py, pairs).reshape([s.len(), 2])?,
    )?;
    out.set_item(
        "rest",
        PyArray1::from_vec(py, s.iter().map(|x| x.rest).collect()),
    )?;
    out.set_item(
        "stiffness",
        PyArray1::from_vec(py, s.iter().map(|x| x.stiffness).collect()),
    )?;
    out.set_item(
        "damping",
        PyArray1::from_vec(py, s.iter().map(|x| x.damping).collect()),
    )?;
    out.set_item(
        "kinds",
        PyArray1::from_vec(py, s.iter().map(|x| x.kind.code()).collect()),
    )?;
    Ok(out)
}

/// Adds this module's functions to `clothfold._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_many, m)?)?;
    m.add_function(wrap_pyfunction!(cloth_grid, m)?)?;
    m.add_function(wrap_pyfunction!(cloth_springs, m)?)?;
    Ok(())
}
