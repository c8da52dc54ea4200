//! Self-collision: particle–triangle repulsion that keeps folded layers a thickness apart.
//!
//! Once per output frame a box tree over the triangles' bounding boxes (grown by the thickness
//! and the distance the cloth can travel in a frame) gives the candidate particle–triangle pairs;
//! every substep then projects each close pair apart along the triangle's normal, on the side
//! the particle was on at the start of the substep (so a layer that would cross within a
//! substep is pushed back). A particle never collides with its own triangles or with triangles
//! that touch its mesh neighbours up to two edges away (folds that tight are beyond the
//! bending springs anyway, and on a flat sheet those pairs would only cost time). A triangle's
//! normals and barycentric frame are computed once per substep for all its pairs, and again only
//! after a contact has moved one of its vertices, so the pairs see exactly what they would see
//! computing them each on its own.

use nalgebra::Vector3;

use crate::cloth::collision::triangle_tree::{overlap, triangle_boxes, TriangleTree};
use crate::cloth::simd::avx2_dispatch;

/// Candidate pairs and the exclusion data of self-collision.
pub struct SelfCollision {
    /// Minimum distance kept between a particle and a non-neighbouring triangle (m).
    pub thickness: f64,
    /// How far (as a fraction of the mean edge) the boxes of the reusable pair list reach
    /// beyond the frame's own boxes; 0 searches afresh every frame.
    pub margin: f64,
    /// How many frames ahead the boxes of the reusable pair list also reach along each
    /// particle's velocity relative to the cloth's mean (0: no further than the margin).
    pub ahead: f64,
    neighbours: Vec<Vec<u32>>,
    pairs: Vec<(u32, u32)>,
    /// The distinct triangles of `pairs`, ascending.
    pair_triangles: Vec<u32>,
    planes: PlaneCache,
    /// Every pair whose reach boxes overlapped at the last full search, in pair order.
    reach: Vec<(u32, u32)>,
    /// The particles' reach boxes at the last full search.
    reach_lo: Vec<Vector3<f64>>,
    reach_hi: Vec<Vector3<f64>>,
    tree: Option<TriangleTree>,
    searches: usize,
    scratch: Scratch,
}

/// Buffers of the pair search, kept between frames.
#[derive(Default)]
struct Scratch {
    lo: Vec<Vector3<f64>>,
    hi: Vec<Vector3<f64>>,
    tri_lo: Vec<Vector3<f64>>,
    tri_hi: Vec<Vector3<f64>>,
    stack: Vec<u32>,
    near: Vec<u32>,
    found: Vec<u32>,
}

impl SelfCollision {
    /// Prepares self-collision for `n` particles joined by the mesh `edges`, with the default
    /// reuse margin (half the mean edge).
    pub fn new(n: usize, edges: &[(usize, usize)], thickness: f64) -> SelfCollision {
        let mut neighbours = vec![Vec::new(); n];
        for &(i, j) in edges {
            neighbours[i].push(j as u32);
            neighbours[j].push(i as u32);
        }
        let ring: Vec<Vec<u32>> = neighbours.clone();
        for (i, nb) in neighbours.iter_mut().enumerate() {
            let first: Vec<u32> = nb.clone();
            for j in first {
                nb.extend(
                    ring[j as usize]
                        .iter()
                        .copied()
                        .filter(|&k| k as usize != i),
                );
            }
            nb.sort_unstable();
            nb.dedup();
        }
        SelfCollision {
            thickness,
            margin: DEFAULT_MARGIN,
            ahead: DEFAULT_AHEAD,
            neighbours,
            pairs: Vec::new(),
            pair_triangles: Vec::new(),
            planes: PlaneCache::default(),
            reach: Vec::new(),
            reach_lo: Vec::new(),
            reach_hi: Vec::new(),
            tree: None,
            searches: 0,
            scratch: Scratch::default(),
        }
    }

    /// Number of candidate pairs found by the last [`SelfCollision::find_pairs`].
    pub fn candidates(&self) -> usize {
        self.pairs.len()
    }

    /// The candidate pairs `(particle, triangle)` of the last [`SelfCollision::find_pairs`],
    /// by particle, then triangle.
    pub fn pairs(&self) -> &[(u32, u32)] {
        &self.pairs
    }

