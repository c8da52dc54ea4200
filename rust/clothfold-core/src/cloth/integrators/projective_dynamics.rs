//! Projective dynamics for the mass-spring model: "fast simulation of mass-spring systems"
//! (Liu, Bargteil, O'Brien & Kavan 2013).
//!
//! One implicit-Euler step minimises `½ |M½ (x − y)|² / h² + Σ ½ k |x_i − x_j − d|²` over the
//! positions `x` and the spring vectors `d` with `|d| = L` (`y` is the inertial prediction).
//! Alternating over the two is a local step (each `d` is the spring's current direction at its
//! rest length) and a global step, a linear solve with the constant matrix
//! `M / h² + Σ k (e_i − e_j)(e_i − e_j)ᵀ` over the free particles, factored once (sparse
//! Cholesky, [`crate::cloth::integrators::sparse_cholesky`]) and again only when the set of held particles changes.
//! Contact and friction are the same position projection as for XPBD, after the iterations.
//!
//! The springs' damping coefficients are not used: implicit Euler dissipates far more than
//! they would at these steps (its numerical damping), which is the method's known limitation.

use nalgebra::Vector3;

use crate::cloth::integrators::sparse_cholesky::Envelope;
use crate::cloth::integrators::substep::{finish, predict, Collide, Scratch, State, Substep};
use crate::cloth::model::springs::Spring;
use crate::error::{Error, Result};

/// Marks a held particle in [`Solver::row`].
const HELD: usize = usize::MAX;

/// Settings of projective dynamics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ProjectiveDynamicsSettings {
    /// Local–global iterations per substep.
    pub iterations: usize,
}

impl Default for ProjectiveDynamicsSettings {
    fn default() -> Self {
        ProjectiveDynamicsSettings { iterations: 10 }
    }
}

impl ProjectiveDynamicsSettings {
    /// Checks that the iterations are in `1..=10000`.
    pub fn validate(&self) -> Result<()> {
        if self.iterations == 0 || self.iterations > 10_000 {
            return Err(Error::invalid(
                "iterations",
                format!("must be in 1..=10000, got {}", self.iterations),
            ));
        }
        Ok(())
    }
}

/// The prefactored global step and the springs of the local step.
pub struct Solver {
    ends: Vec<[u32; 2]>,
    rest: Vec<f64>,
    stiffness: Vec<f64>,
    /// `m_i / h²` per particle.
    mass_h2: Vec<f64>,
    /// Row of each particle in the system, [`HELD`] for a held one.
    row: Vec<usize>,
    factor: Envelope,
    iterations: usize,
    y: Vec<Vector3<f64>>,
    rhs: Vec<[f64; 3]>,
    work: Vec<[f64; 3]>,
}

impl Solver {
    /// Prepares `springs` on particles of masses `mass` for step length `h`, with `iterations`
    /// local–global iterations per step, nothing held (see [`Solver::set_inverse_masses`]).
    pub fn new(springs: &[Spring], mass: &[f64], h: f64, iterations: usize) -> Result<Solver> {
        let mut solver = Solver {
            ends: springs.iter().map(|s| [s.i as u32, s.j as u32]).collect(),
            rest: springs.iter().map(|s| s.rest).collect(),
            stiffness: springs.iter().map(|s| s.stiffness).collect(),
            mass_h2: mass.iter().map(|m| m / (h * h)).collect(),
            row: Vec::new(),
            factor: Envelope::factor(&[], &[], "springs")?,
            iterations,
            y: vec![Vector3::zeros(); mass.len()],
            rhs: Vec::new(),
            work: Vec::new(),
        };
        let w: Vec<f64> = mass.iter().map(|m| 1.0 / m).collect();
        solver.set_inverse_masses(&w)?;
        Ok(solver)
    }

    /// Refactors the global matrix for the held particles (inverse mass 0 in `w`).
    pub fn set_inverse_masses(&mut self, w: &[f64]) -> Result<()> {
        let mut rows = 0;
        self.row = w
            .iter()
            .map(|&wi| {
                if wi > 0.0 {
                    rows += 1;
                    rows - 1
                } else {
                    HELD
                }
            })
            .collect();
        let mut diagonal = vec![0.0; rows];
        for (i, &r) in self.row.iter().enumerate() {
            if r != HELD {
                diagonal[r] = self.mass_h2[i];
            }
        }
        let mut entries = Vec::with_capacity(self.ends.len());
        for (e, &k) in self.ends.iter().zip(&self.stiffness) {
            let (ri, rj) = (self.row[e[0] as usize], self.row[e[1] as usize]);
            if ri != HELD {
                diagonal[ri] += k;
            }
            if rj != HELD {
                diagonal[rj] += k;
            }
            if ri != HELD && rj != HELD && ri != rj {
                entries.push((ri, rj, -k));
            }
        }
        self.factor = Envelope::factor(&diagonal, &entries, "springs")?;
        self.rhs = vec![[0.0; 3]; rows];
        Ok(())
    }

    /// Entries stored in the Cholesky factor.
    pub fn factor_entries(&self) -> usize {
        self.factor.stored()
    }
}

