//! Implicit (backward) Euler with conjugate gradients (Baraff & Witkin 1998, "Large steps in
//! cloth simulation").
//!
//! Each substep takes one Newton step of backward Euler, linearised at the start of the step:
//!
//! `(M − h D − h² K) Δv = h (f + h K v)`,
//!
//! with `f` the spring forces (stretch and damping) plus gravity and the air forces, `K = ∂f/∂x`
//! and `D = ∂f/∂v` the springs' Jacobians. Gravity and air are explicit (constant over the step,
//! no Jacobian). A spring of stiffness `k`, rest length `L`, current length `l`, direction `u`
//! and damping `c` contributes the 3 × 3 blocks
//!
//! `∂f_i/∂x_j = k (u uᵀ + (1 − L/l) (I − u uᵀ))`, `∂f_i/∂v_j = c u uᵀ`
//!
//! (and their negatives on the diagonal). Across the spring, `1 − L/l` is negative for a
//! compressed spring, which would make `−K` indefinite; it is clamped at 0 (the usual definite
//! form), so `M − h D − h² K` is symmetric positive definite. The system is solved by the filtered,
//! block-Jacobi preconditioned CG of [`crate::cloth::integrators::cg`], matrix-free: one 3 × 3 block per spring.
//! Held particles are not stiff springs but Baraff and Witkin's constraint filter: their velocity
//! change is prescribed (the one that takes them to their target by the step's end) and the CG
//! never changes it.
//!
//! The new velocities give the predicted positions `x + h v`; contact, friction and
//! self-collision are then the same position projections as for XPBD and projective dynamics
//! ([`crate::cloth::integrators::substep::finish`]), and the velocity is the projected motion over `h`.

use nalgebra::{Matrix3, Vector3};

use crate::cloth::integrators::cg::{self, Block, Settings, System};
use crate::cloth::integrators::substep::{finish, Collide, Scratch, State, Substep};
use crate::cloth::model::springs::Spring;

/// A spring's constants, packed for the per-step assembly.
#[derive(Debug, Clone, Copy)]
struct Record {
    i: u32,
    j: u32,
    rest: f64,
    stiffness: f64,
    damping: f64,
}

/// The springs, the matrix of the current step and the CG's buffers.
pub struct Solver {
    records: Vec<Record>,
    system: System,
    settings: Settings,
    force: Vec<Vector3<f64>>,
    rhs: Vec<Vector3<f64>>,
    dv: Vec<Vector3<f64>>,
    filters: Vec<cg::Filter>,
    work: cg::Work,
    iterations: usize,
}

impl Solver {
    /// Prepares `springs` on particles of masses `mass`, solving each step with `settings`.
    pub fn new(springs: &[Spring], mass: &[f64], settings: Settings) -> Solver {
        let n = mass.len();
        Solver {
            records: springs
                .iter()
                .map(|s| Record {
                    i: s.i as u32,
                    j: s.j as u32,
                    rest: s.rest,
                    stiffness: s.stiffness,
                    damping: s.damping,
                })
                .collect(),
            system: System {
                mass: mass.to_vec(),
                blocks: Vec::with_capacity(springs.len()),
            },
            settings,
            force: vec![Vector3::zeros(); n],
            rhs: vec![Vector3::zeros(); n],
            dv: vec![Vector3::zeros(); n],
            filters: Vec::new(),
            work: cg::Work::default(),
            iterations: 0,
        }
    }

    /// CG iterations taken so far, over all steps.
    pub fn iterations(&self) -> usize {
        self.iterations
    }
}

/// The spring forces at `(x, v)` and the blocks of `−h D − h² K` at `x`, with the springs' share
/// `h² K v` of the right-hand side added to `rhs` (which the caller then completes with `h f`).
/// Zero-length springs have no direction and are skipped.
fn assemble(
    records: &[Record],
    h: f64,
    x: &[Vector3<f64>],
    v: &[Vector3<f64>],
    force: &mut [Vector3<f64>],
    rhs: &mut [Vector3<f64>],
    blocks: &mut Vec<Block>,
) {
    blocks.clear();
    let h2 = h * h;
    for r in records {
        let (i, j) = (r.i as usize, r.j as usize);
        let d = x[j] - x[i];
        let l = d.norm();
        if l == 0.0 {
            continue;
        }
        let u = d * (1.0 / l);
        let dv = v[j] - v[i];
        let along_v = u.dot(&dv);
        let f = u * (r.stiffness * (l - r.rest) + r.damping * along_v);
        force[i] += f;
        force[j] -= f;
        // h² K_s with the across term clamped at 0 for a compressed spring.
        let stretch = h2 * r.stiffness;
        let across = stretch * (1.0 - r.rest / l).max(0.0);
        let kv = dv * across + u * ((stretch - across) * along_v);
        rhs[i] += kv;
        rhs[j] -= kv;
        blocks.push(Block {
            i: r.i,
            j: r.j,
            u,
            along: stretch + h * r.damping,
            across,
        });
    }
}

