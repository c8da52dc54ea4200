//! XPBD distance constraints with compliance and damping, one Gauss–Seidel sweep per substep.
//!
//! The sweep's result is that of visiting the springs in the mesh's own order (row by row on a
//! grid, so corrections travel from a held edge across the sheet within one sweep). It is
//! executed level by level: a spring's level is one more than the highest level of the earlier
//! springs it shares a particle with. Springs that share a particle keep their relative order
//! (their levels increase along the mesh order), so each reads exactly the positions it would
//! read in the mesh order, and the output is bit-identical; springs of one level share no
//! particle, so they are projected four at a time, the arithmetic in vector lanes. A 64 × 64
//! grid's 23 938 springs fall into 257 levels.

use nalgebra::Vector3;

use crate::cloth::integrators::substep::{finish, predict, Collide, Scratch, State, Substep};
use crate::cloth::model::attachments::{
    adjacency, project_tethers, straight_is_geodesic, tethers, Tether,
};
use crate::cloth::model::mesh::Mesh;
use crate::cloth::model::springs::Spring;

/// Springs projected together: the width of a vector of four `f64`.
const LANES: usize = 4;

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

/// `LANES` springs of one level (so sharing no particle), field by field.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(32))]
struct Group {
    rest: [f64; LANES],
    damping: [f64; LANES],
    inv_denominator: [f64; LANES],
    /// The particles' inverse masses, as of the last [`Constraints::set_inverse_masses`].
    wi: [f64; LANES],
    wj: [f64; LANES],
    i: [u32; LANES],
    j: [u32; LANES],
}

/// The springs as XPBD constraints for a fixed step `h`, in sweep order.
pub struct Constraints {
    /// Each level's first `LANES · k` springs (in the mesh's order), `LANES` at a time.
    groups: Vec<Group>,
    /// Time-scaled compliance α̃ = 1 / (k h²) of the groups' springs.
    group_compliance: Vec<[f64; LANES]>,
    /// Each level's remaining springs.
    singles: Vec<Record>,
    single_compliance: Vec<f64>,
    /// Level `k` is `groups[levels[k].0..levels[k + 1].0]` and
    /// `singles[levels[k].1..levels[k + 1].1]`.
    levels: Vec<(usize, usize)>,
    /// One more than the highest particle index.
    particles: usize,
}

/// One more than the highest particle index of `springs`.
fn particles(springs: &[Spring]) -> usize {
    springs.iter().map(|s| s.i.max(s.j) + 1).max().unwrap_or(0)
}

/// The sweep order of `springs` on `particles` particles: the permutation (`order[k]` is the
/// spring swept `k`-th) and the level bounds (level `k` is `order[bounds[k]..bounds[k + 1]]`).
fn schedule(springs: &[Spring], particles: usize) -> (Vec<usize>, Vec<usize>) {
    // `next[p]`: the lowest level a later spring touching particle `p` may take.
    let mut next = vec![0usize; particles];
    let level: Vec<usize> = springs
        .iter()
        .map(|s| {
            let l = next[s.i].max(next[s.j]);
            next[s.i] = l + 1;
            next[s.j] = l + 1;
            l
        })
        .collect();
    let count = level.iter().max().map_or(0, |&l| l + 1);
    let mut bounds = vec![0usize; count + 1];
    for &l in &level {
        bounds[l + 1] += 1;
    }
    for k in 0..count {
        bounds[k + 1] += bounds[k];
    }
    let mut fill = bounds.clone();
    let mut order = vec![0usize; springs.len()];
    for (s, &l) in level.iter().enumerate() {
        order[fill[l]] = s;
        fill[l] += 1;
    }
    (order, bounds)
}

/// `1 / ((1 + γ)(w_i + w_j) + α̃)`, or 0 when both particles are held.
fn inverse_denominator(damping: f64, wsum: f64, compliance: f64) -> f64 {
    if wsum == 0.0 {
        0.0
    } else {
        1.0 / ((1.0 + damping) * wsum + compliance)
    }
}

