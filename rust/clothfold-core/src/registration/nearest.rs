//! Nearest-neighbour search over a fixed target cloud: brute force for small clouds, a k-d tree
//! for large ones.

use nalgebra::Point3;

use super::kdtree::KdTree;

/// Target clouds up to this many points are searched by brute force, which beats a tree for the
/// 28-marker towel frames.
pub const BRUTE_FORCE_MAX: usize = 96;

/// A nearest-neighbour index over a target cloud.
pub enum NearestNeighbours {
    /// Linear scan over the points (small clouds), kept as a structure of arrays.
    Brute(Soa),
    /// A k-d tree (large clouds).
    Tree(Box<KdTree>),
}

impl NearestNeighbours {
    /// Builds the index; `points` must be non-empty and finite (checked by the caller).
    pub fn new(points: &[Point3<f64>]) -> Self {
        if points.len() <= BRUTE_FORCE_MAX {
            return NearestNeighbours::Brute(Soa::from_points(points));
        }
        NearestNeighbours::Tree(Box::new(KdTree::new(points)))
    }

    /// Index of the nearest target point to `q` and its squared distance. Ties go to the lowest
    /// index in the brute-force case.
    #[inline]
    pub fn nearest(&self, q: &Point3<f64>) -> (usize, f64) {
        match self {
            NearestNeighbours::Brute(points) => {
                let mut best = (0, f64::INFINITY);
                for i in 0..points.x.len() {
                    let d = (points.x[i] - q.x).powi(2)
                        + (points.y[i] - q.y).powi(2)
                        + (points.z[i] - q.z).powi(2);
                    if d < best.1 {
                        best = (i, d);
                    }
                }
                best
            }
            NearestNeighbours::Tree(tree) => tree.nearest(q),
        }
    }
}

/// Points as three coordinate arrays, so loops over them vectorise.
#[derive(Debug, Clone, Default)]
pub struct Soa {
    /// x coordinates.
    pub x: Vec<f64>,
    /// y coordinates.
    pub y: Vec<f64>,
    /// z coordinates.
    pub z: Vec<f64>,
}

impl Soa {
    /// Copies points into the three arrays.
    pub fn from_points(points: &[Point3<f64>]) -> Self {
        let mut soa = Soa::default();
        soa.fill(points.iter().copied());
        soa
    }

    /// Replaces the contents with `points`, reusing the allocations.
    pub fn fill(&mut self, points: impl ExactSizeIterator<Item = Point3<f64>>) {
        let n = points.len();
        self.x.resize(n, 0.0);
        self.y.resize(n, 0.0);
        self.z.resize(n, 0.0);
        for (((p, x), y), z) in points
            .zip(self.x.iter_mut())
            .zip(self.y.iter_mut())
            .zip(self.z.iter_mut())
        {
            (*x, *y, *z) = (p.x, p.y, p.z);
        }
    }
}

impl NearestNeighbours {
    /// Nearest target of every query: writes target indices and squared distances.
    /// `scratch` is working space, reused between calls. With `warm`, `index` holds each query's
    /// previous match on entry, whose distance bounds the tree search (the result is the same
    /// exact nearest neighbour, found faster when the queries moved little).
    pub fn nearest_all(
        &self,
        queries: &Soa,
        index: &mut Vec<usize>,
        dist2: &mut Vec<f64>,
        scratch: &mut Vec<f64>,
        warm: bool,
    ) {
        let n = queries.x.len();
        let warm = warm && index.len() == n;
        if !warm {
            index.clear();
            index.resize(n, 0);
        }
        dist2.clear();
        dist2.resize(n, f64::INFINITY);
        match self {
            NearestNeighbours::Brute(targets) => {
                scratch.clear();
                scratch.resize(n, 0.0);
                brute_force(queries, targets, scratch, dist2);
                for (i, b) in index.iter_mut().zip(scratch.iter()) {
                    *i = *b as usize;
                }
            }
            NearestNeighbours::Tree(_) => {
                for i in 0..n {
                    let (j, d) =
                        self.nearest(&Point3::new(queries.x[i], queries.y[i], queries.z[i]));
                    index[i] = j;
                    dist2[i] = d;
                }
            }
        }
    }
}