/// One implicit-Euler substep: the linearised solve for the velocity change, the new velocities
/// (with the global velocity damping), the predicted positions, then `collide` and the velocity
/// update `v = (p − x) / h`. Held particles (`sub.targets`) reach their targets exactly.
pub fn step(
    solver: &mut Solver,
    sub: &Substep<'_>,
    state: &mut State,
    scratch: &mut Scratch,
    collide: &mut Collide<'_>,
) {
    let h = sub.h;
    let Solver {
        records,
        system,
        settings,
        force,
        rhs,
        dv,
        filters,
        work,
        iterations,
    } = solver;
    for (i, f) in force.iter_mut().enumerate() {
        *f = sub.gravity * system.mass[i] + sub.external[i];
    }
    rhs.iter_mut().for_each(|r| *r = Vector3::zeros());
    assemble(
        records,
        h,
        &state.x,
        &state.v,
        force,
        rhs,
        &mut system.blocks,
    );
    for (r, f) in rhs.iter_mut().zip(force.iter()) {
        *r += f * h;
    }
    dv.iter_mut().for_each(|d| *d = Vector3::zeros());
    filters.clear();
    for &(i, target) in sub.targets {
        dv[i] = (target - state.x[i]) / h - state.v[i];
        filters.push((i, Matrix3::zeros()));
    }
    *iterations += cg::solve(system, filters, rhs, dv, settings, work);
    // A right-hand side whose squared norm leaves f64 (forces near or beyond its range) stops
    // the solve before its first iteration, at dv = 0; carry a non-finite value into the state
    // instead, so the recorder stops with `Error::Simulation` as for the other integrators,
    // never a silent zero velocity.
    let squared: f64 = rhs.iter().map(|r| r.norm_squared()).sum();
    if !(squared.is_finite()
        && system
            .blocks
            .iter()
            .all(|b| b.matrix().iter().all(|c| c.is_finite())))
    {
        dv.iter_mut().for_each(|d| *d = Vector3::repeat(f64::NAN));
    }
    let keep = 1.0 - sub.velocity_damping * h;
    for (i, ((x, v), dv)) in state
        .x
        .iter()
        .zip(state.v.iter_mut())
        .zip(dv.iter())
        .enumerate()
    {
        scratch.x_prev[i] = *x;
        if sub.inv_mass[i] > 0.0 {
            *v = (*v + dv) * keep;
            scratch.p[i] = x + *v * h;
        } else {
            scratch.p[i] = *x;
        }
    }
    for &(i, target) in sub.targets {
        scratch.p[i] = target;
    }
    finish(h, state, scratch, collide);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cloth::integrators::substep::run_held_pair;
    use crate::cloth::model::springs::SpringKind;

    /// The spring forces (stretch and damping) at `(x, v)` and the blocks [`assemble`] makes for
    /// a step of `h = 1`.
    fn assembled(
        springs: &[Spring],
        x: &[Vector3<f64>],
        v: &[Vector3<f64>],
    ) -> (Vec<Vector3<f64>>, Vec<Block>) {
        let n = x.len();
        let records = Solver::new(springs, &vec![1.0; n], Settings::default()).records;
        let (mut force, mut rhs, mut blocks) = (
            vec![Vector3::zeros(); n],
            vec![Vector3::zeros(); n],
            Vec::new(),
        );
        assemble(&records, 1.0, x, v, &mut force, &mut rhs, &mut blocks);
        (force, blocks)
    }

    /// The force Jacobian `∂f/∂x` of undamped springs at `x`, dense `3N × 3N` (row-major), in
    /// the clamped form the solver uses (with `h = 1` and no damping each block is `K_s`).
    fn stiffness_matrix(springs: &[Spring], x: &[Vector3<f64>]) -> Vec<f64> {
        let n = x.len();
        assert!(springs.iter().all(|s| s.damping == 0.0));
        let (_, blocks) = assembled(springs, x, &vec![Vector3::zeros(); n]);
        let mut k = vec![0.0; 9 * n * n];
        for b in &blocks {
            let m = b.matrix();
            let (i, j) = (b.i as usize, b.j as usize);
            for r in 0..3 {
                for c in 0..3 {
                    let e = m[(r, c)];
                    k[(3 * i + r) * 3 * n + 3 * j + c] += e;
                    k[(3 * j + r) * 3 * n + 3 * i + c] += e;
                    k[(3 * i + r) * 3 * n + 3 * i + c] -= e;
                    k[(3 * j + r) * 3 * n + 3 * j + c] -= e;
                }
            }
        }
        k
    }

    /// The spring forces (stretch and damping) at `(x, v)`.
    fn spring_forces(
        springs: &[Spring],
        x: &[Vector3<f64>],
        v: &[Vector3<f64>],
    ) -> Vec<Vector3<f64>> {
        assembled(springs, x, v).0
    }

    fn spring(i: usize, j: usize, rest: f64, k: f64, c: f64) -> Spring {
        Spring {
            i,
            j,
            rest,
            stiffness: k,
            damping: c,
            kind: SpringKind::Structural,
        }
    }

    /// Random positions of a small random spring net, every spring stretched (where the clamp
    /// does not act): the Jacobian against central differences of the force.
    #[test]
    fn stiffness_matches_finite_differences_of_the_force() {
        let mut uniform = crate::cloth::test_rng::uniform(0x9e37_79b9_7f4a_7c15);
        for _ in 0..20 {
            let n = 6;
            let x: Vec<Vector3<f64>> = (0..n)
                .map(|_| Vector3::new(uniform(), uniform(), uniform()))
                .collect();
            let mut springs = Vec::new();
            for i in 0..n {
                for j in i + 1..n {
                    if uniform() < 0.6 {
                        let l = (x[j] - x[i]).norm();
                        springs.push(spring(
                            i,
                            j,
                            l * (0.3 + 0.6 * uniform()),
                            1.0 + 100.0 * uniform(),
                            0.0,
                        ));
                    }
                }
            }
            let k = stiffness_matrix(&springs, &x);
            let v = vec![Vector3::zeros(); n];
            let eps = 1e-6;
            for a in 0..3 * n {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[a / 3][a % 3] += eps;
                xm[a / 3][a % 3] -= eps;
                let (fp, fm) = (
                    spring_forces(&springs, &xp, &v),
                    spring_forces(&springs, &xm, &v),
                );
                for b in 0..3 * n {
                    let fd = (fp[b / 3][b % 3] - fm[b / 3][b % 3]) / (2.0 * eps);
                    let exact = k[b * 3 * n + a];
                    assert!(
                        (fd - exact).abs() <= 1e-5 * (1.0 + exact.abs()),
                        "K[{b},{a}] = {exact} vs {fd}"
                    );
                }
            }
            // Symmetric, and −K positive semidefinite.
            for a in 0..3 * n {
                for b in 0..3 * n {
                    assert!((k[a * 3 * n + b] - k[b * 3 * n + a]).abs() < 1e-9);
                }
            }
        }
    }

    /// A compressed spring: the across term is clamped, so −K stays positive semidefinite while
    /// the along term still matches the force's derivative.
    #[test]
    fn a_compressed_spring_has_a_definite_clamped_jacobian() {
        let springs = [spring(0, 1, 2.0, 10.0, 0.0)];
        let x = [Vector3::zeros(), Vector3::new(1.0, 0.0, 0.0)];
        let k = stiffness_matrix(&springs, &x);
        // Along x: −k on the diagonal blocks, +k off them; across: 0 instead of the exact
        // −k (1 − L/l) = +k, which would make −K indefinite.
        assert_eq!(k[0], -10.0);
        assert_eq!(k[3], 10.0);
        assert_eq!(k[6 + 1], 0.0);
        let m = nalgebra::DMatrix::from_row_slice(6, 6, &k);
        assert!((-m).symmetric_eigen().eigenvalues.min() > -1e-12);
    }

    /// The damping force acts along the spring on the relative velocity's component there.
    #[test]
    fn damping_force_acts_along_the_spring() {
        let springs = [spring(0, 1, 1.0, 1e-300, 3.0)];
        let x = [Vector3::zeros(), Vector3::new(1.0, 0.0, 0.0)];
        let v = [Vector3::zeros(), Vector3::new(0.5, 2.0, 0.0)];
        let f = spring_forces(&springs, &x, &v);
        assert!((f[0] - Vector3::new(1.5, 0.0, 0.0)).norm() < 1e-15);
        assert!((f[1] + f[0]).norm() < 1e-15);
    }

    /// One step on a single spring along a line, the free end at `x`: backward Euler
    /// linearised once is exact for a linear spring, so it matches the closed form
    /// `(m + h c + h² k) Δv = h (−k (x − L) − c v) − h² k v`.
    #[test]
    fn one_step_on_a_straight_spring_is_linear_backward_euler() {
        let (m, k, c, rest, h) = (0.5, 200.0, 0.3, 1.0, 0.01);
        let springs = [spring(0, 1, rest, k, c)];
        let mut solver = Solver::new(
            &springs,
            &[1.0, m],
            Settings {
                tolerance: 1e-14,
                max_iterations: 10,
            },
        );
        let (mut x, mut v) = (1.3, 0.0);
        let mut energy = f64::INFINITY;
        let state = run_held_pair(
            Vector3::new(x, 0.0, 0.0),
            1.0 / m,
            (h, Vector3::zeros(), 100),
            |sub, state, scratch| step(&mut solver, sub, state, scratch, &mut |_, _| {}),
            |state| {
                let dv = (h * (-k * (x - rest) - c * v) - h * h * k * v) / (m + h * c + h * h * k);
                v += dv;
                x += h * v;
                assert!((state.x[1].x - x).abs() < 1e-12, "{} vs {x}", state.x[1].x);
                assert!((state.v[1].x - v).abs() < 1e-10);
                let e = 0.5 * m * v * v + 0.5 * k * (x - rest) * (x - rest);
                assert!(e <= energy);
                energy = e;
            },
        );
        assert_eq!(state.x[0], Vector3::zeros());
        assert!(solver.iterations() >= 100);
    }
}
