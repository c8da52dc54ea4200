//! Rebuilding missing towel markers from the other markers of their edge (the paper's method).
//!
//! For each frame and each edge with missing markers: the best plane through the edge's present
//! markers by orthogonal distance regression (SVD of the centred points), their coordinates in
//! that plane through a QR decomposition of its basis, a cubic `y(x)` fitted by least squares
//! on the Vandermonde matrix, each missing marker placed on the curve at its position along the
//! edge (markers are evenly spaced in arc length), and the result mapped back to 3-D. Beyond
//! the paper, the small out-of-plane offset of the markers is fitted by a second cubic, so a
//! twisted edge is not flattened.

use nalgebra::{Matrix3, Matrix3x2, Vector2, Vector3};

use super::fill_method::FillMethod;
use super::polyfit::{polyder, polyfit, polyval};
use crate::error::{Error, Result};

/// Five-point Gauss–Legendre nodes and weights on `[-1, 1]`.
const GL_X: [f64; 5] = [
    -0.906_179_845_938_664,
    -0.538_469_310_105_683,
    0.0,
    0.538_469_310_105_683,
    0.906_179_845_938_664,
];
const GL_W: [f64; 5] = [
    0.236_926_885_056_189,
    0.478_628_670_499_366,
    0.568_888_888_888_889,
    0.478_628_670_499_366,
    0.236_926_885_056_189,
];

/// Counts from [`fill_edges`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EdgeFillCounts {
    /// Samples filled.
    pub filled: usize,
    /// `(frame, edge)` pairs with missing markers that could not be rebuilt (too few markers
    /// for the cubic, or an edge folded so that the curve is not a function in its plane).
    pub failures: usize,
    /// `(frame, edge)` pairs that had missing markers at all.
    pub attempts: usize,
}

/// Fills, in place, the missing markers of ring-ordered points `(T, K, 3)` from the other
/// markers of their edge, marking them [`FillMethod::Edge`] in `methods` `(T, K)`.
///
/// `corners` are the ring positions of the towel's corners; `min_points ≥ 4` is how many present
/// markers an edge needs for the cubic; markers more than `max_extrapolation` positions beyond
/// the outermost present marker of their edge are left missing (the cubic is unreliable
/// there; `usize::MAX` extrapolates as far as needed). A corner missing on both its edges gets
/// the mean of the two reconstructions.
///
/// # Errors
/// Mismatched lengths, invalid corners, `min_points < 4`.
pub fn fill_edges(
    points: &mut [f64],
    methods: &mut [u8],
    frames: usize,
    k: usize,
    corners: &[usize; 4],
    min_points: usize,
    max_extrapolation: usize,
) -> Result<EdgeFillCounts> {
    super::edges::check_corners(corners, k)?;
    if points.len() != frames * k * 3 || methods.len() != frames * k {
        return Err(Error::shape(
            "points",
            format!("({frames}, {k}, 3)"),
            format!("{} values", points.len()),
        ));
    }
    if min_points < 4 {
        return Err(Error::invalid(
            "min_edge_points",
            format!("must be >= 4 (a cubic has 4 coefficients), got {min_points}"),
        ));
    }
    let edges: Vec<Vec<usize>> = (0..4)
        .map(|e| {
            let end = if e == 3 { k } else { corners[e + 1] };
            (corners[e]..=end).map(|r| r % k).collect()
        })
        .collect();
    let mut counts = EdgeFillCounts::default();
    let mut sum = vec![Vector3::zeros(); k];
    let mut n_sum = vec![0u32; k];
    for t in 0..frames {
        let frame = &points[t * k * 3..(t + 1) * k * 3];
        let at = |r: usize| Vector3::new(frame[3 * r], frame[3 * r + 1], frame[3 * r + 2]);
        let ok = |r: usize| frame[3 * r..3 * r + 3].iter().all(|v| v.is_finite());
        if (0..k).all(ok) {
            continue;
        }
        sum.iter_mut().for_each(|s| *s = Vector3::zeros());
        n_sum.iter_mut().for_each(|n| *n = 0);
        for edge in &edges {
            let missing: Vec<usize> = (0..edge.len()).filter(|&j| !ok(edge[j])).collect();
            if missing.is_empty() {
                continue;
            }
            counts.attempts += 1;
            let present: Vec<(usize, Vector3<f64>)> = (0..edge.len())
                .filter(|&j| ok(edge[j]))
                .map(|j| (j, at(edge[j])))
                .collect();
            let (first, last) = match (present.first(), present.last()) {
                (Some(a), Some(b)) => (a.0, b.0),
                _ => (0, 0),
            };
            let missing: Vec<usize> = missing
                .into_iter()
                .filter(|&j| {
                    j + max_extrapolation >= first && j <= last.saturating_add(max_extrapolation)
                })
                .collect();
            match rebuild_edge(&present, &missing, min_points) {
                Some(rebuilt) => {
                    for (&j, p) in missing.iter().zip(rebuilt) {
                        sum[edge[j]] += p;
                        n_sum[edge[j]] += 1;
                    }
                }
                None => counts.failures += 1,
            }
        }
        for r in 0..k {
            if n_sum[r] > 0 {
                let p = sum[r] / n_sum[r] as f64;
                let o = (t * k + r) * 3;
                points[o..o + 3].copy_from_slice(p.as_slice());
                methods[t * k + r] = FillMethod::Edge as u8;
                counts.filled += 1;
            }
        }
    }
    Ok(counts)
}

