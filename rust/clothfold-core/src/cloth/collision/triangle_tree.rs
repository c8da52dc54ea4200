//! A bounding-box tree over a mesh's triangles for box queries, built once from one shape of
//! the mesh and refitted to new boxes whenever they change.
//!
//! The tree groups triangles that are close on the mesh, so as the cloth moves and folds its
//! nodes stay small (a patch of the sheet stays a patch) and only their boxes need updating:
//! a refit is one pass over the nodes, a query descends only into nodes its box overlaps.

use nalgebra::Vector3;

/// Triangles per leaf at most.
const LEAF: usize = 8;

#[derive(Debug, Clone, Copy)]
struct Node {
    lo: Vector3<f64>,
    hi: Vector3<f64>,
    /// A leaf: its triangles are `order[first..first + count]`. An inner node (`count == 0`):
    /// its children are nodes `first` and `second`.
    first: u32,
    second: u32,
    count: u32,
}

/// The tree; nodes are stored parent before children, the root first.
#[derive(Debug, Clone)]
pub struct TriangleTree {
    nodes: Vec<Node>,
    /// Triangle indices in leaf order.
    order: Vec<u32>,
}

/// Whether boxes `lo..hi` and `l..h` overlap (touching counts).
#[inline]
pub fn overlap(lo: &Vector3<f64>, hi: &Vector3<f64>, l: &Vector3<f64>, h: &Vector3<f64>) -> bool {
    // Without short-circuits: which comparison fails is unpredictable, one branch is cheaper.
    (lo.x <= h.x) & (hi.x >= l.x) & (lo.y <= h.y) & (hi.y >= l.y) & (lo.z <= h.z) & (hi.z >= l.z)
}

/// Writes to `tri_lo`, `tri_hi` each triangle's box: the union of its vertices' boxes
/// `lo[v]..hi[v]` (`boxes`).
pub fn triangle_boxes(
    triangles: &[[usize; 3]],
    (lo, hi): (&[Vector3<f64>], &[Vector3<f64>]),
    tri_lo: &mut Vec<Vector3<f64>>,
    tri_hi: &mut Vec<Vector3<f64>>,
) {
    tri_lo.clear();
    tri_hi.clear();
    for t in triangles {
        tri_lo.push(lo[t[0]].inf(&lo[t[1]]).inf(&lo[t[2]]));
        tri_hi.push(hi[t[0]].sup(&hi[t[1]]).sup(&hi[t[2]]));
    }
}

impl TriangleTree {
    /// Builds the tree of `triangles` at positions `x`: each node splits its triangles at the
    /// median of their centroids along the longest side of the centroids' box.
    pub fn new(x: &[Vector3<f64>], triangles: &[[usize; 3]]) -> TriangleTree {
        let centroid: Vec<Vector3<f64>> = triangles
            .iter()
            .map(|t| (x[t[0]] + x[t[1]] + x[t[2]]) / 3.0)
            .collect();
        let mut order: Vec<u32> = (0..triangles.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * triangles.len().div_ceil(LEAF));
        let empty = Node {
            lo: Vector3::zeros(),
            hi: Vector3::zeros(),
            first: 0,
            second: 0,
            count: 0,
        };
        // (node index, range of `order`) still to split.
        nodes.push(empty);
        let mut todo = vec![(0usize, 0usize, order.len())];
        while let Some((node, start, end)) = todo.pop() {
            if end - start <= LEAF {
                nodes[node].first = start as u32;
                nodes[node].count = (end - start) as u32;
                continue;
            }
            let part = &mut order[start..end];
            let (lo, hi) = part.iter().fold(
                (
                    Vector3::repeat(f64::INFINITY),
                    Vector3::repeat(f64::NEG_INFINITY),
                ),
                |(l, h), &f| (l.inf(&centroid[f as usize]), h.sup(&centroid[f as usize])),
            );
            let axis = (hi - lo).imax();
            let mid = part.len() / 2;
            part.select_nth_unstable_by(mid, |&a, &b| {
                centroid[a as usize][axis]
                    .total_cmp(&centroid[b as usize][axis])
                    .then(a.cmp(&b))
            });
            let (left, right) = (nodes.len(), nodes.len() + 1);
            nodes.push(empty);
            nodes.push(empty);
            nodes[node].first = left as u32;
            nodes[node].second = right as u32;
            todo.push((right, start + mid, end));
            todo.push((left, start, start + mid));
        }
        TriangleTree { nodes, order }
    }

