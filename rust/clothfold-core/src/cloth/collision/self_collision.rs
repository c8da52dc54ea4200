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

pub use crate::cloth::collision::triangle_planes::barycentric;
use crate::cloth::collision::triangle_planes::PlaneCache;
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

#[cfg(test)]
mod tests;
