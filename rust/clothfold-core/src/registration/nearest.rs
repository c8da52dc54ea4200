//! Nearest-neighbour search over a fixed target cloud: brute force for small clouds, a k-d tree
//! (kiddo) for large ones.

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use nalgebra::Point3;

/// Target clouds up to this many points are searched by brute force, which beats a tree for the
/// 28-marker towel frames.
pub const BRUTE_FORCE_MAX: usize = 96;

/// A nearest-neighbour index over a target cloud.
pub enum NearestNeighbours {
    /// Linear scan over the points (small clouds).
    Brute(Vec<Point3<f64>>),
    /// A k-d tree (large clouds).
    Tree(Box<ImmutableKdTree<f64, 3>>),
}

impl NearestNeighbours {
    /// Builds the index; `points` must be non-empty and finite (checked by the caller).
    pub fn new(points: &[Point3<f64>]) -> Self {
        if points.len() <= BRUTE_FORCE_MAX {
            return NearestNeighbours::Brute(points.to_vec());
        }
        let entries: Vec<[f64; 3]> = points.iter().map(|p| [p.x, p.y, p.z]).collect();
        match ImmutableKdTree::new_from_slice(&entries) {
            Ok(tree) => NearestNeighbours::Tree(Box::new(tree)),
            // Construction only fails on pathological inputs (e.g. too many identical points
            // for a leaf); a linear scan is always correct.
            Err(_) => NearestNeighbours::Brute(points.to_vec()),
        }
    }

    /// Index of the nearest target point to `q` and its squared distance. Ties go to the lowest
    /// index in the brute-force case.
    #[inline]
    pub fn nearest(&self, q: &Point3<f64>) -> (usize, f64) {
        match self {
            NearestNeighbours::Brute(points) => {
                let mut best = (0, f64::INFINITY);
                for (i, p) in points.iter().enumerate() {
                    let d = (p - q).norm_squared();
                    if d < best.1 {
                        best = (i, d);
                    }
                }
                best
            }
            NearestNeighbours::Tree(tree) => {
                let r = tree
                    .query(&[q.x, q.y, q.z])
                    .nearest_one::<SquaredEuclidean<f64>>()
                    .execute();
                (r.item as usize, r.distance)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg_cloud(n: usize, seed: u64) -> Vec<Point3<f64>> {
        let mut s = seed;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| Point3::new(next(), next(), next()))
            .collect()
    }

    #[test]
    fn tree_agrees_with_brute_force() {
        let cloud = lcg_cloud(2000, 7);
        let tree = NearestNeighbours::new(&cloud);
        assert!(matches!(tree, NearestNeighbours::Tree(_)));
        let brute = NearestNeighbours::Brute(cloud.clone());
        for q in lcg_cloud(300, 11) {
            let (_, dt) = tree.nearest(&q);
            let (_, db) = brute.nearest(&q);
            assert!((dt - db).abs() < 1e-15, "{dt} vs {db}");
        }
    }
}
