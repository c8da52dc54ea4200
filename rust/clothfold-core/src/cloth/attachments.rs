//! Long-range attachments (Kim, Chentanez & Müller 2012): each free particle may be no farther
//! from a held particle than their geodesic rest distance, which bounds the stretch a
//! Gauss–Seidel solver leaves at few iterations.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use nalgebra::Vector3;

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

/// Tethers from every particle not in `anchors` to every anchor that reaches it.
pub fn tethers(adj: &[Vec<(usize, f64)>], rest: &[Vector3<f64>], anchors: &[usize]) -> Vec<Tether> {
    let mut held = vec![false; adj.len()];
    for &a in anchors {
        held[a] = true;
    }
    let mut out = Vec::new();
    for &a in anchors {
        let d = geodesic(adj, rest, a);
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

/// Projects particles that are beyond their tether back onto the sphere around the anchor
/// (anchors are held, so only the free particle moves).
pub fn project_tethers(tethers: &[Tether], p: &mut [Vector3<f64>]) {
    for t in tethers {
        let e = p[t.particle] - p[t.anchor];
        let l = e.norm();
        if l > t.limit {
            p[t.particle] = p[t.anchor] + e * (t.limit / l);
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
        let t = tethers(&adj, &rest, &[0]);
        assert_eq!(t.len(), 3);
        let mut p = rest.clone();
        p[3] = Vector3::new(5.0, 0.0, 0.0);
        project_tethers(&t, &mut p);
        assert!((p[3].norm() - 2.1).abs() < 1e-12);
    }
}
