//! The simulation description: the dict of plain values and float64 / int64 arrays built by
//! `clothfold.sim`, read key by key into the core's types (a missing or mistyped key is an
//! argument error naming it).

use clothfold_core::cloth::integrators::cg::Settings as CgSettings;
use clothfold_core::cloth::{
    grid_springs, mesh_springs, Air, Cloth, Grasp, Integrator, Job, Marker, Material, Mesh,
    Obstacle, Options, ProjectiveDynamicsSettings, Scene, Shape, Table, XpbdSettings,
};
use clothfold_core::Error;
use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::arrays::{count, Borrowed};
use crate::errors::{to_py, IntoPy};

fn item<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?.ok_or_else(|| {
        to_py(Error::invalid(
            key,
            "missing from the simulation description",
        ))
    })
}

fn real(d: &Bound<'_, PyDict>, key: &str) -> PyResult<f64> {
    item(d, key)?
        .extract::<f64>()
        .map_err(|_| to_py(Error::invalid(key, "must be a number")))
}

fn flag(d: &Bound<'_, PyDict>, key: &str) -> PyResult<bool> {
    item(d, key)?
        .extract::<bool>()
        .map_err(|_| to_py(Error::invalid(key, "must be a bool")))
}

fn optional<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
    let value = item(d, key)?;
    Ok(if value.is_none() { None } else { Some(value) })
}

/// A float64 array: its values and shape, checked against `expected` (`None` = any extent).
fn floats(
    obj: &Bound<'_, PyAny>,
    name: &str,
    expected: &[Option<usize>],
    label: &str,
) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let b = Borrowed::new(name, obj)?;
    clothfold_core::validate::shape(name, b.shape(), expected, label).py_err()?;
    Ok((b.data().to_vec(), b.shape().to_vec()))
}

