//! Long-range attachments (Kim, Chentanez & Müller 2012): each free particle may be no farther
//! from a held particle than their geodesic rest distance, which bounds the stretch a
//! Gauss–Seidel solver leaves at few iterations.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use nalgebra::Vector3;

use crate::cloth::simd::avx2_dispatch;

/// A one-sided distance limit `|x_particle − x_anchor| ≤ limit`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tether {
    /// The free particle.
    pub particle: usize,
    /// The held particle it is tethered to.
    pub anchor: usize,
    /// The geodesic rest distance between them (m).
    pub limit: f64,
}

#[derive(PartialEq)]
struct Item(f64, usize);
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Item {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

/// The neighbours of each particle along the mesh edges, with the rest lengths.
pub fn adjacency(n: usize, edges: &[(usize, usize, f64)]) -> Vec<Vec<(usize, f64)>> {
    let mut adj = vec![Vec::new(); n];
    for &(i, j, l) in edges {
        adj[i].push((j, l));
        adj[j].push((i, l));
    }
    adj
}

/// Shortest rest distances along the mesh edges from `source` (Dijkstra), never less than the
/// straight rest distance; unreachable particles get infinity.
pub fn geodesic(adj: &[Vec<(usize, f64)>], rest: &[Vector3<f64>], source: usize) -> Vec<f64> {
    let mut dist = vec![f64::INFINITY; adj.len()];
    dist[source] = 0.0;
    let mut heap = BinaryHeap::new();
    heap.push(Item(0.0, source));
    while let Some(Item(d, u)) = heap.pop() {
        if d > dist[u] {
            continue;
        }
        for &(v, l) in &adj[u] {
            let nd = d + l;
            if nd < dist[v] {
                dist[v] = nd;
                heap.push(Item(nd, v));
            }
        }
    }
    for (i, d) in dist.iter_mut().enumerate() {
        *d = d.max((rest[i] - rest[source]).norm());
    }
    dist
}

/// Whether straight rest distances are the geodesic ones: the rest sheet is flat and convex
/// (its area equals that of the convex hull of its vertices in its plane), as a towel is.
pub fn straight_is_geodesic(rest: &[Vector3<f64>], triangles: &[[usize; 3]], area: f64) -> bool {
    let Some(t) = triangles.first() else {
        return false;
    };
    let n = (rest[t[1]] - rest[t[0]])
        .cross(&(rest[t[2]] - rest[t[0]]))
        .normalize();
    let scale = rest
        .iter()
        .map(|p| (p - rest[t[0]]).norm())
        .fold(0.0, f64::max);
    if rest
        .iter()
        .any(|p| (p - rest[t[0]]).dot(&n).abs() > 1e-9 * scale.max(1.0))
    {
        return false;
    }
    let u = (rest[t[1]] - rest[t[0]]).normalize();
    let v = n.cross(&u);
    let mut pts: Vec<(f64, f64)> = rest
        .iter()
        .map(|p| ((p - rest[t[0]]).dot(&u), (p - rest[t[0]]).dot(&v)))
        .collect();
    (hull_area(&mut pts) - area).abs() <= 1e-9 * area.max(1e-12)
}

/// Area of the convex hull of 2-D points (Andrew's monotone chain).
fn hull_area(pts: &mut [(f64, f64)]) -> f64 {
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64)> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64)>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    let m = hull.len();
    0.5 * (0..m)
        .map(|k| {
            let (a, b) = (hull[k], hull[(k + 1) % m]);
            a.0 * b.1 - b.0 * a.1
        })
        .sum::<f64>()
        .abs()
}

/// Tethers from every particle not in `anchors` to every anchor that reaches it, at the
/// geodesic rest distance: the straight one when `straight` (see [`straight_is_geodesic`]),
/// otherwise the shortest path along the mesh edges (an upper bound, so never too tight).
pub fn tethers(
    adj: &[Vec<(usize, f64)>],
    rest: &[Vector3<f64>],
    anchors: &[usize],
    straight: bool,
) -> Vec<Tether> {
    let mut held = vec![false; adj.len()];
    for &a in anchors {
        held[a] = true;
    }
    let mut out = Vec::new();
    for &a in anchors {
        let d = if straight {
            rest.iter().map(|p| (p - rest[a]).norm()).collect()
        } else {
            geodesic(adj, rest, a)
        };
        for (i, &limit) in d.iter().enumerate() {
            if !held[i] && limit.is_finite() {
                out.push(Tether {
                    particle: i,
                    anchor: a,
                    limit,
                });
            }
        }
    }
    out.sort_by_key(|t| (t.particle, t.anchor));
    out
}

avx2_dispatch! {
    /// Projects particles that are beyond their tether back onto the sphere around the anchor
    /// (anchors are held, so only the free particle moves).
    pub fn project_tethers(
        tethers: &[Tether],
        p: &mut [Vector3<f64>],
    ) as project_tethers_kernel {
        for t in tethers {
            let e = p[t.particle] - p[t.anchor];
            let l2 = e.norm_squared();
            if l2 > t.limit * t.limit {
                let l = l2.sqrt();
                if l > t.limit {
                    p[t.particle] = p[t.anchor] + e * (t.limit / l);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geodesic_follows_the_edges_around_a_gap() {
        // A U-shaped chain 0-1-2-3: 0 and 3 are close in space but far along the mesh.
        let rest = vec![
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(0.1, 1.0, 0.0),
            Vector3::new(0.1, 0.0, 0.0),
        ];
        let adj = adjacency(4, &[(0, 1, 1.0), (1, 2, 0.1), (2, 3, 1.0)]);
        let d = geodesic(&adj, &rest, 0);
        assert!((d[3] - 2.1).abs() < 1e-12);
        let t = tethers(&adj, &rest, &[0], false);
        assert_eq!(t.len(), 3);
        let mut p = rest.clone();
        p[3] = Vector3::new(5.0, 0.0, 0.0);
        project_tethers(&t, &mut p);
        assert!((p[3].norm() - 2.1).abs() < 1e-12);
    }

    #[test]
    fn a_flat_convex_sheet_takes_straight_tethers_an_l_shape_does_not() {
        use crate::cloth::model::mesh::{grid, Mesh, Plane};
        let (v, t) = grid(1.0, 0.5, 5, 3, [0.0; 3], Plane::Xz).unwrap();
        let m = Mesh::new(&v, &t, 1.0).unwrap();
        assert!(straight_is_geodesic(&m.rest, &m.triangles, m.area()));
        let l_shape: Vec<[usize; 3]> = m
            .triangles
            .iter()
            .copied()
            .filter(|t| !t.contains(&14))
            .collect();
        let area: f64 = l_shape
            .iter()
            .map(|t| {
                0.5 * (m.rest[t[1]] - m.rest[t[0]])
                    .cross(&(m.rest[t[2]] - m.rest[t[0]]))
                    .norm()
            })
            .sum();
        assert!(!straight_is_geodesic(&m.rest, &l_shape, area));
        let mut bent = m.rest.clone();
        bent[7].y += 0.1;
        assert!(!straight_is_geodesic(&bent, &m.triangles, m.area()));
    }
}
