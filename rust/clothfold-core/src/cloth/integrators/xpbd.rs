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

use crate::cloth::integrators::method::XpbdSettings;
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

/// The sweep with each group's springs in the lanes of AVX2 vectors: the same IEEE operations
/// as [`project_one`]'s, lane by lane (no fused multiply-add), so the same bits.
#[cfg(target_arch = "x86_64")]
mod lanes {
    use std::arch::x86_64::*;

    use nalgebra::Vector3;

    use super::{project_one, Constraints, Group};

    const _: () = assert!(std::mem::size_of::<Vector3<f64>>() == 3 * 8);

    /// The x, y and z of particles `idx` of the packed coordinates `q`.
    ///
    /// # Safety
    /// Every `idx[k]` must be a particle of `q`, and the processor must have AVX2.
    #[inline(always)]
    unsafe fn load(q: *const f64, idx: &[u32; 4]) -> [__m256d; 3] {
        let at = |k: usize| q.add(3 * idx[k] as usize);
        let even = _mm256_insertf128_pd(
            _mm256_castpd128_pd256(_mm_loadu_pd(at(0))),
            _mm_loadu_pd(at(2)),
            1,
        );
        let odd = _mm256_insertf128_pd(
            _mm256_castpd128_pd256(_mm_loadu_pd(at(1))),
            _mm_loadu_pd(at(3)),
            1,
        );
        [
            _mm256_unpacklo_pd(even, odd),
            _mm256_unpackhi_pd(even, odd),
            _mm256_set_pd(*at(3).add(2), *at(2).add(2), *at(1).add(2), *at(0).add(2)),
        ]
    }

    /// Writes `v` to particles `idx` of `q`.
    ///
    /// # Safety
    /// As [`load`].
    #[inline(always)]
    unsafe fn store(q: *mut f64, idx: &[u32; 4], v: [__m256d; 3]) {
        let at = |k: usize| q.add(3 * idx[k] as usize);
        let even = _mm256_unpacklo_pd(v[0], v[1]);
        let odd = _mm256_unpackhi_pd(v[0], v[1]);
        _mm_storeu_pd(at(0), _mm256_castpd256_pd128(even));
        _mm_storeu_pd(at(2), _mm256_extractf128_pd(even, 1));
        _mm_storeu_pd(at(1), _mm256_castpd256_pd128(odd));
        _mm_storeu_pd(at(3), _mm256_extractf128_pd(odd, 1));
        let mut z = [0.0; 4];
        _mm256_storeu_pd(z.as_mut_ptr(), v[2]);
        for (k, &zk) in z.iter().enumerate() {
            *at(k).add(2) = zk;
        }
    }

    /// Projects a group's four springs at once.
    ///
    /// # Safety
    /// The group's particles must be particles of `p` and `x_prev`, and the processor must have
    /// AVX2.
    #[inline(always)]
    unsafe fn project(g: &Group, p: *mut f64, x_prev: *const f64) {
        let pi = load(p, &g.i);
        let pj = load(p, &g.j);
        let xi = load(x_prev, &g.i);
        let xj = load(x_prev, &g.j);
        let d = [0, 1, 2].map(|c| _mm256_sub_pd(pj[c], pi[c]));
        let v = [0, 1, 2]
            .map(|c| _mm256_add_pd(_mm256_sub_pd(_mm256_sub_pd(pj[c], xj[c]), pi[c]), xi[c]));
        let square = |a: [__m256d; 3], b: [__m256d; 3]| {
            _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(a[0], b[0]), _mm256_mul_pd(a[1], b[1])),
                _mm256_mul_pd(a[2], b[2]),
            )
        };
        let l = _mm256_sqrt_pd(square(d, d));
        let inv = _mm256_div_pd(_mm256_set1_pd(1.0), l);
        let n = d.map(|dc| _mm256_mul_pd(dc, inv));
        let relative = square(v, n);
        let rest = _mm256_load_pd(g.rest.as_ptr());
        let damping = _mm256_load_pd(g.damping.as_ptr());
        let inv_den = _mm256_load_pd(g.inv_denominator.as_ptr());
        let stretch = _mm256_add_pd(_mm256_sub_pd(l, rest), _mm256_mul_pd(damping, relative));
        let dl = _mm256_mul_pd(_mm256_xor_pd(stretch, _mm256_set1_pd(-0.0)), inv_den);
        let si = _mm256_mul_pd(_mm256_load_pd(g.wi.as_ptr()), dl);
        let sj = _mm256_mul_pd(_mm256_load_pd(g.wj.as_ptr()), dl);
        let zero = _mm256_setzero_pd();
        let active = _mm256_and_pd(
            _mm256_cmp_pd::<_CMP_NEQ_UQ>(inv_den, zero),
            _mm256_cmp_pd::<_CMP_NEQ_UQ>(l, zero),
        );
        let new_i = [0, 1, 2].map(|c| {
            _mm256_blendv_pd(pi[c], _mm256_sub_pd(pi[c], _mm256_mul_pd(n[c], si)), active)
        });
        let new_j = [0, 1, 2].map(|c| {
            _mm256_blendv_pd(pj[c], _mm256_add_pd(pj[c], _mm256_mul_pd(n[c], sj)), active)
        });
        store(p, &g.i, new_i);
        store(p, &g.j, new_j);
    }

    /// The sweep, groups in vector lanes.
    ///
    /// # Safety
    /// The processor must have AVX2 (the particles are checked).
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn sweep(
        c: &Constraints,
        w: &[f64],
        p: &mut [Vector3<f64>],
        x_prev: &[Vector3<f64>],
    ) {
        assert!(c.particles <= p.len() && c.particles <= x_prev.len() && c.particles <= w.len());
        for bounds in c.levels.windows(2) {
            let (q, x) = (p.as_mut_ptr() as *mut f64, x_prev.as_ptr() as *const f64);
            for g in &c.groups[bounds[0].0..bounds[1].0] {
                // SAFETY: every particle of every group is below `c.particles` (checked above),
                // a group's particles are distinct, and the processor has AVX2.
                unsafe { project(g, q, x) };
            }
            for r in &c.singles[bounds[0].1..bounds[1].1] {
                project_one(r, w, p, x_prev);
            }
        }
    }
}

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
mod tests {
    use super::*;
    use crate::cloth::model::mesh::{grid, Mesh, Plane};
    use crate::cloth::model::springs::{grid_springs, Material};
    use crate::cloth::test_rng::uniform;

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