fn indices(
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

fn rows3(flat: &[f64]) -> Vec<[f64; 3]> {
    flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
}

fn material(d: &Bound<'_, PyDict>) -> PyResult<Material> {
    Ok(Material {
        stretch: real(d, "stretch")?,
        shear: real(d, "shear")?,
        bending: real(d, "bending")?,
        damping_time: real(d, "damping_time")?,
    })
}

pub(super) fn cloth(d: &Bound<'_, PyDict>) -> PyResult<Cloth> {
    let (v, _) = floats(
        &item(d, "vertices")?,
        "vertices",
        &[None, Some(3)],
        "(N, 3)",
    )?;
    let (t, _) = indices(
        &item(d, "triangles")?,
        "triangles",
        &[None, Some(3)],
        "(F, 3)",
    )?;
    let mesh = Mesh::new(&v, &t, real(d, "areal_density")?).py_err()?;
    let m = material(d)?;
    let springs = match optional(d, "grid")? {
        None => mesh_springs(&mesh, &m),
        Some(g) => {
            let (nx, ny): (usize, usize) = g
                .extract()
                .map_err(|_| to_py(Error::invalid("grid", "must be (nx, ny)")))?;
            grid_springs(&mesh, nx, ny, &m)
        }
    }
    .py_err()?;
    Ok(Cloth {
        mesh,
        springs,
        thickness: real(d, "thickness")?,
    })
}

fn table(d: &Bound<'_, PyDict>) -> PyResult<Table> {
    let extent = match optional(d, "extent")? {
        None => None,
        Some(e) => {
            let (e, _) = floats(&e, "extent", &[Some(4)], "(4,)")?;
            Some([e[0], e[1], e[2], e[3]])
        }
    };
    Ok(Table {
        top: real(d, "top")?,
        static_friction: real(d, "friction")?,
        kinetic_friction: real(d, "kinetic_friction")?,
        extent,
    })
}

fn air(d: &Bound<'_, PyDict>) -> PyResult<Air> {
    let (v, _) = floats(
        &item(d, "velocity")?,
        "velocity",
        &[None, Some(3)],
        "(T, 3)",
    )?;
    Ok(Air {
        density: real(d, "density")?,
        drag: real(d, "drag")?,
        lift: real(d, "lift")?,
        velocity: rows3(&v),
    })
}

fn obstacle(d: &Bound<'_, PyDict>, k: usize) -> PyResult<Obstacle> {
    let kind: String = item(d, "kind")?.extract()?;
    let arg = format!("obstacles[{k}]");
    let size = || -> PyResult<Vec<f64>> {
        Ok(floats(&item(d, "size")?, &format!("{arg}.size"), &[None], "(S,)")?.0)
    };
    let need = |s: &[f64], n: usize| -> PyResult<()> {
        if s.len() == n {
            Ok(())
        } else {
            Err(to_py(Error::shape(
                &format!("{arg}.size"),
                format!("({n},)"),
                format!("({},)", s.len()),
            )))
        }
    };
    let shape = match kind.as_str() {
        "capsule" => {
            let s = size()?;
            need(&s, 2)?;
            Shape::Capsule {
                radius: s[0],
                length: s[1],
            }
        }
        "box" => {
            let s = size()?;
            need(&s, 3)?;
            Shape::Cuboid {
                half_extents: [s[0], s[1], s[2]],
            }
        }
        "sphere" => {
            let s = size()?;
            need(&s, 1)?;
            Shape::Ball { radius: s[0] }
        }
        "convex_hull" => {
            let (p, _) = floats(
                &item(d, "points")?,
                &format!("{arg}.points"),
                &[None, Some(3)],
                "(P, 3)",
            )?;
            Shape::ConvexHull { points: rows3(&p) }
        }
        "trimesh" => {
            let (p, _) = floats(
                &item(d, "points")?,
                &format!("{arg}.points"),
                &[None, Some(3)],
                "(P, 3)",
            )?;
            let (t, _) = indices(
                &item(d, "triangles")?,
                &format!("{arg}.triangles"),
                &[None, Some(3)],
                "(F, 3)",
            )?;
            let tris = t
                .chunks_exact(3)
                .map(|c| [c[0] as u32, c[1] as u32, c[2] as u32])
                .collect();
            Shape::TriMesh {
                vertices: rows3(&p),
                triangles: tris,
            }
        }
        other => {
            return Err(to_py(Error::invalid(
                &format!("{arg}.kind"),
                format!("must be capsule, box, sphere, convex_hull or trimesh, got {other:?}"),
            )))
        }
    };
    let (poses, _) = floats(
        &item(d, "poses")?,
        &format!("{arg}.poses"),
        &[None, Some(7)],
        "(T, 7)",
    )?;
    let poses = poses
        .chunks_exact(7)
        .map(|c| [c[0], c[1], c[2], c[3], c[4], c[5], c[6]])
        .collect();
    Ok(Obstacle {
        shape,
        poses,
        friction: real(d, "friction")?,
    })
}

fn grasp(d: &Bound<'_, PyDict>, k: usize) -> PyResult<Grasp> {
    let (particles, _) = indices(
        &item(d, "particles")?,
        &format!("grasps[{k}].particles"),
        &[None],
        "(n,)",
    )?;
    let (path, shape) = floats(
        &item(d, "path")?,
        &format!("grasps[{k}].path"),
        &[None, None, Some(3)],
        "(T, P, 3)",
    )?;
    let release = match optional(d, "release")? {
        None => None,
        Some(r) => Some(r.extract::<f64>()?),
    };
    Ok(Grasp {
        particles,
        path: rows3(&path),
        rows: shape[0],
        points: shape[1],
        start: real(d, "start")?,
        release,
    })
}

fn dict_list<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let list = item(d, key)?;
    let list = list
        .cast::<PyList>()
        .map_err(|_| to_py(Error::invalid(key, "must be a list")))?;
    list.iter()
        .map(|x| {
            x.cast_into::<PyDict>()
                .map_err(|_| to_py(Error::invalid(key, "must hold dicts")))
        })
        .collect()
}