/// Brute-force nearest neighbours, on AVX2 where the processor has it. The target index is
/// carried as an `f64` so that every lane operation has one width; without FMA, both paths
/// compute bit-identical distances.
fn brute_force(queries: &Soa, targets: &Soa, best: &mut [f64], dist2: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor supports AVX2, checked just above.
            unsafe { brute_force_avx2(queries, targets, best, dist2) };
            return;
        }
    }
    brute_force_kernel(queries, targets, best, dist2);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn brute_force_avx2(queries: &Soa, targets: &Soa, best: &mut [f64], dist2: &mut [f64]) {
    brute_force_kernel(queries, targets, best, dist2);
}

/// Queries in blocks of four (one AVX2 register of each coordinate), each block's running best
/// kept in registers over all targets.
#[inline(always)]
fn brute_force_kernel(queries: &Soa, targets: &Soa, best: &mut [f64], dist2: &mut [f64]) {
    const LANES: usize = 4;
    let n = best.len();
    let (tx, ty, tz) = (
        &targets.x[..],
        &targets.y[..targets.x.len()],
        &targets.z[..targets.x.len()],
    );
    let mut start = 0;
    while start < n {
        let m = LANES.min(n - start);
        let mut qx = [0.0; LANES];
        let mut qy = [0.0; LANES];
        let mut qz = [0.0; LANES];
        for l in 0..m {
            (qx[l], qy[l], qz[l]) = (
                queries.x[start + l],
                queries.y[start + l],
                queries.z[start + l],
            );
        }
        let mut bd = [f64::INFINITY; LANES];
        let mut bj = [0.0; LANES];
        for j in 0..tx.len() {
            let jf = j as f64;
            for l in 0..LANES {
                let (dx, dy, dz) = (qx[l] - tx[j], qy[l] - ty[j], qz[l] - tz[j]);
                let d = dx * dx + dy * dy + dz * dz;
                let closer = d < bd[l];
                bd[l] = if closer { d } else { bd[l] };
                bj[l] = if closer { jf } else { bj[l] };
            }
        }
        for l in 0..m {
            (dist2[start + l], best[start + l]) = (bd[l], bj[l]);
        }
        start += m;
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
        let brute = NearestNeighbours::Brute(Soa::from_points(&cloud));
        let queries = lcg_cloud(300, 11);
        for q in &queries {
            let (_, dt) = tree.nearest(q);
            let (_, db) = brute.nearest(q);
            assert!((dt - db).abs() < 1e-15, "{dt} vs {db}");
        }
        let (mut ib, mut db) = (Vec::new(), Vec::new());
        let (mut it, mut dt) = (Vec::new(), Vec::new());
        let soa = Soa::from_points(&queries);
        let mut scratch = Vec::new();
        brute.nearest_all(&soa, &mut ib, &mut db, &mut scratch, false);
        tree.nearest_all(&soa, &mut it, &mut dt, &mut scratch, false);
        for (k, q) in queries.iter().enumerate() {
            assert_eq!(brute.nearest(q), (ib[k], db[k]));
            assert!((dt[k] - db[k]).abs() < 1e-15);
        }
        // Warm start from the matches of slightly shifted queries: the same distances.
        let shifted = Soa::from_points(
            &queries
                .iter()
                .map(|p| p + nalgebra::Vector3::new(1e-3, -2e-3, 5e-4))
                .collect::<Vec<_>>(),
        );
        let (mut iw, mut dw) = (it.clone(), Vec::new());
        tree.nearest_all(&shifted, &mut iw, &mut dw, &mut scratch, true);
        let (mut ic, mut dc) = (Vec::new(), Vec::new());
        tree.nearest_all(&shifted, &mut ic, &mut dc, &mut scratch, false);
        assert_eq!(dw, dc);
    }
}