impl Constraints {
    /// Prepares `springs` for step length `h`.
    pub fn new(springs: &[Spring], h: f64) -> Constraints {
        let particles = particles(springs);
        let (order, bounds) = schedule(springs, particles);
        let record = |s: &Spring| Record {
            i: s.i as u32,
            j: s.j as u32,
            rest: s.rest,
            damping: s.damping / (s.stiffness * h),
            inv_denominator: 0.0,
        };
        let compliance = |s: &Spring| 1.0 / (s.stiffness * h * h);
        let mut c = Constraints {
            groups: Vec::new(),
            group_compliance: Vec::new(),
            singles: Vec::new(),
            single_compliance: Vec::new(),
            levels: vec![(0, 0)],
            particles,
        };
        for level in bounds.windows(2) {
            let mut chunks = order[level[0]..level[1]].chunks_exact(LANES);
            for chunk in &mut chunks {
                let mut g = Group::default();
                let mut alpha = [0.0; LANES];
                for (k, &s) in chunk.iter().enumerate() {
                    let r = record(&springs[s]);
                    (g.i[k], g.j[k], g.rest[k], g.damping[k]) = (r.i, r.j, r.rest, r.damping);
                    alpha[k] = compliance(&springs[s]);
                }
                c.groups.push(g);
                c.group_compliance.push(alpha);
            }
            for &s in chunks.remainder() {
                c.singles.push(record(&springs[s]));
                c.single_compliance.push(compliance(&springs[s]));
            }
            c.levels.push((c.groups.len(), c.singles.len()));
        }
        c
    }

    /// Updates the cached denominators for inverse masses `w` (call when grasps change).
    pub fn set_inverse_masses(&mut self, w: &[f64]) {
        for (g, alpha) in self.groups.iter_mut().zip(&self.group_compliance) {
            for k in 0..LANES {
                g.wi[k] = w[g.i[k] as usize];
                g.wj[k] = w[g.j[k] as usize];
                g.inv_denominator[k] =
                    inverse_denominator(g.damping[k], g.wi[k] + g.wj[k], alpha[k]);
            }
        }
        for (r, &alpha) in self.singles.iter_mut().zip(&self.single_compliance) {
            let wsum = w[r.i as usize] + w[r.j as usize];
            r.inv_denominator = inverse_denominator(r.damping, wsum, alpha);
        }
    }
}

/// Projects one spring of inverse masses `wi`, `wj` (`r.inv_denominator` must be theirs).
#[inline(always)]
fn project_spring(
    r: &Record,
    (wi, wj): (f64, f64),
    p: &mut [Vector3<f64>],
    x_prev: &[Vector3<f64>],
) {
    if r.inv_denominator == 0.0 {
        return;
    }
    let (i, j) = (r.i as usize, r.j as usize);
    let d = p[j] - p[i];
    let l = d.norm();
    if l == 0.0 {
        return;
    }
    let n = d * (1.0 / l);
    let relative = (p[j] - x_prev[j] - p[i] + x_prev[i]).dot(&n);
    let dl = -(l - r.rest + r.damping * relative) * r.inv_denominator;
    p[i] -= n * (wi * dl);
    p[j] += n * (wj * dl);
}

/// Projects one spring, its particles' inverse masses read from `w`.
#[inline(always)]
fn project_one(r: &Record, w: &[f64], p: &mut [Vector3<f64>], x_prev: &[Vector3<f64>]) {
    project_spring(r, (w[r.i as usize], w[r.j as usize]), p, x_prev);
}

/// Projects a group's springs one after the other.
#[inline(always)]
fn project_group(g: &Group, p: &mut [Vector3<f64>], x_prev: &[Vector3<f64>]) {
    for k in 0..LANES {
        let r = Record {
            i: g.i[k],
            j: g.j[k],
            rest: g.rest[k],
            damping: g.damping[k],
            inv_denominator: g.inv_denominator[k],
        };
        project_spring(&r, (g.wi[k], g.wj[k]), p, x_prev);
    }
}