/// One projective-dynamics substep (the factor must match `sub.inv_mass`, see
/// [`Solver::set_inverse_masses`]): the inertial prediction, `iterations` local–global
/// iterations, then `collide` and the velocity update `v = (p − x) / h`.
pub fn step(
    solver: &mut Solver,
    sub: &Substep<'_>,
    state: &mut State,
    scratch: &mut Scratch,
    collide: &mut Collide<'_>,
) {
    let h = sub.h;
    predict(sub, state, scratch);
    solver.y.copy_from_slice(&scratch.p);
    for &(i, target) in sub.targets {
        scratch.p[i] = target;
    }
    let p = &mut scratch.p;
    for _ in 0..solver.iterations {
        for (i, &r) in solver.row.iter().enumerate() {
            if r != HELD {
                let b = solver.y[i] * solver.mass_h2[i];
                solver.rhs[r] = [b.x, b.y, b.z];
            }
        }
        for c in 0..solver.ends.len() {
            let [i, j] = solver.ends[c];
            let (i, j) = (i as usize, j as usize);
            let k = solver.stiffness[c];
            let e = p[i] - p[j];
            let l = e.norm();
            // The local step: the spring's direction at its rest length (any direction will do
            // for a spring of zero length; keep it zero).
            let d = if l > 0.0 {
                e * (k * solver.rest[c] / l)
            } else {
                Vector3::zeros()
            };
            let (ri, rj) = (solver.row[i], solver.row[j]);
            if ri != HELD {
                let mut f = d;
                if rj == HELD {
                    f += p[j] * k;
                }
                let b = &mut solver.rhs[ri];
                b[0] += f.x;
                b[1] += f.y;
                b[2] += f.z;
            }
            if rj != HELD {
                let mut f = -d;
                if ri == HELD {
                    f += p[i] * k;
                }
                let b = &mut solver.rhs[rj];
                b[0] += f.x;
                b[1] += f.y;
                b[2] += f.z;
            }
        }
        solver.factor.solve3(&mut solver.rhs, &mut solver.work);
        for (i, &r) in solver.row.iter().enumerate() {
            if r != HELD {
                let b = solver.rhs[r];
                p[i] = Vector3::new(b[0], b[1], b[2]);
            }
        }
    }
    finish(h, state, scratch, collide);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cloth::integrators::substep::run_held_pair;
    use crate::cloth::model::springs::SpringKind;

    fn spring(i: usize, j: usize, rest: f64, k: f64) -> Spring {
        Spring {
            i,
            j,
            rest,
            stiffness: k,
            damping: 0.0,
            kind: SpringKind::Structural,
        }
    }

    /// A mass hanging from a held point by one spring settles where k (l − L) = m g, the
    /// static equilibrium implicit Euler converges to.
    #[test]
    fn a_hanging_mass_settles_at_the_static_stretch() {
        let (m, k, rest, g) = (0.1, 50.0, 0.2, 9.81);
        let springs = [spring(0, 1, rest, k)];
        let h = 1.0 / 240.0;
        let mut solver = Solver::new(&springs, &[1.0, m], h, 30).unwrap();
        let w = [0.0, 1.0 / m];
        solver.set_inverse_masses(&w).unwrap();
        let state = run_held_pair(
            Vector3::new(0.0, 0.0, -rest),
            1.0 / m,
            (h, Vector3::new(0.0, 0.0, -g), 2400),
            |sub, state, scratch| step(&mut solver, sub, state, scratch, &mut |_, _| {}),
            |_| {},
        );
        let expected = -(rest + m * g / k);
        assert!(
            (state.x[1].z - expected).abs() < 1e-6,
            "{} vs {expected}",
            state.x[1].z
        );
        assert!(state.v[1].norm() < 1e-4);
        assert_eq!(state.x[0], Vector3::zeros());
    }

    /// With one iteration and a linear spring along a fixed line, the step is exactly implicit
    /// Euler on that spring: compare with the closed form of the 1-D implicit update.
    #[test]
    fn one_iteration_on_a_straight_spring_is_implicit_euler() {
        let (m, k, rest, h) = (0.5, 200.0, 1.0, 0.01);
        let springs = [spring(0, 1, rest, k)];
        let mut solver = Solver::new(&springs, &[1.0, m], h, 1).unwrap();
        let w = [0.0, 1.0 / m];
        solver.set_inverse_masses(&w).unwrap();
        let (mut x, mut v) = (1.3, 0.0);
        run_held_pair(
            Vector3::new(x, 0.0, 0.0),
            1.0 / m,
            (h, Vector3::zeros(), 50),
            |sub, state, scratch| step(&mut solver, sub, state, scratch, &mut |_, _| {}),
            |state| {
                // m (x' − x − h v) / h² = −k (x' − L)  ⇒  x' = (m (x + h v) / h² + k L) / (m / h² + k).
                let xn = (m * (x + h * v) / (h * h) + k * rest) / (m / (h * h) + k);
                v = (xn - x) / h;
                x = xn;
                assert!((state.x[1].x - x).abs() < 1e-12, "{} vs {x}", state.x[1].x);
            },
        );
        // Implicit Euler loses energy: the oscillation has shrunk.
        assert!((x - rest).abs() < 0.2);
    }
}
