//! Symplectic (semi-implicit) Euler on the full force model: the validation reference.

use crate::cloth::integrators::substep::{Collide, Scratch, State, Substep};
use crate::cloth::model::springs::Spring;

/// The explicit reference for one run: the springs and the particle masses.
pub struct Symplectic {
    springs: Vec<Spring>,
    mass: Vec<f64>,
}

impl Symplectic {
    /// Steps `springs` on particles of masses `mass`.
    pub fn new(springs: &[Spring], mass: &[f64]) -> Symplectic {
        Symplectic {
            springs: springs.to_vec(),
            mass: mass.to_vec(),
        }
    }

    /// One step (see [`step`]).
    pub fn step(
        &self,
        sub: &Substep<'_>,
        state: &mut State,
        scratch: &mut Scratch,
        collide: &mut Collide<'_>,
    ) {
        step(&self.springs, &self.mass, sub, state, scratch, collide);
    }
}

/// One step: forces at (x, v), then `v += h F / m`, `x += h v`; held particles move to their
/// targets with the velocity that takes them there; `collide` projects positions, and a particle
/// it moved gets the velocity of the projected motion.
pub fn step(
    springs: &[Spring],
    mass: &[f64],
    sub: &Substep<'_>,
    state: &mut State,
    scratch: &mut Scratch,
    collide: &mut Collide<'_>,
) {
    let h = sub.h;
    let n = state.x.len();
    let force = &mut scratch.p;
    force.copy_from_slice(sub.external);
    for s in springs {
        let d = state.x[s.j] - state.x[s.i];
        let l = d.norm();
        if l == 0.0 {
            continue;
        }
        let u = d / l;
        let f = s.stiffness * (l - s.rest) + s.damping * (state.v[s.j] - state.v[s.i]).dot(&u);
        force[s.i] += u * f;
        force[s.j] -= u * f;
    }
    let keep = 1.0 - sub.velocity_damping * h;
    for i in 0..n {
        scratch.x_prev[i] = state.x[i];
        if sub.inv_mass[i] > 0.0 {
            state.v[i] = (state.v[i] + (sub.gravity + force[i] / mass[i]) * h) * keep;
            state.x[i] += state.v[i] * h;
        }
    }
    for &(i, target) in sub.targets {
        state.v[i] = (target - state.x[i]) / h;
        state.x[i] = target;
    }
    let before = state.x.clone();
    collide(&mut state.x, &scratch.x_prev);
    for (i, b) in before.iter().enumerate() {
        if state.x[i] != *b {
            state.v[i] = (state.x[i] - scratch.x_prev[i]) / h;
        }
    }
}
