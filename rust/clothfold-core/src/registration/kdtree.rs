//! A static 3-d tree for exact nearest-neighbour search, built for ICP: the points are stored
//! leaf by leaf as a structure of arrays, and a query can start from a known upper bound — the
//! distance to the previous iteration's match — which prunes almost every branch once ICP has
//! nearly converged.

use nalgebra::Point3;

/// Points per leaf at most.
const LEAF: usize = 12;

/// An implicit, balanced k-d tree: node `k` covers a contiguous range of the permuted points,
/// its children are `2k + 1` and `2k + 2`, split at the middle of the range.
#[derive(Debug, Clone)]
pub struct KdTree {
    xs: Vec<f64>,
    ys: Vec<f64>,
    zs: Vec<f64>,
    /// Original index of each stored point.
    ids: Vec<usize>,
    /// Stored position of each original point.
    rank: Vec<usize>,
    /// Splitting axis and value of each inner node.
    axis: Vec<u8>,
    split: Vec<f64>,
}

impl KdTree {
    /// Builds the tree over `points` (finite, non-empty; checked by the caller).
    pub fn new(points: &[Point3<f64>]) -> Self {
        let mut ids: Vec<usize> = (0..points.len()).collect();
        let inner = inner_nodes(points.len());
        let mut tree = KdTree {
            xs: Vec::new(),
            ys: Vec::new(),
            zs: Vec::new(),
            ids: Vec::new(),
            rank: Vec::new(),
            axis: vec![0; inner],
            split: vec![0.0; inner],
        };
        tree.build(points, &mut ids, 0, 0, points.len());
        tree.xs = ids.iter().map(|&i| points[i].x).collect();
        tree.ys = ids.iter().map(|&i| points[i].y).collect();
        tree.zs = ids.iter().map(|&i| points[i].z).collect();
        tree.rank = vec![0; ids.len()];
        for (k, &i) in ids.iter().enumerate() {
            tree.rank[i] = k;
        }
        tree.ids = ids;
        tree
    }

    /// Squared distance from `q` to the point of original index `i`.
    #[inline]
    pub fn distance2_to(&self, q: &Point3<f64>, i: usize) -> f64 {
        let k = self.rank[i];
        let (dx, dy, dz) = (self.xs[k] - q.x, self.ys[k] - q.y, self.zs[k] - q.z);
        dx * dx + dy * dy + dz * dz
    }

    fn build(
        &mut self,
        points: &[Point3<f64>],
        ids: &mut [usize],
        node: usize,
        lo: usize,
        hi: usize,
    ) {
        if hi - lo <= LEAF || node >= self.axis.len() {
            return;
        }
        let range = &mut ids[lo..hi];
        let mut min = [f64::INFINITY; 3];
        let mut max = [f64::NEG_INFINITY; 3];
        for &i in range.iter() {
            for a in 0..3 {
                min[a] = min[a].min(points[i][a]);
                max[a] = max[a].max(points[i][a]);
            }
        }
        let axis = (0..3)
            .max_by(|&a, &b| (max[a] - min[a]).total_cmp(&(max[b] - min[b])))
            .unwrap_or(0);
        let mid = (hi - lo) / 2;
        range.select_nth_unstable_by(mid, |&a, &b| points[a][axis].total_cmp(&points[b][axis]));
        self.axis[node] = axis as u8;
        self.split[node] = points[range[mid]][axis];
        let m = lo + mid;
        self.build(points, ids, 2 * node + 1, lo, m);
        self.build(points, ids, 2 * node + 2, m, hi);
    }

    /// The nearest point to `q` among those closer than `bound2` (squared), as (original index,
    /// squared distance); `None` when no point is closer than the bound.
    #[inline]
    pub fn nearest_within(&self, q: &Point3<f64>, bound2: f64) -> Option<(usize, f64)> {
        let mut best = (usize::MAX, bound2);
        self.search(0, 0, self.ids.len(), &[q.x, q.y, q.z], &mut best);
        (best.0 != usize::MAX).then(|| (self.ids[best.0], best.1))
    }

    fn search(&self, node: usize, lo: usize, hi: usize, q: &[f64; 3], best: &mut (usize, f64)) {
        if hi - lo <= LEAF || node >= self.axis.len() {
            let (xs, ys, zs) = (&self.xs[lo..hi], &self.ys[lo..hi], &self.zs[lo..hi]);
            for (k, ((x, y), z)) in xs.iter().zip(ys).zip(zs).enumerate() {
                let (dx, dy, dz) = (x - q[0], y - q[1], z - q[2]);
                let d = dx * dx + dy * dy + dz * dz;
                if d < best.1 {
                    *best = (lo + k, d);
                }
            }
            return;
        }
        let diff = q[self.axis[node] as usize] - self.split[node];
        let m = lo + (hi - lo) / 2;
        if diff < 0.0 {
            self.search(2 * node + 1, lo, m, q, best);
            if diff * diff < best.1 {
                self.search(2 * node + 2, m, hi, q, best);
            }
        } else {
            self.search(2 * node + 2, m, hi, q, best);
            if diff * diff < best.1 {
                self.search(2 * node + 1, lo, m, q, best);
            }
        }
    }

    /// The nearest point to `q`, as (original index, squared distance).
    #[inline]
    pub fn nearest(&self, q: &Point3<f64>) -> (usize, f64) {
        self.nearest_within(q, f64::INFINITY)
            .expect("a non-empty tree always has a nearest point")
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether the tree holds no point.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }
}

/// Inner nodes of the implicit tree over `n` points: enough levels for leaves of ≤ `LEAF`.
fn inner_nodes(n: usize) -> usize {
    let mut levels = 0;
    let mut size = n;
    while size > LEAF {
        size = size.div_ceil(2);
        levels += 1;
    }
    (1usize << levels) - 1
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cloud(n: usize, seed: u64, flat: bool) -> Vec<Point3<f64>> {
        let mut s = seed;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| Point3::new(next(), 0.6 * next(), if flat { 0.0 } else { next() }))
            .collect()
    }

    #[test]
    fn agrees_with_brute_force() {
        for (n, flat) in [
            (1, false),
            (13, false),
            (100, true),
            (5000, false),
            (3001, true),
        ] {
            let points = cloud(n, n as u64, flat);
            let tree = KdTree::new(&points);
            assert_eq!(tree.len(), n);
            for q in cloud(200, 77, false) {
                let (i, d) = tree.nearest(&q);
                let brute = points
                    .iter()
                    .map(|p| (p - q).norm_squared())
                    .fold(f64::INFINITY, f64::min);
                assert_eq!(d, brute, "n = {n}");
                assert_eq!((points[i] - q).norm_squared(), d);
            }
        }
    }

    #[test]
    fn bound_prunes_but_never_loses_the_nearest() {
        let points = cloud(2000, 5, false);
        let tree = KdTree::new(&points);
        for q in cloud(100, 9, false) {
            let (i, d) = tree.nearest(&q);
            assert_eq!(tree.nearest_within(&q, d * 1.000001), Some((i, d)));
            assert_eq!(tree.nearest_within(&q, d * 0.5), None);
        }
    }

    #[test]
    fn duplicate_points_are_fine() {
        let points = vec![Point3::new(1.0, 2.0, 3.0); 500];
        let tree = KdTree::new(&points);
        assert_eq!(tree.nearest(&Point3::new(0.0, 0.0, 0.0)).1, 14.0);
    }
}