/// The sweep with one spring at a time.
fn sweep_scalar(c: &Constraints, w: &[f64], p: &mut [Vector3<f64>], x_prev: &[Vector3<f64>]) {
    for bounds in c.levels.windows(2) {
        for g in &c.groups[bounds[0].0..bounds[1].0] {
            project_group(g, p, x_prev);
        }
        for r in &c.singles[bounds[0].1..bounds[1].1] {
            project_one(r, w, p, x_prev);
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod lanes;

/// One Gauss–Seidel sweep over the constraints, level by level: groups in vector lanes when the
/// processor has AVX2, one spring at a time otherwise (the same bits either way).
fn sweep(c: &Constraints, w: &[f64], p: &mut [Vector3<f64>], x_prev: &[Vector3<f64>]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2, checked just above.
        return unsafe { lanes::sweep(c, w, p, x_prev) };
    }
    sweep_scalar(c, w, p, x_prev);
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
    predict(sub, state, scratch);
    for &(i, target) in sub.targets {
        scratch.p[i] = target;
    }
    sweep(constraints, sub.inv_mass, &mut scratch.p, &scratch.x_prev);
    project_tethers(tethers, &mut scratch.p);
    finish(sub.h, state, scratch, collide);
}

/// Settings of XPBD.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct XpbdSettings {
    /// Whether held particles get long-range attachments (tethers) to the free ones.
    pub long_range_attachments: bool,
}

impl Default for XpbdSettings {
    fn default() -> Self {
        XpbdSettings {
            long_range_attachments: true,
        }
    }
}

/// Long-range attachments: what the tethers of a new set of held particles are computed from.
struct Attachments {
    adjacency: Vec<Vec<(usize, f64)>>,
    rest: Vec<Vector3<f64>>,
    straight: bool,
}

/// XPBD for one run: the constraints for its step length and the tethers of the held
/// particles.
pub struct Xpbd {
    constraints: Constraints,
    attachments: Option<Attachments>,
    tethers: Vec<Tether>,
}

impl Xpbd {
    /// Prepares `springs` on `mesh` (whose `edges` are `(i, j, rest length)`) for step length
    /// `h`, nothing held.
    pub fn new(
        mesh: &Mesh,
        springs: &[Spring],
        edges: &[(usize, usize, f64)],
        h: f64,
        settings: XpbdSettings,
    ) -> Xpbd {
        let mut constraints = Constraints::new(springs, h);
        let w: Vec<f64> = mesh.mass.iter().map(|m| 1.0 / m).collect();
        constraints.set_inverse_masses(&w);
        let attachments = settings.long_range_attachments.then(|| Attachments {
            adjacency: adjacency(mesh.len(), edges),
            rest: mesh.rest.clone(),
            straight: straight_is_geodesic(&mesh.rest, &mesh.triangles, mesh.area()),
        });
        Xpbd {
            constraints,
            attachments,
            tethers: Vec::new(),
        }
    }

    /// Updates the constraints for inverse masses `w` and the tethers for the held `anchors`.
    pub fn hold(&mut self, w: &[f64], anchors: &[usize]) {
        self.constraints.set_inverse_masses(w);
        if let Some(a) = &self.attachments {
            self.tethers = tethers(&a.adjacency, &a.rest, anchors, a.straight);
        }
    }

    /// One XPBD substep (see [`step`]).
    pub fn step(
        &self,
        sub: &Substep<'_>,
        state: &mut State,
        scratch: &mut Scratch,
        collide: &mut Collide<'_>,
    ) {
        step(
            &self.constraints,
            &self.tethers,
            sub,
            state,
            scratch,
            collide,
        );
    }
}

#[cfg(test)]
mod tests;