    /// How many full searches have run so far (the other frames reused a list).
    pub fn searches(&self) -> usize {
        self.searches
    }

    /// Rebuilds the candidate pairs for positions `x` and velocities `v` over the coming
    /// `dt`: each particle's and triangle's box covers its straight-line motion over `dt`, grown
    /// by half that motion (for acceleration), `slack` and the thickness; a pair is a candidate
    /// when the particle's box overlaps the triangle's and the particle is not a mesh
    /// neighbour of it.
    ///
    /// The pairs come from a list kept between frames (a Verlet list): a full search with
    /// every particle's box stretched along its relative velocity over [`SelfCollision::ahead`]
    /// frames and grown by `margin` times the mean edge (its reach box) finds every pair that
    /// can be a candidate while each particle's box stays inside its reach box, and each frame
    /// filters that list by the exact box test. Only when some particle's box leaves its reach
    /// box is the list searched afresh (a [`TriangleTree`] of the triangles' reach boxes,
    /// queried with each particle's). The result is the same pairs in the same order as a
    /// full search every frame.
    pub fn find_pairs(
        &mut self,
        x: &[Vector3<f64>],
        v: &[Vector3<f64>],
        triangles: &[[usize; 3]],
        dt: f64,
        slack: f64,
    ) {
        let n = x.len();
        let s = &mut self.scratch;
        let vc = relative_boxes(x, v, dt, 0.5 * self.thickness + slack, &mut s.lo, &mut s.hi);
        let inside = self.reach_lo.len() == n
            && (0..n).all(|i| {
                let (lo, hi) = (&s.lo[i], &s.hi[i]);
                let (l, h) = (&self.reach_lo[i], &self.reach_hi[i]);
                lo.x >= l.x
                    && lo.y >= l.y
                    && lo.z >= l.z
                    && hi.x <= h.x
                    && hi.y <= h.y
                    && hi.z <= h.z
            });
        if !inside {
            let mut total = 0.0;
            for t in triangles {
                total += (x[t[0]] - x[t[1]]).norm()
                    + (x[t[1]] - x[t[2]]).norm()
                    + (x[t[2]] - x[t[0]]).norm();
            }
            let mean_edge = total / (3.0 * triangles.len().max(1) as f64);
            let grow = self.margin * mean_edge;
            self.reach_lo.clear();
            self.reach_hi.clear();
            for ((l, h), w) in s.lo.iter().zip(&s.hi).zip(v) {
                let d = (w - vc) * (dt * self.ahead);
                self.reach_lo.push(l.inf(&(l + d)).add_scalar(-grow));
                self.reach_hi.push(h.sup(&(h + d)).add_scalar(grow));
            }
            let reach = (&self.reach_lo[..], &self.reach_hi[..]);
            triangle_boxes(triangles, reach, &mut s.tri_lo, &mut s.tri_hi);
            let tree = self
                .tree
                .get_or_insert_with(|| TriangleTree::new(x, triangles));
            tree.refit(&s.tri_lo, &s.tri_hi);
            search(
                tree,
                &self.neighbours,
                triangles,
                (&self.reach_lo, &self.reach_hi),
                s,
                &mut self.reach,
            );
            self.searches += 1;
        }
        let s = &mut self.scratch;
        triangle_boxes(triangles, (&s.lo, &s.hi), &mut s.tri_lo, &mut s.tri_hi);
        self.pairs.clear();
        for &(q, f) in &self.reach {
            let (qi, fi) = (q as usize, f as usize);
            if overlap(&s.lo[qi], &s.hi[qi], &s.tri_lo[fi], &s.tri_hi[fi]) {
                self.pairs.push((q, f));
            }
        }
        self.pair_triangles.clear();
        self.pair_triangles
            .extend(self.pairs.iter().map(|&(_, f)| f));
        self.pair_triangles.sort_unstable();
        self.pair_triangles.dedup();
    }