    /// Sets every node's box to the union of its triangles' boxes `lo[f]..hi[f]`.
    pub fn refit(&mut self, lo: &[Vector3<f64>], hi: &[Vector3<f64>]) {
        for k in (0..self.nodes.len()).rev() {
            let node = self.nodes[k];
            let (l, h) = if node.count > 0 {
                let range = node.first as usize..(node.first + node.count) as usize;
                self.order[range].iter().fold(
                    (
                        Vector3::repeat(f64::INFINITY),
                        Vector3::repeat(f64::NEG_INFINITY),
                    ),
                    |(l, h), &f| (l.inf(&lo[f as usize]), h.sup(&hi[f as usize])),
                )
            } else {
                let (a, b) = (
                    &self.nodes[node.first as usize],
                    &self.nodes[node.second as usize],
                );
                (a.lo.inf(&b.lo), a.hi.sup(&b.hi))
            };
            self.nodes[k].lo = l;
            self.nodes[k].hi = h;
        }
    }

    /// Calls `visit(f)` for every triangle `f` of a leaf whose box overlaps `lo..hi` (each
    /// triangle at most once, in no particular order); the caller tests the triangle's own box.
    /// `stack` is scratch space.
    #[inline(always)]
    pub fn query(
        &self,
        lo: &Vector3<f64>,
        hi: &Vector3<f64>,
        stack: &mut Vec<u32>,
        mut visit: impl FnMut(u32),
    ) {
        if self.nodes.is_empty() {
            return;
        }
        stack.clear();
        stack.push(0);
        while let Some(k) = stack.pop() {
            let node = &self.nodes[k as usize];
            if !overlap(lo, hi, &node.lo, &node.hi) {
                continue;
            }
            if node.count > 0 {
                let range = node.first as usize..(node.first + node.count) as usize;
                for &f in &self.order[range] {
                    visit(f);
                }
            } else {
                stack.push(node.second);
                stack.push(node.first);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_query_visits_every_triangle_whose_box_overlaps_once() {
        use crate::cloth::model::mesh::{grid, Mesh, Plane};
        let mut uniform = crate::cloth::test_rng::uniform(0x2545_f491_4f6c_dd1d);
        for (nx, ny) in [(2, 2), (3, 5), (11, 8), (20, 13)] {
            let (v, t) = grid(0.4, 0.3, nx, ny, [0.0; 3], Plane::Xy).unwrap();
            let mesh = Mesh::new(&v, &t, 0.2).unwrap();
            let mut tree = TriangleTree::new(&mesh.rest, &mesh.triangles);
            let mut stack = Vec::new();
            for _ in 0..20 {
                // The sheet crumpled at random, each vertex in a box of random size.
                let x: Vec<Vector3<f64>> = mesh
                    .rest
                    .iter()
                    .map(|p| {
                        p + Vector3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5) * 0.2
                    })
                    .collect();
                let r: Vec<f64> = x.iter().map(|_| 0.03 * uniform()).collect();
                let lo: Vec<Vector3<f64>> =
                    x.iter().zip(&r).map(|(p, &r)| p.add_scalar(-r)).collect();
                let hi: Vec<Vector3<f64>> =
                    x.iter().zip(&r).map(|(p, &r)| p.add_scalar(r)).collect();
                let (mut tl, mut th) = (Vec::new(), Vec::new());
                triangle_boxes(&mesh.triangles, (&lo, &hi), &mut tl, &mut th);
                tree.refit(&tl, &th);
                for _ in 0..30 {
                    let c = Vector3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5) * 0.5;
                    let half = Vector3::new(uniform(), uniform(), uniform()) * 0.1;
                    let (ql, qh) = (c - half, c + half);
                    let mut visited = Vec::new();
                    tree.query(&ql, &qh, &mut stack, |f| visited.push(f));
                    let mut unique = visited.clone();
                    unique.sort_unstable();
                    unique.dedup();
                    assert_eq!(unique.len(), visited.len(), "a triangle visited twice");
                    let expected: Vec<u32> = mesh
                        .triangles
                        .iter()
                        .enumerate()
                        .filter(|(_, t)| {
                            let l = lo[t[0]].inf(&lo[t[1]]).inf(&lo[t[2]]);
                            let h = hi[t[0]].sup(&hi[t[1]]).sup(&hi[t[2]]);
                            overlap(&ql, &qh, &l, &h)
                        })
                        .map(|(f, _)| f as u32)
                        .collect();
                    // Every overlapping triangle is visited (others may be too).
                    assert!(
                        expected.iter().all(|f| unique.binary_search(f).is_ok()),
                        "{nx}x{ny}: missed a triangle"
                    );
                }
            }
        }
    }
}
