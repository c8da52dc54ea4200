//! What the integrators share: the state, one substep's inputs, the scratch buffers, the
//! inertial prediction and the end of a position-based substep.

use nalgebra::Vector3;

/// Particle positions and velocities.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Positions (m).
    pub x: Vec<Vector3<f64>>,
    /// Velocities (m/s).
    pub v: Vec<Vector3<f64>>,
}

/// The inputs of one substep that do not depend on the method.
pub struct Substep<'a> {
    /// Step length (s).
    pub h: f64,
    /// Gravity (m/s²).
    pub gravity: Vector3<f64>,
    /// External forces per particle (air), N.
    pub external: &'a [Vector3<f64>],
    /// Inverse masses; 0 for a held particle.
    pub inv_mass: &'a [f64],
    /// Held particles and where they are at the end of the substep.
    pub targets: &'a [(usize, Vector3<f64>)],
    /// Global velocity damping rate (1/s): `v ← v (1 − rate h)`.
    pub velocity_damping: f64,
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

/// The contact stage: projects the predicted positions (first argument) out of the table,
/// obstacles and other layers, given the positions at the start of the substep (second).
pub type Collide<'a> = dyn FnMut(&mut [Vector3<f64>], &[Vector3<f64>]) + 'a;

/// The end of a substep of the methods that predict positions (XPBD, projective dynamics,
/// implicit Euler): `collide` projects the predicted positions `scratch.p` out of the table, obstacles and
/// other layers (with friction), then `v = (p − x_prev) / h` and `x = p`.
pub fn finish(h: f64, state: &mut State, scratch: &mut Scratch, collide: &mut Collide<'_>) {
    let p = &mut scratch.p;
    collide(p, &scratch.x_prev);
    let inv_h = 1.0 / h;
    for (((x, v), p), x_prev) in state
        .x
        .iter_mut()
        .zip(state.v.iter_mut())
        .zip(p.iter())
        .zip(&scratch.x_prev)
    {
        *v = (p - x_prev) * inv_h;
        *x = *p;
    }
}

/// A test scene of two particles: 0 held at the origin, 1 (inverse mass `w1`) starting at rest at
/// `x1`, no external forces. Runs `steps` substeps of length `h` under `gravity` with `step`,
/// calling `after` with the state after each; returns the final state.
#[cfg(test)]
pub(crate) fn run_held_pair(
    x1: Vector3<f64>,
    w1: f64,
    (h, gravity, steps): (f64, Vector3<f64>, usize),
    mut step: impl FnMut(&Substep<'_>, &mut State, &mut Scratch),
    mut after: impl FnMut(&State),
) -> State {
    let mut state = State {
        x: vec![Vector3::zeros(), x1],
        v: vec![Vector3::zeros(); 2],
    };
    let mut scratch = Scratch::new(2);
    let external = [Vector3::zeros(); 2];
    let targets = [(0, Vector3::zeros())];
    let w = [0.0, w1];
    for _ in 0..steps {
        let sub = Substep {
            h,
            gravity,
            external: &external,
            inv_mass: &w,
            targets: &targets,
            velocity_damping: 0.0,
        };
        step(&sub, &mut state, &mut scratch);
        after(&state);
    }
    state
}