pub(super) fn job(spec: &Bound<'_, PyAny>) -> PyResult<Job> {
    let d = spec
        .cast::<PyDict>()
        .map_err(|_| to_py(Error::invalid("spec", "must be a dict")))?;
    let cloth = cloth(&item(d, "cloth")?.cast_into::<PyDict>()?)?;
    let sd = item(d, "scene")?.cast_into::<PyDict>()?;
    let (g, _) = floats(&item(&sd, "gravity")?, "gravity", &[Some(3)], "(3,)")?;
    let scene = Scene {
        gravity: [g[0], g[1], g[2]],
        table: optional(&sd, "table")?
            .map(|t| table(&t.cast_into::<PyDict>()?))
            .transpose()?,
        air: optional(&sd, "air")?
            .map(|a| air(&a.cast_into::<PyDict>()?))
            .transpose()?,
        obstacles: dict_list(&sd, "obstacles")?
            .iter()
            .enumerate()
            .map(|(k, o)| obstacle(o, k))
            .collect::<PyResult<_>>()?,
        self_collision: flag(&sd, "self_collision")?,
    };
    let grasps = dict_list(d, "grasps")?
        .iter()
        .enumerate()
        .map(|(k, g)| grasp(g, k))
        .collect::<PyResult<_>>()?;
    let od = item(d, "options")?.cast_into::<PyDict>()?;
    let (mt, _) = indices(&item(&od, "marker_triangles")?, "markers", &[None], "(K,)")?;
    let (mw, _) = floats(
        &item(&od, "marker_weights")?,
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
    let state = |key: &str| -> PyResult<Option<Vec<f64>>> {
        optional(&od, key)?
            .map(|a| {
                Ok(floats(
                    &a,
                    key.trim_start_matches("initial_"),
                    &[None, Some(3)],
                    "(N, 3)",
                )?
                .0)
            })
            .transpose()
    };
    let substeps: i64 = item(&od, "substeps")?.extract()?;
    let options = Options {
        duration: real(&od, "duration")?,
        frame_rate: real(&od, "frame_rate")?,
        substeps: count("substeps", substeps)?,
        integrator: integrator(&od)?,
        velocity_damping: real(&od, "velocity_damping")?,
        max_speed: real(&od, "max_speed")?,
        markers,
        record_positions: flag(&od, "record_positions")?,
        record_velocities: flag(&od, "record_velocities")?,
        initial_positions: state("initial_positions")?,
        initial_velocities: state("initial_velocities")?,
    };
    Ok(Job {
        cloth,
        scene,
        grasps,
        options,
    })
}

/// The method named by `integrator` with its settings: `long_range_attachments` (XPBD),
/// `iterations` (projective dynamics, 10 when absent or None), the CG settings (implicit).
fn integrator(od: &Bound<'_, PyDict>) -> PyResult<Integrator> {
    let name = item(od, "integrator")?.extract::<String>()?;
    Ok(match name.as_str() {
        "xpbd" => Integrator::Xpbd(XpbdSettings {
            long_range_attachments: flag(od, "long_range_attachments")?,
        }),
        "symplectic_euler" => Integrator::SymplecticEuler,
        "pd" => Integrator::ProjectiveDynamics(ProjectiveDynamicsSettings {
            iterations: match od.get_item("iterations")? {
                Some(v) if !v.is_none() => count(
                    "iterations",
                    v.extract::<i64>()
                        .map_err(|_| to_py(Error::invalid("iterations", "must be an int")))?,
                )?,
                _ => ProjectiveDynamicsSettings::default().iterations,
            },
        }),
        "implicit" => Integrator::Implicit(cg_settings(od)?),
        other => {
            return Err(to_py(Error::invalid(
                "integrator",
                format!("must be 'xpbd', 'symplectic_euler', 'pd' or 'implicit', got {other:?}"),
            )))
        }
    })
}

/// The conjugate-gradient settings of implicit Euler: `cg_tolerance` and `cg_max_iterations`,
/// each defaulted when absent or None.
fn cg_settings(od: &Bound<'_, PyDict>) -> PyResult<CgSettings> {
    let mut settings = CgSettings::default();
    if let Some(v) = od.get_item("cg_tolerance")?.filter(|v| !v.is_none()) {
        settings.tolerance = v
            .extract::<f64>()
            .map_err(|_| to_py(Error::invalid("cg_tolerance", "must be a number")))?;
    }
    if let Some(v) = od.get_item("cg_max_iterations")?.filter(|v| !v.is_none()) {
        let cap = v
            .extract::<i64>()
            .map_err(|_| to_py(Error::invalid("cg_max_iterations", "must be an int")))?;
        settings.max_iterations = count("cg_max_iterations", cap)?;
    }
    Ok(settings)
}