/// The fitted plane and curves of one edge in one frame: what [`rebuild_edge`] computes,
/// exposed for figures and tests.
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeFit {
    /// Centroid of the edge's present markers.
    pub centre: Vector3<f64>,
    /// In-plane axes (along the edge, across it) and the plane's normal.
    pub axes: [Vector3<f64>; 3],
    /// 2-D coordinates `(x, y)` of the present markers in the plane.
    pub flat: Vec<[f64; 2]>,
    /// Offset `x₀` and half-range `h` of the normalisation `ξ = (x − x₀) / h`.
    pub x_scale: (f64, f64),
    /// Cubic `y(ξ) / h` (lowest degree first).
    pub curve: Vec<f64>,
    /// Cubic of the out-of-plane offset `w(ξ) / h`.
    pub offset: Vec<f64>,
}

impl EdgeFit {
    /// The 3-D point on the fitted edge at normalised abscissa `xi`.
    pub fn point(&self, xi: f64) -> Vector3<f64> {
        let (x0, h) = self.x_scale;
        self.centre
            + self.axes[0] * (xi * h + x0)
            + self.axes[1] * (polyval(&self.curve, xi) * h)
            + self.axes[2] * (polyval(&self.offset, xi) * h)
    }

    fn speed(&self, xi: f64) -> f64 {
        let a = polyder(&self.curve, xi);
        let b = polyder(&self.offset, xi);
        (1.0 + a * a + b * b).sqrt()
    }

    /// Arc length (in units of `h`) of the fitted curve between normalised abscissae.
    pub fn arc(&self, from: f64, to: f64) -> f64 {
        let (m, r) = (0.5 * (from + to), 0.5 * (to - from));
        r * GL_X
            .iter()
            .zip(GL_W)
            .map(|(&x, w)| w * self.speed(m + r * x))
            .sum::<f64>()
    }
}