    /// Projects the candidate pairs apart; returns how many were in contact.
    pub fn project(
        &mut self,
        triangles: &[[usize; 3]],
        inv_mass: &[f64],
        p: &mut [Vector3<f64>],
        x_prev: &[Vector3<f64>],
    ) -> usize {
        self.planes
            .start(p.len(), triangles, &self.pair_triangles, x_prev);
        project_pairs(
            self.thickness,
            &self.pairs,
            triangles,
            &mut self.planes,
            inv_mass,
            p,
            x_prev,
        )
    }
}

avx2_dispatch! {
    /// Projects `pairs` at least `thickness` apart (`planes`: started for this substep); returns
    /// how many were in contact.
    fn project_pairs(
        thickness: f64,
        pairs: &[(u32, u32)],
        triangles: &[[usize; 3]],
        planes: &mut PlaneCache,
        inv_mass: &[f64],
        p: &mut [Vector3<f64>],
        x_prev: &[Vector3<f64>],
    ) -> usize as project_pairs_kernel {
        let mut contacts = 0;
        for &(q, f) in pairs {
            let q = q as usize;
            let t = triangles[f as usize];
            let (a, b, c) = (t[0], t[1], t[2]);
            let plane = planes.get(f as usize, t, p);
            if plane.degenerate {
                continue;
            }
            let n = plane.n;
            let prev_side = (x_prev[q] - x_prev[a]).dot(&planes.prev[f as usize]);
            let sign = if prev_side >= 0.0 { 1.0 } else { -1.0 };
            // The distance from the triangle's plane, as `s` below up to rounding: most pairs
            // are clearly farther than a thickness on their side and need no projection.
            if (p[q] - p[a]).dot(&n) * sign >= thickness * (1.0 + CLEARLY) {
                continue;
            }
            let Some(bary) = plane.barycentric(&p[q], &p[a]) else {
                continue;
            };
            if bary.iter().any(|&w| !(-0.05..=1.05).contains(&w)) {
                continue;
            }
            let s = (p[q] - (p[a] * bary[0] + p[b] * bary[1] + p[c] * bary[2])).dot(&n) * sign;
            if s >= thickness {
                continue;
            }
            let ws = [inv_mass[a], inv_mass[b], inv_mass[c]];
            let denom = inv_mass[q]
                + ws[0] * bary[0] * bary[0]
                + ws[1] * bary[1] * bary[1]
                + ws[2] * bary[2] * bary[2];
            if denom == 0.0 {
                continue;
            }
            contacts += 1;
            let lambda = (thickness - s) / denom;
            let dir = n * sign;
            p[q] += dir * (lambda * inv_mass[q]);
            for k in 0..3 {
                p[t[k]] -= dir * (lambda * ws[k] * bary[k]);
            }
            planes.moved(&[q, a, b, c]);
        }
        contacts
    }
}

/// The default reuse margin of the pair list, as a fraction of the mean edge.
pub const DEFAULT_MARGIN: f64 = 0.5;

/// The relative margin by which a pair must clear the thickness to be skipped before its
/// barycentric coordinates are computed (far above the rounding of either distance).
const CLEARLY: f64 = 1e-6;

/// The default look-ahead of the pair list's reach boxes, in frames.
pub const DEFAULT_AHEAD: f64 = 2.0;

/// Each particle's box for the coming `dt` in the frame of the cloth's mean position and mean
/// velocity: its straight-line motion relative to the mean over `dt`, grown by half that motion
/// (for acceleration) and `grow`. Overlaps are unchanged by a common translation, and whether
/// two points come close over `dt` is unchanged by a common velocity, so these boxes are as
/// conservative as boxes in the world frame, but a cloth falling or carried as a whole keeps
/// them small and still. Returns the mean velocity.
#[inline(never)]
fn relative_boxes(
    x: &[Vector3<f64>],
    v: &[Vector3<f64>],
    dt: f64,
    grow: f64,
    lo: &mut Vec<Vector3<f64>>,
    hi: &mut Vec<Vector3<f64>>,
) -> Vector3<f64> {
    let n = x.len().max(1) as f64;
    let xc = x.iter().fold(Vector3::zeros(), |a, p| a + p) / n;
    let vc = v.iter().fold(Vector3::zeros(), |a, p| a + p) / n;
    lo.clear();
    hi.clear();
    for (p, w) in x.iter().zip(v) {
        let d = (w - vc) * dt;
        let g = grow + 0.5 * d.norm();
        let start = p - xc;
        let end = start + d;
        lo.push(start.inf(&end).add_scalar(-g));
        hi.push(start.sup(&end).add_scalar(g));
    }
    vc
}

