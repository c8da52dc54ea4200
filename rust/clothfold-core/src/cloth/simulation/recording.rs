//! The recording of a run: the frames' times, markers and (if asked) positions and velocities,
//! the check that the state stays finite and below the speed limit, and the run's figures.

use nalgebra::Vector3;

use crate::cloth::integrators::State;
use crate::cloth::model::markers::{write_markers, Marker};
use crate::cloth::model::springs::{Spring, SpringKind};
use crate::error::{Error, Result};

/// Figures about a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stats {
    /// Substeps taken in all.
    pub substeps: usize,
    /// Largest structural-spring strain `|d| / L − 1` seen at any output frame.
    pub max_strain: f64,
    /// Particles touching the table or an obstacle at the last frame.
    pub contacts: usize,
    /// Particle–triangle self-contacts at the last frame.
    pub self_contacts: usize,
    /// Conjugate-gradient iterations in all (implicit Euler; 0 for the other methods).
    pub cg_iterations: usize,
    /// Wall-clock time of the run (s); the only output that differs between identical runs.
    pub wall_time: f64,
}

/// What a run produces; arrays are flat, C order.
#[derive(Debug, Clone)]
pub struct SimOutput {
    /// Number of output frames `T`.
    pub frames: usize,
    /// `(T,)` frame times from 0.
    pub times: Vec<f64>,
    /// `(T, K, 3)` marker positions.
    pub markers: Vec<f64>,
    /// `(T, N, 3)` particle positions, if recorded.
    pub positions: Option<Vec<f64>>,
    /// `(T, N, 3)` particle velocities, if recorded.
    pub velocities: Option<Vec<f64>>,
    /// The state after the last frame.
    pub final_state: State,
    /// Figures about the run.
    pub stats: Stats,
}

/// Largest strain of the structural springs at positions `x`.
pub fn max_structural_strain(springs: &[Spring], x: &[Vector3<f64>]) -> f64 {
    springs
        .iter()
        .filter(|s| s.kind == SpringKind::Structural)
        .map(|s| (x[s.i] - x[s.j]).norm() / s.rest - 1.0)
        .fold(0.0, f64::max)
}

fn push_points(x: &[Vector3<f64>], out: &mut Vec<f64>) {
    for p in x {
        out.extend_from_slice(&[p.x, p.y, p.z]);
    }
}

/// What is recorded every output frame, and what has been.
pub struct Recording<'a> {
    markers: &'a [Marker],
    triangles: &'a [[usize; 3]],
    springs: &'a [Spring],
    max_speed: f64,
    /// `(T,)` frame times.
    pub times: Vec<f64>,
    /// `(T, K, 3)` marker positions.
    pub marker_positions: Vec<f64>,
    /// `(T, N, 3)` particle positions, if recorded.
    pub positions: Option<Vec<f64>>,
    /// `(T, N, 3)` particle velocities, if recorded.
    pub velocities: Option<Vec<f64>>,
    /// Largest structural strain of the recorded frames.
    pub max_strain: f64,
}

impl<'a> Recording<'a> {
    /// Room for `frames` frames of `n` particles; `markers` on `triangles`, the strain of
    /// `springs`, and states faster than `max_speed` refused.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        frames: usize,
        n: usize,
        markers: &'a [Marker],
        triangles: &'a [[usize; 3]],
        springs: &'a [Spring],
        max_speed: f64,
        (record_positions, record_velocities): (bool, bool),
    ) -> Recording<'a> {
        Recording {
            markers,
            triangles,
            springs,
            max_speed,
            times: Vec::with_capacity(frames),
            marker_positions: Vec::with_capacity(frames * markers.len() * 3),
            positions: record_positions.then(|| Vec::with_capacity(frames * n * 3)),
            velocities: record_velocities.then(|| Vec::with_capacity(frames * n * 3)),
            max_strain: 0.0,
        }
    }

    /// Records output frame `frame` at time `t` (s): fails with [`Error::Simulation`] if a
    /// particle's state is not finite or faster than the speed limit.
    pub fn record(&mut self, frame: usize, t: f64, state: &State) -> Result<()> {
        self.times.push(t);
        for (i, (x, v)) in state.x.iter().zip(&state.v).enumerate() {
            if !(x.iter().all(|c| c.is_finite()) && v.iter().all(|c| c.is_finite())) {
                return Err(Error::Simulation {
                    frame,
                    reason: format!("particle {i} has a non-finite state"),
                });
            }
            let speed = v.norm();
            if speed > self.max_speed {
                return Err(Error::Simulation {
                    frame,
                    reason: format!(
                        "particle {i} exploded: speed {speed:.3e} m/s exceeds max_speed {}",
                        self.max_speed
                    ),
                });
            }
        }
        write_markers(
            self.markers,
            self.triangles,
            &state.x,
            &mut self.marker_positions,
        );
        if let Some(p) = &mut self.positions {
            push_points(&state.x, p);
        }
        if let Some(v) = &mut self.velocities {
            push_points(&state.v, v);
        }
        self.max_strain = self
            .max_strain
            .max(max_structural_strain(self.springs, &state.x));
        Ok(())
    }
}