/// Fits the plane and the two cubics to an edge's present markers `(position along the edge,
/// point)`, in increasing position. `None` when there are fewer than `min_points` of them, the
/// fit is rank deficient, or the markers do not advance monotonically along the curve.
pub fn fit_edge(present: &[(usize, Vector3<f64>)], min_points: usize) -> Option<EdgeFit> {
    let n = present.len();
    if n < min_points.max(4) {
        return None;
    }
    let centre = present.iter().fold(Vector3::zeros(), |a, (_, p)| a + p) / n as f64;
    let mut scatter = Matrix3::zeros();
    for (_, p) in present {
        let d = p - centre;
        scatter += d * d.transpose();
    }
    let svd = scatter.svd(true, false);
    let u = svd.u?;
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let mut along: Vector3<f64> = u.column(idx[0]).into_owned();
    let across: Vector3<f64> = u.column(idx[1]).into_owned();
    if along.dot(&(present[n - 1].1 - present[0].1)) < 0.0 {
        along = -along;
    }
    // The plane's coordinates by QR of its basis: d ≈ Q R c, so c = R⁻¹ Qᵀ d.
    let basis = Matrix3x2::from_columns(&[along, across]);
    let qr = basis.qr();
    let (q, r) = (qr.q(), qr.r());
    let normal = along.cross(&across);
    let mut flat = Vec::with_capacity(n);
    let mut w = Vec::with_capacity(n);
    for (_, p) in present {
        let d = p - centre;
        let c: Vector2<f64> = r.solve_upper_triangular(&(q.transpose() * d))?;
        flat.push([c.x, c.y]);
        w.push(d.dot(&normal));
    }
    if flat.windows(2).any(|f| f[1][0] <= f[0][0]) {
        return None;
    }
    let x0 = 0.5 * (flat[0][0] + flat[n - 1][0]);
    let h = 0.5 * (flat[n - 1][0] - flat[0][0]);
    if h <= 0.0 {
        return None;
    }
    let xi: Vec<f64> = flat.iter().map(|f| (f[0] - x0) / h).collect();
    let ys: Vec<f64> = flat.iter().map(|f| f[1] / h).collect();
    let ws: Vec<f64> = w.iter().map(|v| v / h).collect();
    let curve = polyfit(&xi, &ys, 3)?;
    let offset = polyfit(&xi, &ws, 3)?;
    Some(EdgeFit {
        centre,
        axes: [along, across, normal],
        flat,
        x_scale: (x0, h),
        curve,
        offset,
    })
}