avx2_dispatch! {
    /// Every pair `(particle q, triangle f)` whose box `lo[q]..hi[q]` (`boxes`) overlaps the
    /// triangle's (`s.tri_lo[f]..s.tri_hi[f]`, the union of its vertices' boxes, to which `tree`
    /// is refitted) with `q` not touching `f` nor any of its `neighbours`, by particle then
    /// triangle.
    fn search(
        tree: &TriangleTree,
        neighbours: &[Vec<u32>],
        triangles: &[[usize; 3]],
        boxes: (&[Vector3<f64>], &[Vector3<f64>]),
        s: &mut Scratch,
        out: &mut Vec<(u32, u32)>,
    ) as search_kernel {
        let (lo, hi) = boxes;
        let Scratch {
            tri_lo,
            tri_hi,
            stack,
            near,
            found,
            ..
        } = s;
        let n = lo.len();
        out.clear();
        near.clear();
        near.resize(n, u32::MAX);
        for q in 0..n {
            let (ql, qh) = (&lo[q], &hi[q]);
            found.clear();
            near[q] = q as u32;
            for &k in &neighbours[q] {
                near[k as usize] = q as u32;
            }
            tree.query(ql, qh, stack, |f| {
                let fi = f as usize;
                if overlap(ql, qh, &tri_lo[fi], &tri_hi[fi])
                    && triangles[fi].iter().all(|&v| near[v] != q as u32)
                {
                    found.push(f);
                }
            });
            found.sort_unstable();
            out.extend(found.iter().map(|&f| (q as u32, f)));
        }
    }
}

/// What the projection needs of a triangle `(a, b, c)` at the current positions, whatever the
/// particle: its unit normal and the parts of the barycentric coordinates that depend on the
/// triangle alone.
#[derive(Debug, Clone, Copy, Default)]
struct Plane {
    /// The cross product of the edges is zero (no normal).
    degenerate: bool,
    n: Vector3<f64>,
    e0: Vector3<f64>,
    e1: Vector3<f64>,
    d00: f64,
    d01: f64,
    d11: f64,
    det: f64,
}

impl Plane {
    #[inline(always)]
    fn new(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>) -> Plane {
        let (e0, e1) = (b - a, c - a);
        let cross = e0.cross(&e1);
        let len = cross.norm();
        let (d00, d01, d11) = (e0.dot(&e0), e0.dot(&e1), e1.dot(&e1));
        Plane {
            degenerate: len == 0.0,
            n: cross / len,
            e0,
            e1,
            d00,
            d01,
            d11,
            det: d00 * d11 - d01 * d01,
        }
    }

    /// Barycentric coordinates of the projection of `q` onto the plane (`a`: the first vertex).
    #[inline(always)]
    fn barycentric(&self, q: &Vector3<f64>, a: &Vector3<f64>) -> Option<[f64; 3]> {
        let d = q - a;
        let (d20, d21) = (d.dot(&self.e0), d.dot(&self.e1));
        if self.det <= 0.0 {
            return None;
        }
        let v = (self.d11 * d20 - self.d01 * d21) / self.det;
        let w = (self.d00 * d21 - self.d01 * d20) / self.det;
        Some([1.0 - v - w, v, w])
    }
}

/// Each triangle's [`Plane`], computed at most once per substep and again only after a contact
/// has moved one of its vertices, so that the many pairs sharing a triangle share its work.
#[derive(Default)]
struct PlaneCache {
    /// Each triangle of the pair list: its normal (unnormalised) at the substep's start positions
    /// (the other entries are stale).
    prev: Vec<Vector3<f64>>,
    planes: Vec<Plane>,
    /// A triangle's plane is current when its stamp is `epoch`.
    stamp: Vec<u32>,
    epoch: u32,
    /// The triangles around each particle: `around[start[v]..start[v + 1]]`.
    start: Vec<usize>,
    around: Vec<u32>,
}

