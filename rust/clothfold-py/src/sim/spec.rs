//! The simulation's typed pieces, frozen native objects built by `clothfold.sim`: `ClothSpec`
//! (the mesh, its material and the springs built from them), `GraspSpec` and `SimOptions`. Each
//! converts its arrays once, when built, into the core's types (a mistyped array or setting is an
//! argument error naming it).

use clothfold_core::cloth::integrators::cg::Settings as CgSettings;
use clothfold_core::cloth::{
    grid_springs, mesh_springs, Cloth, Grasp, Integrator, Marker, Material, Mesh, Options,
    ProjectiveDynamicsSettings, XpbdSettings,
};
use clothfold_core::Error;
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{count, Borrowed};
use crate::errors::{to_py, IntoPy};

/// A float64 array: its values and shape, checked against `expected` (`None` = any extent).
pub(super) fn floats(
    obj: &Bound<'_, PyAny>,
    name: &str,
    expected: &[Option<usize>],
    label: &str,
) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let b = Borrowed::new(name, obj)?;
    clothfold_core::validate::shape(name, b.shape(), expected, label).py_err()?;
    Ok((b.data().to_vec(), b.shape().to_vec()))
}

pub(super) fn indices(
    obj: &Bound<'_, PyAny>,
    name: &str,
    expected: &[Option<usize>],
    label: &str,
) -> PyResult<(Vec<usize>, Vec<usize>)> {
    let a = obj
        .cast::<PyArrayDyn<i64>>()
        .map_err(|_| to_py(Error::invalid(name, "must be an int64 numpy array")))?
        .readonly();
    let shape = a.shape().to_vec();
    clothfold_core::validate::shape(name, &shape, expected, label).py_err()?;
    let mut out = Vec::with_capacity(a.len());
    for &v in a.as_array().iter() {
        out.push(count(name, v)?);
    }
    Ok((out, shape))
}

pub(super) fn rows3(flat: &[f64]) -> Vec<[f64; 3]> {
    flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
}

/// A triangulated sheet with its material; building it builds (and checks) its springs.
#[pyclass(name = "ClothSpec", module = "clothfold._core", frozen)]
pub struct ClothSpec {
    pub(super) cloth: Cloth,
}

#[pymethods]
impl ClothSpec {
    #[new]
    #[pyo3(signature = (vertices, triangles, areal_density, stretch, shear, bending, damping_time, thickness, grid=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        vertices: &Bound<'_, PyAny>,
        triangles: &Bound<'_, PyAny>,
        areal_density: f64,
        stretch: f64,
        shear: f64,
        bending: f64,
        damping_time: f64,
        thickness: f64,
        grid: Option<(i64, i64)>,
    ) -> PyResult<Self> {
        let (v, _) = floats(vertices, "vertices", &[None, Some(3)], "(N, 3)")?;
        let (t, _) = indices(triangles, "triangles", &[None, Some(3)], "(F, 3)")?;
        let mesh = Mesh::new(&v, &t, areal_density).py_err()?;
        let m = Material {
            stretch,
            shear,
            bending,
            damping_time,
        };
        let springs = match grid {
            None => mesh_springs(&mesh, &m),
            Some((nx, ny)) => grid_springs(&mesh, count("grid", nx)?, count("grid", ny)?, &m),
        }
        .py_err()?;
        Ok(Self {
            cloth: Cloth {
                mesh,
                springs,
                thickness,
            },
        })
    }

    /// The particle masses and springs: a dict with `mass (N,)`, `pairs (S, 2)`, `rest (S,)`,
    /// `stiffness (S,)`, `damping (S,)`, `kinds (S,)`.
    fn springs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.cloth;
        let s = &c.springs;
        let out = PyDict::new(py);
        out.set_item("mass", PyArray1::from_vec(py, c.mesh.mass.clone()))?;
        let pairs: Vec<i64> = s.iter().flat_map(|x| [x.i as i64, x.j as i64]).collect();
        out.set_item(
            "pairs",
            PyArray1::from_vec(py, pairs).reshape([s.len(), 2])?,
        )?;
        let column = |f: fn(&clothfold_core::cloth::Spring) -> f64| s.iter().map(f).collect();
        out.set_item("rest", PyArray1::from_vec(py, column(|x| x.rest)))?;
        out.set_item("stiffness", PyArray1::from_vec(py, column(|x| x.stiffness)))?;
        out.set_item("damping", PyArray1::from_vec(py, column(|x| x.damping)))?;
        let kinds: Vec<i64> = s.iter().map(|x| x.kind.code()).collect();
        out.set_item("kinds", PyArray1::from_vec(py, kinds))?;
        Ok(out)
    }
}