    /// The sweep as it was before the level schedule: one spring after the other in the
    /// mesh's order.
    fn sweep_in_mesh_order(
        springs: &[Spring],
        h: f64,
        w: &[f64],
        p: &mut [Vector3<f64>],
        x_prev: &[Vector3<f64>],
    ) {
        for s in springs {
            let damping = s.damping / (s.stiffness * h);
            let alpha = 1.0 / (s.stiffness * h * h);
            let r = Record {
                i: s.i as u32,
                j: s.j as u32,
                rest: s.rest,
                damping,
                inv_denominator: inverse_denominator(damping, w[s.i] + w[s.j], alpha),
            };
            project_one(&r, w, p, x_prev);
        }
    }

    fn bits(x: &[Vector3<f64>]) -> Vec<u64> {
        x.iter()
            .flat_map(|p| p.iter().map(|c| c.to_bits()))
            .collect()
    }

    #[test]
    fn a_level_shares_no_particle_and_shared_particles_keep_the_mesh_order() {
        let mut rand = uniform(0x9e37_79b9_7f4a_7c15);
        for trial in 0..50 {
            let particles = 2 + trial % 17;
            let springs: Vec<Spring> = (0..3 * particles)
                .map(|_| {
                    let i = (rand() * particles as f64) as usize;
                    let j = (i + 1 + (rand() * (particles - 1) as f64) as usize) % particles;
                    Spring {
                        i,
                        j,
                        rest: 0.1,
                        stiffness: 1.0,
                        damping: 0.0,
                        kind: crate::cloth::model::springs::SpringKind::Structural,
                    }
                })
                .collect();
            let (order, bounds) = schedule(&springs, particles);
            let mut sorted = order.clone();
            sorted.sort_unstable();
            assert_eq!(sorted, (0..springs.len()).collect::<Vec<_>>());
            assert_eq!(*bounds.last().unwrap(), springs.len());
            for level in bounds.windows(2) {
                let mut seen = std::collections::HashSet::new();
                for &k in &order[level[0]..level[1]] {
                    assert!(seen.insert(springs[k].i), "trial {trial}");
                    assert!(seen.insert(springs[k].j), "trial {trial}");
                }
            }
            let mut position = vec![0; springs.len()];
            for (at, &k) in order.iter().enumerate() {
                position[k] = at;
            }
            for a in 0..springs.len() {
                for b in a + 1..springs.len() {
                    let (sa, sb) = (&springs[a], &springs[b]);
                    if [sa.i, sa.j].iter().any(|q| *q == sb.i || *q == sb.j) {
                        assert!(position[a] < position[b], "trial {trial}: {a} {b}");
                    }
                }
            }
        }
    }

    #[test]
    fn the_grid_sweeps_in_four_n_plus_one_levels() {
        let (_, springs) = sheet(64, 64);
        let (_, bounds) = schedule(&springs, 64 * 64);
        assert_eq!(bounds.len() - 1, 4 * 64 + 1);
    }

    #[test]
    fn the_level_sweep_gives_the_mesh_order_sweeps_bits() {
        let mut rand = uniform(0x1234_5678_9abc_def1);
        for (nx, ny) in [(9, 7), (2, 2), (17, 3), (32, 32)] {
            let (mesh, springs) = sheet(nx, ny);
            let h = 1e-3;
            let mut c = Constraints::new(&springs, h);
            let mut w: Vec<f64> = mesh.mass.iter().map(|m| 1.0 / m).collect();
            // Two held particles, one spring between held ones, and a spring of zero length.
            w[0] = 0.0;
            w[1] = 0.0;
            c.set_inverse_masses(&w);
            let x_prev = mesh.rest.clone();
            let mut start: Vec<Vector3<f64>> = x_prev
                .iter()
                .map(|p| p + Vector3::new(rand() - 0.5, rand() - 0.5, rand() - 0.5) * 0.02)
                .collect();
            start[nx] = start[0];
            let (mut a, mut b, mut k) = (start.clone(), start.clone(), start);
            for _ in 0..5 {
                sweep_in_mesh_order(&springs, h, &w, &mut a, &x_prev);
                sweep(&c, &w, &mut b, &x_prev);
                sweep_scalar(&c, &w, &mut k, &x_prev);
            }
            assert_eq!(bits(&a), bits(&b), "{nx} x {ny}");
            assert_eq!(bits(&a), bits(&k), "{nx} x {ny}");
        }
    }
}