impl PlaneCache {
    /// Starts a substep (every plane stale) for `n` particles and `triangles`, with the normals
    /// of the triangles `used` at the substep's start positions `x_prev`.
    fn start(&mut self, n: usize, triangles: &[[usize; 3]], used: &[u32], x_prev: &[Vector3<f64>]) {
        if self.planes.len() != triangles.len() || self.start.len() != n + 1 {
            self.prev = vec![Vector3::zeros(); triangles.len()];
            self.planes = vec![Plane::default(); triangles.len()];
            self.stamp = vec![0; triangles.len()];
            self.epoch = 0;
            self.start = vec![0; n + 1];
            for t in triangles {
                for &v in t {
                    self.start[v + 1] += 1;
                }
            }
            for v in 0..n {
                self.start[v + 1] += self.start[v];
            }
            let mut fill = self.start.clone();
            self.around = vec![0; self.start[n]];
            for (f, t) in triangles.iter().enumerate() {
                for &v in t {
                    self.around[fill[v]] = f as u32;
                    fill[v] += 1;
                }
            }
        }
        if self.epoch == u32::MAX {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.epoch = 0;
        }
        self.epoch += 1;
        for &f in used {
            let [a, b, c] = triangles[f as usize];
            self.prev[f as usize] = (x_prev[b] - x_prev[a]).cross(&(x_prev[c] - x_prev[a]));
        }
    }

    /// Triangle `f`'s (`t`) plane at positions `p`.
    #[inline(always)]
    fn get(&mut self, f: usize, t: [usize; 3], p: &[Vector3<f64>]) -> Plane {
        if self.stamp[f] != self.epoch {
            self.planes[f] = Plane::new(&p[t[0]], &p[t[1]], &p[t[2]]);
            self.stamp[f] = self.epoch;
        }
        self.planes[f]
    }

    /// Marks stale the planes of every triangle around the `moved` particles.
    fn moved(&mut self, moved: &[usize]) {
        for &v in moved {
            for &f in &self.around[self.start[v]..self.start[v + 1]] {
                self.stamp[f as usize] = self.epoch.wrapping_sub(1);
            }
        }
    }
}