/// Particles held on a `(T, P, 3)` path from `start` until `release`.
#[pyclass(name = "GraspSpec", module = "clothfold._core", frozen)]
pub struct GraspSpec {
    pub(super) grasp: Grasp,
}

#[pymethods]
impl GraspSpec {
    #[new]
    #[pyo3(signature = (particles, path, start, release=None))]
    fn new(
        particles: &Bound<'_, PyAny>,
        path: &Bound<'_, PyAny>,
        start: f64,
        release: Option<f64>,
    ) -> PyResult<Self> {
        let (particles, _) = indices(particles, "particles", &[None], "(n,)")?;
        let (path, shape) = floats(path, "path", &[None, None, Some(3)], "(T, P, 3)")?;
        Ok(Self {
            grasp: Grasp {
                particles,
                path: rows3(&path),
                rows: shape[0],
                points: shape[1],
                start,
                release,
            },
        })
    }
}

/// How to run: duration, frame rate, substeps, the integrator and its settings, the markers, what
/// to record and an optional start state.
#[pyclass(name = "SimOptions", module = "clothfold._core", frozen)]
pub struct SimOptions {
    pub(super) options: Options,
}

#[pymethods]
impl SimOptions {
    #[new]
    #[pyo3(signature = (
        duration, frame_rate, substeps, integrator, velocity_damping, max_speed,
        marker_triangles, marker_weights, record_positions, record_velocities,
        long_range_attachments=true, iterations=None, cg_tolerance=None, cg_max_iterations=None,
        initial_positions=None, initial_velocities=None,
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        duration: f64,
        frame_rate: f64,
        substeps: i64,
        integrator: &str,
        velocity_damping: f64,
        max_speed: f64,
        marker_triangles: &Bound<'_, PyAny>,
        marker_weights: &Bound<'_, PyAny>,
        record_positions: bool,
        record_velocities: bool,
        long_range_attachments: bool,
        iterations: Option<i64>,
        cg_tolerance: Option<f64>,
        cg_max_iterations: Option<i64>,
        initial_positions: Option<&Bound<'_, PyAny>>,
        initial_velocities: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let (mt, _) = indices(marker_triangles, "markers", &[None], "(K,)")?;
        let (mw, _) = floats(
            marker_weights,
            "markers",
            &[Some(mt.len()), Some(3)],
            "(K, 3)",
        )?;
        let markers = mt
            .iter()
            .zip(mw.chunks_exact(3))
            .map(|(&t, w)| Marker {
                triangle: t,
                weights: [w[0], w[1], w[2]],
            })
            .collect();
        let state = |a: Option<&Bound<'_, PyAny>>, name: &str| -> PyResult<Option<Vec<f64>>> {
            a.map(|a| Ok(floats(a, name, &[None, Some(3)], "(N, 3)")?.0))
                .transpose()
        };
        let settings = Settings {
            long_range_attachments,
            iterations,
            cg_tolerance,
            cg_max_iterations,
        };
        Ok(Self {
            options: Options {
                duration,
                frame_rate,
                substeps: count("substeps", substeps)?,
                integrator: settings.integrator(integrator)?,
                velocity_damping,
                max_speed,
                markers,
                record_positions,
                record_velocities,
                initial_positions: state(initial_positions, "positions")?,
                initial_velocities: state(initial_velocities, "velocities")?,
            },
        })
    }
}

/// The integrators' settings as passed, each None for the method's default.
struct Settings {
    long_range_attachments: bool,
    iterations: Option<i64>,
    cg_tolerance: Option<f64>,
    cg_max_iterations: Option<i64>,
}

impl Settings {
    /// The method named `name` with its settings: `long_range_attachments` (XPBD), `iterations`
    /// (projective dynamics), the CG settings (implicit).
    fn integrator(&self, name: &str) -> PyResult<Integrator> {
        Ok(match name {
            "xpbd" => Integrator::Xpbd(XpbdSettings {
                long_range_attachments: self.long_range_attachments,
            }),
            "symplectic_euler" => Integrator::SymplecticEuler,
            "pd" => Integrator::ProjectiveDynamics(ProjectiveDynamicsSettings {
                iterations: match self.iterations {
                    Some(v) => count("iterations", v)?,
                    None => ProjectiveDynamicsSettings::default().iterations,
                },
            }),
            "implicit" => {
                let mut cg = CgSettings::default();
                if let Some(v) = self.cg_tolerance {
                    cg.tolerance = v;
                }
                if let Some(v) = self.cg_max_iterations {
                    cg.max_iterations = count("cg_max_iterations", v)?;
                }
                Integrator::Implicit(cg)
            }
            other => {
                return Err(to_py(Error::invalid(
                    "integrator",
                    format!(
                        "must be 'xpbd', 'symplectic_euler', 'pd' or 'implicit', got {other:?}"
                    ),
                )))
            }
        })
    }
}
