//! The outcome of one run, `clothfold._core.SimOutput`: a frozen object whose getters return the
//! float64 arrays (built once, when the run returns) and the run's figures.

use clothfold_core::cloth::SimOutput as CoreOutput;
use nalgebra::Vector3;
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::prelude::*;

/// What one simulation produces: frames, markers, optional trajectories, final state, figures.
#[pyclass(name = "SimOutput", module = "clothfold._core", frozen)]
pub struct SimOutput {
    times: Py<PyArray1<f64>>,
    markers: Py<PyArray3<f64>>,
    positions: Option<Py<PyArray3<f64>>>,
    velocities: Option<Py<PyArray3<f64>>>,
    final_positions: Py<PyArray2<f64>>,
    final_velocities: Py<PyArray2<f64>>,
    /// Substeps taken in all.
    #[pyo3(get)]
    substeps: usize,
    /// Largest structural-spring strain at any output frame.
    #[pyo3(get)]
    max_strain: f64,
    /// Particles touching the table or an obstacle at the last frame.
    #[pyo3(get)]
    contacts: usize,
    /// Particle-triangle self-contacts at the last frame.
    #[pyo3(get)]
    self_contacts: usize,
    /// Conjugate-gradient iterations in all (implicit Euler; else 0).
    #[pyo3(get)]
    cg_iterations: usize,
    /// Wall-clock seconds of the run.
    #[pyo3(get)]
    wall_time: f64,
}

fn frames(py: Python<'_>, data: Vec<f64>, t: usize, n: usize) -> PyResult<Py<PyArray3<f64>>> {
    Ok(PyArray1::from_vec(py, data).reshape([t, n, 3])?.unbind())
}

fn state(py: Python<'_>, v: &[Vector3<f64>]) -> PyResult<Py<PyArray2<f64>>> {
    let flat: Vec<f64> = v.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
    Ok(PyArray1::from_vec(py, flat).reshape([v.len(), 3])?.unbind())
}

impl SimOutput {
    /// Converts a core run of `n` particles and `k` markers.
    pub(super) fn new(py: Python<'_>, r: CoreOutput, n: usize, k: usize) -> PyResult<Self> {
        let t = r.frames;
        Ok(Self {
            times: PyArray1::from_vec(py, r.times).unbind(),
            markers: frames(py, r.markers, t, k)?,
            positions: r.positions.map(|p| frames(py, p, t, n)).transpose()?,
            velocities: r.velocities.map(|p| frames(py, p, t, n)).transpose()?,
            final_positions: state(py, &r.final_state.x)?,
            final_velocities: state(py, &r.final_state.v)?,
            substeps: r.stats.substeps,
            max_strain: r.stats.max_strain,
            contacts: r.stats.contacts,
            self_contacts: r.stats.self_contacts,
            cg_iterations: r.stats.cg_iterations,
            wall_time: r.stats.wall_time,
        })
    }
}

#[pymethods]
impl SimOutput {
    /// `(T,)` frame times from 0 (s).
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.times.bind(py).clone()
    }

    /// `(T, K, 3)` marker positions.
    #[getter]
    fn markers<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        self.markers.bind(py).clone()
    }

    /// `(T, N, 3)` particle positions if recorded, else None.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray3<f64>>> {
        self.positions.as_ref().map(|a| a.bind(py).clone())
    }

    /// `(T, N, 3)` particle velocities if recorded, else None.
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray3<f64>>> {
        self.velocities.as_ref().map(|a| a.bind(py).clone())
    }

    /// `(N, 3)` particle positions after the last frame.
    #[getter]
    fn final_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.final_positions.bind(py).clone()
    }

    /// `(N, 3)` particle velocities after the last frame.
    #[getter]
    fn final_velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.final_velocities.bind(py).clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "SimOutput(substeps={}, max_strain={}, contacts={}, self_contacts={})",
            self.substeps, self.max_strain, self.contacts, self.self_contacts
        )
    }
}
