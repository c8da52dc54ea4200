//! XPBD distance constraints with compliance and damping, one Gauss–Seidel sweep per substep.
//!
//! The sweep visits the springs in the mesh's own order (row by row on a grid, so corrections
//! travel from a held edge across the sheet within one sweep), lightly shuffled so that each
//! spring shares no particle with the few before it: a spring that reads what the previous one
//! has just written must wait for its square root and division, so the unshuffled sweep runs at
//! the latency of one projection per spring, the shuffled one at the processor's throughput.

use nalgebra::Vector3;

use crate::cloth::attachments::{project_tethers, Tether};
use crate::cloth::integrator::{Collide, State, Substep};
use crate::cloth::simd::avx2_dispatch;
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

avx2_dispatch! {
    /// One Gauss–Seidel sweep over the constraints.
    fn sweep(
        records: &[Record],
        w: &[f64],
        p: &mut [Vector3<f64>],
        x_prev: &[Vector3<f64>],
    ) as sweep_kernel {
        for r in records {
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
    sweep(&constraints.records, sub.inv_mass, p, x_prev);
    project_tethers(tethers, p);
    collide(p, x_prev);
    let inv_h = 1.0 / h;
    for i in 0..state.x.len() {
        state.v[i] = (p[i] - x_prev[i]) * inv_h;
        state.x[i] = p[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cloth::mesh::{grid, Mesh, Plane};
    use crate::cloth::springs::{grid_springs, Material};

    /// A grid sheet of `nx × ny` particles and its springs.
    fn sheet(nx: usize, ny: usize) -> (Mesh, Vec<Spring>) {
        let (v, t) = grid(0.3, 0.2, nx, ny, [0.0; 3], Plane::Xz).unwrap();
        let mesh = Mesh::new(&v, &t, 0.2).unwrap();
        let material = Material {
            stretch: 1000.0,
            shear: 10.0,
            bending: 1e-5,
            damping_time: 1e-4,
        };
        let springs = grid_springs(&mesh, nx, ny, &material).unwrap();
        (mesh, springs)
    }

    #[test]
    fn the_dispatched_sweep_gives_the_baseline_sweeps_bits() {
        let (mesh, springs) = sheet(9, 7);
        let mut c = Constraints::new(&springs, 1e-3);
        let mut w: Vec<f64> = mesh.mass.iter().map(|m| 1.0 / m).collect();
        w[0] = 0.0;
        c.set_inverse_masses(&w);
        let mut seed: u64 = 0x1234_5678_9abc_def1;
        let mut jitter = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let x_prev = mesh.rest.clone();
        let start: Vec<Vector3<f64>> = x_prev
            .iter()
            .map(|p| p + Vector3::new(jitter(), jitter(), jitter()) * 0.02)
            .collect();
        let (mut a, mut b) = (start.clone(), start);
        for _ in 0..5 {
            sweep(&c.records, &w, &mut a, &x_prev);
            sweep_kernel(&c.records, &w, &mut b, &x_prev);
        }
        let bits = |x: &[Vector3<f64>]| -> Vec<u64> {
            x.iter()
                .flat_map(|p| p.iter().map(|c| c.to_bits()))
                .collect()
        };
        assert_eq!(bits(&a), bits(&b));
    }
}
