//! What a run is given: the cloth, the scene, the options, and their validation.

use crate::cloth::collision::contact::Table;
use crate::cloth::collision::obstacles::Obstacle;
use crate::cloth::integrators::Integrator;
use crate::cloth::model::aero::Air;
use crate::cloth::model::grasp::{check_overlaps, Grasp};
use crate::cloth::model::markers::{validate as validate_markers, Marker};
use crate::cloth::model::mesh::Mesh;
use crate::cloth::model::springs::Spring;
use crate::error::{Error, Result};

/// The cloth: its mesh, its springs and its thickness.
#[derive(Debug, Clone)]
pub struct Cloth {
    /// The mesh at rest, with the particle masses.
    pub mesh: Mesh,
    /// The springs.
    pub springs: Vec<Spring>,
    /// Thickness (m): particles keep half of it from the table and obstacles, and a whole one
    /// from other layers of the cloth.
    pub thickness: f64,
}

/// The world around the cloth.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Gravity (m/s²).
    pub gravity: [f64; 3],
    /// The table, if any.
    pub table: Option<Table>,
    /// The air, if the cloth should feel it.
    pub air: Option<Air>,
    /// Moving or fixed obstacles.
    pub obstacles: Vec<Obstacle>,
    /// Whether layers of the cloth repel each other.
    pub self_collision: bool,
}

/// How to run and what to record.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Simulated time (s); frames are at `k / frame_rate` for `k = 0 … ⌊duration · rate⌋`.
    pub duration: f64,
    /// Output frames per second.
    pub frame_rate: f64,
    /// Substeps per output frame.
    pub substeps: usize,
    /// The method and its settings.
    pub integrator: Integrator,
    /// Global velocity damping rate (1/s), 0 for none.
    pub velocity_damping: f64,
    /// Speed (m/s) beyond which the simulation is declared exploded.
    pub max_speed: f64,
    /// Markers to record every frame.
    pub markers: Vec<Marker>,
    /// Record every particle's position every frame.
    pub record_positions: bool,
    /// Record every particle's velocity every frame.
    pub record_velocities: bool,
    /// Initial positions (flat, 3 N); the rest positions when `None`.
    pub initial_positions: Option<Vec<f64>>,
    /// Initial velocities (flat, 3 N); zero when `None`.
    pub initial_velocities: Option<Vec<f64>>,
}

impl Default for Options {
    /// Five seconds at 120 frames per second, 8 XPBD substeps with long-range attachments, no
    /// damping, 100 m/s before a run is declared exploded, nothing recorded, from rest.
    fn default() -> Self {
        Options {
            duration: 5.0,
            frame_rate: 120.0,
            substeps: 8,
            integrator: Integrator::default(),
            velocity_damping: 0.0,
            max_speed: 100.0,
            markers: Vec::new(),
            record_positions: false,
            record_velocities: false,
            initial_positions: None,
            initial_velocities: None,
        }
    }
}

/// One independent simulation for [`simulate_many`].
#[derive(Debug, Clone)]
pub struct Job {
    /// The cloth.
    pub cloth: Cloth,
    /// The scene.
    pub scene: Scene,
    /// The grasps.
    pub grasps: Vec<Grasp>,
    /// The options.
    pub options: Options,
}

/// Checks a run's inputs, naming the argument at fault.
pub(crate) fn validate(cloth: &Cloth, scene: &Scene, grasps: &[Grasp], o: &Options) -> Result<()> {
    let n = cloth.mesh.len();
    if !(o.duration.is_finite() && o.duration >= 0.0) {
        return Err(Error::invalid(
            "duration",
            format!("must be finite and >= 0, got {}", o.duration),
        ));
    }
    if !(o.frame_rate.is_finite() && o.frame_rate > 0.0) {
        return Err(Error::invalid(
            "frame_rate",
            format!("must be positive and finite, got {}", o.frame_rate),
        ));
    }
    if o.duration * o.frame_rate > 1e7 {
        return Err(Error::invalid("duration", "more than 10 million frames"));
    }
    if o.substeps == 0 || o.substeps > 100_000 {
        return Err(Error::invalid(
            "substeps",
            format!("must be in 1..=100000, got {}", o.substeps),
        ));
    }
    o.integrator.validate()?;
    if !(o.velocity_damping.is_finite()
        && o.velocity_damping >= 0.0
        && o.velocity_damping * o.frame_rate.recip() / (o.substeps as f64) < 1.0)
    {
        return Err(Error::invalid(
            "velocity_damping",
            format!(
                "must be finite, >= 0 and below the step rate, got {}",
                o.velocity_damping
            ),
        ));
    }
    if !(o.max_speed.is_finite() && o.max_speed > 0.0) {
        return Err(Error::invalid(
            "max_speed",
            format!("must be positive and finite, got {}", o.max_speed),
        ));
    }
    if !(cloth.thickness.is_finite() && cloth.thickness >= 0.0) {
        return Err(Error::invalid(
            "thickness",
            format!("must be finite and >= 0, got {}", cloth.thickness),
        ));
    }
    if scene.self_collision && cloth.thickness == 0.0 {
        return Err(Error::invalid(
            "thickness",
            "self-collision needs a positive thickness",
        ));
    }
    crate::validate::finite("gravity", &scene.gravity)?;
    if let Some(t) = &scene.table {
        t.validate()?;
    }
    if let Some(a) = &scene.air {
        a.validate()?;
    }
    for s in &cloth.springs {
        if s.i >= n
            || s.j >= n
            || !(s.stiffness.is_finite()
                && s.stiffness > 0.0
                && s.damping.is_finite()
                && s.damping >= 0.0
                && s.rest.is_finite())
        {
            return Err(Error::invalid("springs", format!("invalid spring {s:?}")));
        }
    }
    for (k, g) in grasps.iter().enumerate() {
        g.validate(n, k)?;
    }
    check_overlaps(grasps)?;
    validate_markers(&o.markers, cloth.mesh.triangles.len())?;
    for (name, v) in [
        ("positions", &o.initial_positions),
        ("velocities", &o.initial_velocities),
    ] {
        if let Some(v) = v {
            if v.len() != 3 * n {
                return Err(Error::shape(
                    name,
                    format!("({n}, 3)"),
                    format!("{} values", v.len()),
                ));
            }
            crate::validate::finite(name, v)?;
        }
    }
    Ok(())
}
