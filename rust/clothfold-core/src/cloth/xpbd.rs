//! XPBD distance constraints with compliance and damping, one Gauss–Seidel sweep per substep.

use nalgebra::Vector3;

use crate::cloth::attachments::{project_tethers, Tether};
use crate::cloth::integrator::{Collide, State, Substep};
use crate::cloth::springs::Spring;

/// One spring as an XPBD constraint, packed so that a sweep reads one record per spring.
#[derive(Debug, Clone, Copy)]
struct Record {
    i: u32,
    j: u32,
    rest: f64,
    /// Damping γ = α̃ β̃ / h = c / (k h), c the spring's damping coefficient.
    damping: f64,
    /// `1 / ((1 + γ)(w_i + w_j) + α̃)` for the current inverse masses, 0 when both are held.
    inv_denominator: f64,
}

/// The springs as XPBD constraints for a fixed step `h`.
pub struct Constraints {
    records: Vec<Record>,
    /// Time-scaled compliance α̃ = 1 / (k h²).
    compliance: Vec<f64>,
}

impl Constraints {
    /// Prepares `springs` for step length `h`.
    pub fn new(springs: &[Spring], h: f64) -> Constraints {
        Constraints {
            records: springs
                .iter()
                .map(|s| Record {
                    i: s.i as u32,
                    j: s.j as u32,
                    rest: s.rest,
                    damping: s.damping / (s.stiffness * h),
                    inv_denominator: 0.0,
                })
                .collect(),
            compliance: springs
                .iter()
                .map(|s| 1.0 / (s.stiffness * h * h))
                .collect(),
        }
    }

    /// Updates the cached denominators for inverse masses `w` (call when grasps change).
    pub fn set_inverse_masses(&mut self, w: &[f64]) {
        for (r, &alpha) in self.records.iter_mut().zip(&self.compliance) {
            let wsum = w[r.i as usize] + w[r.j as usize];
            r.inv_denominator = if wsum == 0.0 {
                0.0
            } else {
                1.0 / ((1.0 + r.damping) * wsum + alpha)
            };
        }
    }
}

/// Scratch buffers reused across substeps.
pub struct Scratch {
    /// Predicted positions.
    pub p: Vec<Vector3<f64>>,
    /// Positions at the start of the substep.
    pub x_prev: Vec<Vector3<f64>>,
}

impl Scratch {
    /// Buffers for `n` particles.
    pub fn new(n: usize) -> Scratch {
        Scratch {
            p: vec![Vector3::zeros(); n],
            x_prev: vec![Vector3::zeros(); n],
        }
    }
}

/// The inertial prediction shared by the position-based integrators: keeps the substep's start
/// positions in `scratch.x_prev` and writes `x + h·v'` to `scratch.p`, with `v'` the velocity after
/// gravity, external forces and the velocity damping (held particles, of zero inverse mass, stay).
pub fn predict(sub: &Substep<'_>, state: &State, scratch: &mut Scratch) {
    let h = sub.h;
    let keep = 1.0 - sub.velocity_damping * h;
    for i in 0..state.x.len() {
        let w = sub.inv_mass[i];
        scratch.x_prev[i] = state.x[i];
        if w > 0.0 {
            let v = (state.v[i] + (sub.gravity + sub.external[i] * w) * h) * keep;
            scratch.p[i] = state.x[i] + v * h;
        } else {
            scratch.p[i] = state.x[i];
        }
    }
}

/// One XPBD substep (the constraints' denominators must match `sub.inv_mass`, see
/// [`Constraints::set_inverse_masses`]): predict, one sweep over the springs, the tethers, then `collide` (which
/// projects the predicted positions out of obstacles and applies friction), then the velocity
/// update `v = (p − x) / h`.
pub fn step(
    constraints: &Constraints,
    tethers: &[Tether],
    sub: &Substep<'_>,
    state: &mut State,
    scratch: &mut Scratch,
    collide: &mut Collide<'_>,
) {
    let h = sub.h;
    predict(sub, state, scratch);
    for &(i, target) in sub.targets {
        scratch.p[i] = target;
    }
    let (p, x_prev) = (&mut scratch.p, &scratch.x_prev);
    let w = sub.inv_mass;
    for r in &constraints.records {
        if r.inv_denominator == 0.0 {
            continue;
        }
        let (i, j) = (r.i as usize, r.j as usize);
        let d = p[j] - p[i];
        let l = d.norm();
        if l == 0.0 {
            continue;
        }
        let n = d * (1.0 / l);
        let relative = (p[j] - x_prev[j] - p[i] + x_prev[i]).dot(&n);
        let dl = -(l - r.rest + r.damping * relative) * r.inv_denominator;
        p[i] -= n * (w[i] * dl);
        p[j] += n * (w[j] * dl);
    }
    project_tethers(tethers, p);
    collide(p, x_prev);
    let inv_h = 1.0 / h;
    for i in 0..state.x.len() {
        state.v[i] = (p[i] - x_prev[i]) * inv_h;
        state.x[i] = p[i];
    }
}