/// Barycentric coordinates of the projection of `q` onto the plane of triangle `(a, b, c)`.
#[inline]
pub fn barycentric(
    q: &Vector3<f64>,
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    c: &Vector3<f64>,
) -> Option<[f64; 3]> {
    Plane::new(a, b, c).barycentric(q, a)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cloth::test_rng;

    #[test]
    fn a_particle_is_held_a_thickness_above_a_triangle_it_falls_onto() {
        let mut p = vec![
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(0.2, 0.2, -0.001),
        ];
        let x_prev = vec![p[0], p[1], p[2], Vector3::new(0.2, 0.2, 0.004)];
        let tris = [[0, 1, 2]];
        let mut sc = SelfCollision::new(4, &[(0, 1), (1, 2), (0, 2)], 0.003);
        sc.find_pairs(&x_prev, &[Vector3::zeros(); 4], &tris, 1.0 / 120.0, 0.01);
        assert_eq!(sc.candidates(), 1);
        let inv = [0.0, 0.0, 0.0, 1.0];
        assert_eq!(sc.project(&tris, &inv, &mut p, &x_prev), 1);
        assert!((p[3].z - 0.003).abs() < 1e-12);
    }

    /// The projection without shared triangle work: each pair on its own, its triangle's planes
    /// computed afresh from the current positions.
    fn project_uncached(
        thickness: f64,
        pairs: &[(u32, u32)],
        triangles: &[[usize; 3]],
        inv_mass: &[f64],
        p: &mut [Vector3<f64>],
        x_prev: &[Vector3<f64>],
    ) -> usize {
        let mut planes = PlaneCache::default();
        let mut contacts = 0;
        for pair in pairs {
            planes.start(p.len(), triangles, &[pair.1], x_prev);
            contacts += project_pairs(
                thickness,
                &[*pair],
                triangles,
                &mut planes,
                inv_mass,
                p,
                x_prev,
            );
        }
        contacts
    }

    #[test]
    fn the_projection_with_shared_triangle_work_gives_the_plain_projections_bits() {
        use crate::cloth::model::mesh::{grid, Mesh, Plane as SheetPlane};
        let mut uniform = test_rng::uniform(0x5851_f42d_4c95_7f2d);
        let (nx, ny, thickness) = (12, 9, 0.01);
        let (v, t) = grid(0.2, 0.15, nx, ny, [0.0; 3], SheetPlane::Xy).unwrap();
        let mesh = Mesh::new(&v, &t, 0.2).unwrap();
        let edges: Vec<(usize, usize)> = mesh.edges().iter().map(|(e, _)| (e[0], e[1])).collect();
        let mut contacts = 0;
        for _ in 0..20 {
            // Folded in two along x = 0, the top layer less than a thickness above the bottom
            // one, crumpled a little, some particles crossed through.
            let x_prev: Vec<Vector3<f64>> = mesh
                .rest
                .iter()
                .map(|r| {
                    let top = r.x > 0.0;
                    let z = if top { 0.004 } else { 0.0 };
                    Vector3::new(-r.x.abs(), r.y, z)
                        + Vector3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5) * 0.002
                })
                .collect();
            let p0: Vec<Vector3<f64>> = x_prev
                .iter()
                .map(|x| {
                    x + Vector3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5) * 0.006
                })
                .collect();
            let mut inv: Vec<f64> = mesh.mass.iter().map(|m| 1.0 / m).collect();
            inv[0] = 0.0;
            let mut sc = SelfCollision::new(mesh.len(), &edges, thickness);
            sc.find_pairs(
                &x_prev,
                &vec![Vector3::zeros(); mesh.len()],
                &mesh.triangles,
                1.0 / 120.0,
                0.01,
            );
            assert!(sc.candidates() > 100);
            let (mut a, mut b) = (p0.clone(), p0);
            for _ in 0..3 {
                let ca = sc.project(&mesh.triangles, &inv, &mut a, &x_prev);
                let cb = project_uncached(
                    thickness,
                    sc.pairs(),
                    &mesh.triangles,
                    &inv,
                    &mut b,
                    &x_prev,
                );
                assert_eq!(ca, cb);
                contacts += ca;
            }
            let bits = |x: &[Vector3<f64>]| -> Vec<u64> {
                x.iter()
                    .flat_map(|p| p.iter().map(|c| c.to_bits()))
                    .collect()
            };
            assert_eq!(bits(&a), bits(&b));
        }
        assert!(contacts > 100, "the layers must touch: {contacts} contacts");
    }

    #[test]
    fn neighbours_are_excluded() {
        let x = vec![
            Vector3::zeros(),
            Vector3::x(),
            Vector3::y(),
            Vector3::new(1.0, 1.0, 0.0),
        ];
        let tris = [[0, 1, 2]];
        let mut sc = SelfCollision::new(4, &[(0, 1), (1, 2), (0, 2), (1, 3)], 0.1);
        sc.find_pairs(&x, &[Vector3::zeros(); 4], &tris, 1.0 / 120.0, 0.0);
        assert_eq!(sc.candidates(), 0);
        let b = barycentric(&Vector3::new(0.25, 0.25, 1.0), &x[0], &x[1], &x[2]).unwrap();
        assert!((b[0] - 0.5).abs() < 1e-12 && (b[1] - 0.25).abs() < 1e-12);
    }

    /// Every pair whose boxes overlap, by brute force, with the 2-ring exclusion computed by
    /// breadth-first search over the edges.
    fn brute_force(
        x: &[Vector3<f64>],
        v: &[Vector3<f64>],
        tris: &[[usize; 3]],
        edges: &[(usize, usize)],
        thickness: f64,
        dt: f64,
        slack: f64,
    ) -> Vec<(u32, u32)> {
        let n = x.len();
        let mut adj = vec![Vec::new(); n];
        for &(i, j) in edges {
            adj[i].push(j);
            adj[j].push(i);
        }
        // The boxes of the motion relative to the mean.
        let xc: Vector3<f64> = x.iter().sum::<Vector3<f64>>() / n as f64;
        let vc: Vector3<f64> = v.iter().sum::<Vector3<f64>>() / n as f64;
        let boxes: Vec<(Vector3<f64>, Vector3<f64>)> = (0..n)
            .map(|i| {
                let d = (v[i] - vc) * dt;
                let g = 0.5 * thickness + slack + 0.5 * d.norm();
                let (a, e) = (x[i] - xc, x[i] - xc + d);
                (a.inf(&e).add_scalar(-g), a.sup(&e).add_scalar(g))
            })
            .collect();
        let mut out = Vec::new();
        for q in 0..n {
            let mut dist = vec![usize::MAX; n];
            dist[q] = 0;
            let mut frontier = vec![q];
            for d in 1..=2 {
                let mut next = Vec::new();
                for &a in &frontier {
                    for &b in &adj[a] {
                        if dist[b] == usize::MAX {
                            dist[b] = d;
                            next.push(b);
                        }
                    }
                }
                frontier = next;
            }
            for (f, t) in tris.iter().enumerate() {
                if t.iter().any(|&k| dist[k] != usize::MAX) {
                    continue;
                }
                let l = boxes[t[0]].0.inf(&boxes[t[1]].0).inf(&boxes[t[2]].0);
                let h = boxes[t[0]].1.sup(&boxes[t[1]].1).sup(&boxes[t[2]].1);
                if overlap(&boxes[q].0, &boxes[q].1, &l, &h) {
                    out.push((q as u32, f as u32));
                }
            }
        }
        out
    }

    #[test]
    fn the_reused_pair_list_finds_every_pair_a_brute_force_search_finds() {
        use crate::cloth::model::mesh::{grid, Mesh, Plane};
        let mut uniform = test_rng::uniform(0x9e37_79b9_7f4a_7c15);
        let (nx, ny) = (9, 7);
        let (vtx, tri) = grid(0.4, 0.3, nx, ny, [0.0; 3], Plane::Xy).unwrap();
        let mesh = Mesh::new(&vtx, &tri, 0.2).unwrap();
        let edges: Vec<(usize, usize)> = mesh.edges().iter().map(|(e, _)| (e[0], e[1])).collect();
        let (thickness, dt, slack) = (0.01, 1.0 / 120.0, 0.002);
        let (mut total, mut frames, mut reused) = (0, 0, 0);
        for trial in 0..12 {
            // A sheet folded over a random line at a random height, crumpled by noise, so that
            // layers come within reach of each other.
            let (fold, gap) = (0.05 + 0.3 * uniform(), 0.004 + 0.03 * uniform());
            let mut x: Vec<Vector3<f64>> = mesh
                .rest
                .iter()
                .map(|p| {
                    let mut q = *p;
                    if q.x > fold - 0.2 {
                        q = Vector3::new(2.0 * (fold - 0.2) - q.x, q.y, gap);
                    }
                    q + Vector3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5) * 0.01
                })
                .collect();
            let mut v: Vec<Vector3<f64>> = (0..x.len())
                .map(|_| Vector3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5) * 0.4)
                .collect();
            let mut sc = SelfCollision::new(x.len(), &edges, thickness);
            sc.margin = [0.0, 0.25, 0.5, 1.0][trial % 4];
            sc.ahead = [0.0, 1.0, 2.5][trial % 3];
            for _ in 0..25 {
                sc.find_pairs(&x, &v, &mesh.triangles, dt, slack);
                let expected = brute_force(&x, &v, &mesh.triangles, &edges, thickness, dt, slack);
                assert_eq!(sc.pairs(), &expected[..], "trial {trial}");
                total += expected.len();
                frames += 1;
                // Small moves (the list is reused) and now and then a large one (searched afresh).
                let scale = if uniform() < 0.2 { 0.03 } else { 0.002 };
                for (p, w) in x.iter_mut().zip(v.iter_mut()) {
                    *w += Vector3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5) * 0.2;
                    *p += *w * dt
                        + Vector3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5) * scale;
                }
            }
            reused += 25 - sc.searches();
        }
        assert!(total > 1000, "too few pairs to test anything: {total}");
        assert!(
            reused > frames / 4,
            "the list was hardly reused: {reused} of {frames}"
        );
    }
}