/// Positions along the edge → rebuilt points, for `missing` positions, from the `present`
/// `(position, point)` pairs (increasing position). `None` when [`fit_edge`] fails.
pub fn rebuild_edge(
    present: &[(usize, Vector3<f64>)],
    missing: &[usize],
    min_points: usize,
) -> Option<Vec<Vector3<f64>>> {
    let fit = fit_edge(present, min_points)?;
    let n = present.len();
    let (x0, h) = fit.x_scale;
    let xi: Vec<f64> = fit.flat.iter().map(|f| (f[0] - x0) / h).collect();
    let s: Vec<f64> = xi.iter().map(|&x| fit.arc(xi[0], x)).collect();
    let pos: Vec<f64> = present.iter().map(|(j, _)| *j as f64).collect();
    let spacing = s[n - 1] / (pos[n - 1] - pos[0]);
    let x_spacing = (xi[n - 1] - xi[0]) / (pos[n - 1] - pos[0]);
    let mut out = Vec::with_capacity(missing.len());
    for &j in missing {
        let jf = j as f64;
        let b = pos.iter().position(|&p| p > jf);
        let (target, mut x) = match b {
            Some(b) if b > 0 => {
                let a = b - 1;
                let f = (jf - pos[a]) / (pos[b] - pos[a]);
                (s[a] + f * (s[b] - s[a]), xi[a] + f * (xi[b] - xi[a]))
            }
            Some(_) => ((jf - pos[0]) * spacing, xi[0] + (jf - pos[0]) * x_spacing),
            None => (
                s[n - 1] + (jf - pos[n - 1]) * spacing,
                xi[n - 1] + (jf - pos[n - 1]) * x_spacing,
            ),
        };
        for _ in 0..8 {
            let step = (fit.arc(xi[0], x) - target) / fit.speed(x);
            x = (x - step).clamp(-4.0, 4.0);
            if step.abs() < 1e-12 {
                break;
            }
        }
        out.push(fit.point(x));
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points evenly spaced in arc length along a planar arc of a circle, tilted in 3-D.
    fn arc_edge(n: usize) -> Vec<Vector3<f64>> {
        let radius = 2.0;
        let tilt = nalgebra::Rotation3::from_euler_angles(0.3, -0.2, 0.7);
        (0..n)
            .map(|i| {
                let a = -0.2 + 0.4 * i as f64 / (n - 1) as f64;
                tilt * Vector3::new(radius * a.sin(), radius * (1.0 - a.cos()), 0.0)
                    + Vector3::new(0.1, 0.2, 1.0)
            })
            .collect()
    }

    #[test]
    fn rebuilds_missing_points_of_a_circular_edge() {
        let pts = arc_edge(10);
        let missing = [0usize, 4, 5, 9];
        let present: Vec<(usize, Vector3<f64>)> = (0..10)
            .filter(|j| !missing.contains(j))
            .map(|j| (j, pts[j]))
            .collect();
        let rebuilt = rebuild_edge(&present, &missing, 4).unwrap();
        for (&j, p) in missing.iter().zip(&rebuilt) {
            // A cubic through an arc of 0.8 m chord: sub-millimetre, even extrapolated.
            assert!(
                (p - pts[j]).norm() < 5e-4,
                "marker {j}: {}",
                (p - pts[j]).norm()
            );
        }
    }

    #[test]
    fn extrapolation_is_limited() {
        let ring = crate::mocap::edges::tests_support::ring();
        let k = ring.len();
        let mut pts: Vec<f64> = ring.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
        // Ring positions 0..=2 missing: on edge 0 they lie 3, 2 and 1 beyond the first present
        // marker (3); on edge 3 (which ends at corner 0) position 0 is 1 beyond 27.
        for r in 0..3 {
            pts[3 * r..3 * r + 3].fill(f64::NAN);
        }
        let mut methods = super::super::fill_method::initial_methods(&pts);
        fill_edges(&mut pts, &mut methods, 1, k, &[0, 9, 14, 23], 4, 1).unwrap();
        assert_eq!(&methods[..3], &[1, 4, 1]);
    }

    #[test]
    fn fails_with_fewer_than_four_points() {
        let pts = arc_edge(6);
        let present: Vec<(usize, Vector3<f64>)> = [0, 2, 5].iter().map(|&j| (j, pts[j])).collect();
        assert!(rebuild_edge(&present, &[1], 4).is_none());
    }

    #[test]
    fn fills_frames_and_counts_failures() {
        // A flat 0.9 × 0.5 ring with two markers missing on the long edge in frame 0 and all
        // but three missing on a short edge in frame 1.
        let ring = crate::mocap::edges::tests_support::ring();
        let k = ring.len();
        let mut pts: Vec<f64> = Vec::new();
        for _ in 0..2 {
            for p in &ring {
                pts.extend_from_slice(&[p.x, p.y, p.z]);
            }
        }
        let truth = pts.clone();
        for r in [3usize, 4] {
            pts[3 * r..3 * r + 3].fill(f64::NAN);
        }
        for r in [10usize, 11, 12] {
            let o = (k + r) * 3;
            pts[o..o + 3].fill(f64::NAN);
        }
        let mut methods = super::super::fill_method::initial_methods(&pts);
        let c = fill_edges(&mut pts, &mut methods, 2, k, &[0, 9, 14, 23], 4, usize::MAX).unwrap();
        assert_eq!(c.failures, 1);
        assert_eq!(c.filled, 2);
        for r in [3usize, 4] {
            let e: f64 = (0..3)
                .map(|i| (pts[3 * r + i] - truth[3 * r + i]).powi(2))
                .sum();
            // The edge z = 0.05 sin 3x is not a cubic: about 1 mm of model error.
            assert!(e.sqrt() < 2e-3, "marker {r}: {}", e.sqrt());
            assert_eq!(methods[r], FillMethod::Edge as u8);
        }
        assert!(pts[(k + 10) * 3].is_nan());
    }
}
