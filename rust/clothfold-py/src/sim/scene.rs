//! The scene's typed pieces: `TableSpec`, `AirSpec`, `ObstacleSpec` and `SceneSpec`, frozen
//! native objects built by `clothfold.sim.Scene`. Each converts its arrays once, when built, into
//! the core's types (a mistyped array is an argument error naming it).

use clothfold_core::cloth::{Air, Obstacle, Scene, Shape, Table};
use clothfold_core::Error;
use pyo3::prelude::*;

use super::spec::{floats, indices, rows3};
use crate::errors::to_py;

/// A table top: height, friction coefficients and an optional `(x_min, x_max, y_min, y_max)`.
#[pyclass(name = "TableSpec", module = "clothfold._core", frozen)]
pub struct TableSpec {
    table: Table,
}

#[pymethods]
impl TableSpec {
    #[new]
    #[pyo3(signature = (top, friction, kinetic_friction, extent=None))]
    fn new(top: f64, friction: f64, kinetic_friction: f64, extent: Option<[f64; 4]>) -> Self {
        Self {
            table: Table {
                top,
                static_friction: friction,
                kinetic_friction,
                extent,
            },
        }
    }
}

/// Air: density, drag and lift coefficients, wind velocity `(T, 3)`.
#[pyclass(name = "AirSpec", module = "clothfold._core", frozen)]
pub struct AirSpec {
    air: Air,
}

#[pymethods]
impl AirSpec {
    #[new]
    fn new(density: f64, drag: f64, lift: f64, velocity: &Bound<'_, PyAny>) -> PyResult<Self> {
        let (v, _) = floats(velocity, "velocity", &[None, Some(3)], "(T, 3)")?;
        Ok(Self {
            air: Air {
                density,
                drag,
                lift,
                velocity: rows3(&v),
            },
        })
    }
}

/// A rigid obstacle: its kind and parameters, `(T, 7)` poses and friction.
#[pyclass(name = "ObstacleSpec", module = "clothfold._core", frozen)]
pub struct ObstacleSpec {
    obstacle: Obstacle,
}

fn need(s: &[f64], n: usize) -> PyResult<()> {
    if s.len() == n {
        Ok(())
    } else {
        Err(to_py(Error::shape(
            "size",
            format!("({n},)"),
            format!("({},)", s.len()),
        )))
    }
}

#[pymethods]
impl ObstacleSpec {
    #[new]
    #[pyo3(signature = (kind, poses, friction, size, points=None, triangles=None))]
    fn new(
        kind: &str,
        poses: &Bound<'_, PyAny>,
        friction: f64,
        size: Vec<f64>,
        points: Option<&Bound<'_, PyAny>>,
        triangles: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let hull = |p: Option<&Bound<'_, PyAny>>| -> PyResult<Vec<[f64; 3]>> {
            let p = p.ok_or_else(|| to_py(Error::invalid("points", "missing")))?;
            Ok(rows3(&floats(p, "points", &[None, Some(3)], "(P, 3)")?.0))
        };
        let shape = match kind {
            "capsule" => {
                need(&size, 2)?;
                Shape::Capsule {
                    radius: size[0],
                    length: size[1],
                }
            }
            "box" => {
                need(&size, 3)?;
                Shape::Cuboid {
                    half_extents: [size[0], size[1], size[2]],
                }
            }
            "sphere" => {
                need(&size, 1)?;
                Shape::Ball { radius: size[0] }
            }
            "convex_hull" => Shape::ConvexHull {
                points: hull(points)?,
            },
            "trimesh" => {
                let t = triangles.ok_or_else(|| to_py(Error::invalid("triangles", "missing")))?;
                let (t, _) = indices(t, "triangles", &[None, Some(3)], "(F, 3)")?;
                Shape::TriMesh {
                    vertices: hull(points)?,
                    triangles: t
                        .chunks_exact(3)
                        .map(|c| [c[0] as u32, c[1] as u32, c[2] as u32])
                        .collect(),
                }
            }
            other => {
                return Err(to_py(Error::invalid(
                    "kind",
                    format!("must be capsule, box, sphere, convex_hull or trimesh, got {other:?}"),
                )))
            }
        };
        let (poses, _) = floats(poses, "poses", &[None, Some(7)], "(T, 7)")?;
        Ok(Self {
            obstacle: Obstacle {
                shape,
                poses: poses
                    .chunks_exact(7)
                    .map(|c| [c[0], c[1], c[2], c[3], c[4], c[5], c[6]])
                    .collect(),
                friction,
            },
        })
    }
}

/// Everything the cloth meets: gravity, an optional table and air, obstacles, self-collision.
#[pyclass(name = "SceneSpec", module = "clothfold._core", frozen)]
pub struct SceneSpec {
    pub(super) scene: Scene,
}

#[pymethods]
impl SceneSpec {
    #[new]
    #[pyo3(signature = (gravity, self_collision, obstacles, table=None, air=None))]
    fn new(
        gravity: [f64; 3],
        self_collision: bool,
        obstacles: Vec<PyRef<'_, ObstacleSpec>>,
        table: Option<PyRef<'_, TableSpec>>,
        air: Option<PyRef<'_, AirSpec>>,
    ) -> Self {
        Self {
            scene: Scene {
                gravity,
                table: table.map(|t| t.table),
                air: air.map(|a| a.air.clone()),
                obstacles: obstacles.iter().map(|o| o.obstacle.clone()).collect(),
                self_collision,
            },
        }
    }
}
