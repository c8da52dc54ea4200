//! Bindings of `clothfold_core::cloth`: a simulation is described by typed frozen objects
//! (`ClothSpec`, `SceneSpec` and its pieces, `GraspSpec`, `SimOptions`, built by
//! `clothfold.sim`), run with the GIL released, and returns a frozen `SimOutput`.

use clothfold_core::cloth::{
    grid as core_grid, simulate as core_simulate, simulate_many as core_many, Job, Plane,
};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;

use crate::arrays::count;
use crate::errors::{run, IntoPy};

mod output;
mod scene;
mod spec;

use output::SimOutput;
use scene::{AirSpec, ObstacleSpec, SceneSpec, TableSpec};
use spec::{ClothSpec, GraspSpec, SimOptions};

/// One run's description as `simulate_many` takes it.
type Run<'py> = (
    Bound<'py, ClothSpec>,
    Bound<'py, SceneSpec>,
    Vec<Bound<'py, GraspSpec>>,
    Bound<'py, SimOptions>,
);

fn job(run: &Run<'_>) -> Job {
    Job {
        cloth: run.0.get().cloth.clone(),
        scene: run.1.get().scene.clone(),
        grasps: run.2.iter().map(|g| g.get().grasp.clone()).collect(),
        options: run.3.get().options.clone(),
    }
}

/// Runs one simulation of `cloth` in `scene`, held by `grasps`, as `options` say.
#[pyfunction]
fn simulate(
    py: Python<'_>,
    cloth: Bound<'_, ClothSpec>,
    scene: Bound<'_, SceneSpec>,
    grasps: Vec<Bound<'_, GraspSpec>>,
    options: Bound<'_, SimOptions>,
) -> PyResult<SimOutput> {
    let j = job(&(cloth, scene, grasps, options));
    let (n, k) = (j.cloth.mesh.len(), j.options.markers.len());
    let r = run(py, || {
        core_simulate(&j.cloth, &j.scene, &j.grasps, &j.options)
    })?;
    SimOutput::new(py, r, n, k)
}

/// Runs independent simulations in parallel with the GIL released; raises the first failure.
#[pyfunction]
fn simulate_many(py: Python<'_>, runs: Vec<Run<'_>>) -> PyResult<Vec<SimOutput>> {
    let jobs: Vec<Job> = runs.iter().map(job).collect();
    let results = run(py, || Ok(core_many(&jobs)))?;
    let mut out = Vec::with_capacity(jobs.len());
    for (j, r) in jobs.iter().zip(results) {
        out.push(SimOutput::new(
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
    let plane = Plane::parse(plane).py_err()?;
    let (v, t) = run(py, || core_grid(width, height, nx, ny, origin, plane))?;
    let f = t.len() / 3;
    let t: Vec<i64> = t.into_iter().map(|i| i as i64).collect();
    Ok((
        PyArray1::from_vec(py, v).reshape([nx * ny, 3])?.into_any(),
        PyArray1::from_vec(py, t).reshape([f, 3])?.into_any(),
    ))
}

/// Adds this module's functions and classes to `clothfold._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<ClothSpec>()?;
    m.add_class::<TableSpec>()?;
    m.add_class::<AirSpec>()?;
    m.add_class::<ObstacleSpec>()?;
    m.add_class::<SceneSpec>()?;
    m.add_class::<GraspSpec>()?;
    m.add_class::<SimOptions>()?;
    m.add_class::<SimOutput>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_many, m)?)?;
    m.add_function(wrap_pyfunction!(cloth_grid, m)?)?;
    Ok(())
}
