//! A lower bound on the registration error of one cloud onto another that holds for every rigid
//! transform, so for every ICP start: the reward skips a training frame whose bound already
//! exceeds the best error found, and still returns exactly what the exhaustive search returns.
//!
//! # The bound
//!
//! Let `x₁ … xₙ` be the source (a training frame), `Y` the target (the current frame) and `T` any
//! rigid transform. ICP's error at `T` is the mean of `dᵢ = min_{y∈Y} ‖T xᵢ − y‖` over the `m`
//! smallest `dᵢ` (`m = n` without trimming). Let `aᵢ ∈ Y` be the point nearest `T xᵢ` and
//! `D = max_{y,y'∈Y} ‖y − y'‖` the target's diameter. A rigid `T` keeps `‖T xᵢ − T xₖ‖ = ‖xᵢ − xₖ‖`,
//! so by the triangle inequality
//!
//! ```text
//! ‖xᵢ − xₖ‖ ≤ ‖T xᵢ − aᵢ‖ + ‖aᵢ − aₖ‖ + ‖aₖ − T xₖ‖ ≤ dᵢ + D + dₖ,
//! ```
//!
//! i.e. `dᵢ + dₖ ≥ gᵢₖ := max(0, ‖xᵢ − xₖ‖ − D)` for every pair. For the kept set `S` (`|S| = m`),
//! each `dᵢ` appears in `m − 1` of the pairs within `S`, so
//!
//! ```text
//! Σ_{i∈S} dᵢ = 1/(m−1) · Σ_{i<k ∈ S} (dᵢ + dₖ) ≥ 1/(m−1) · (sum of the C(m,2) smallest gᵢₖ),
//! ```
//!
//! and the error is at least that sum over `m (m − 1)`. The bound depends on neither `T` nor the
//! start, so it bounds the final error of every start at once: a frame whose bound is above the
//! best error so far cannot win, and one whose bound equals it cannot win on a tie unless its
//! index is lower (ties go to the lowest index). It is sharp for a source larger than the target
//! (a flat training towel against a folded or crumpled current one) and zero when the source fits
//! inside the target's diameter.
//!
//! # What is not a bound
//!
//! An ICP start cannot be abandoned by its running error: for point-to-point ICP with
//! nearest-neighbour matches, the *sum of squared* distances is non-increasing over iterations
//! (the fit minimises it for fixed matches, and re-matching to the nearest points cannot raise
//! it), which bounds the final error from *above*, never from below: a start whose current error
//! exceeds the best may still descend below it. Nor is the mean distance itself monotone. Any
//! valid early exit needs a bound over all the transforms a start may still reach, which is what
//! the bound above gives, for all of them.
//!
//! # Rounding
//!
//! The computed ICP error and transform carry rounding errors of order 1e-15 relative to the
//! clouds' coordinates; [`PairDistances::lower_bound`] subtracts a margin of 1e-9 times the largest
//! coordinate magnitude, far above them, so that a frame is never skipped on rounding alone.

use nalgebra::Point3;

/// A source cloud's pairwise distances, sorted ascending, with their running sums.
#[derive(Debug, Clone)]
pub(crate) struct PairDistances {
    sorted: Vec<f64>,
    /// `prefix[p]` is the sum of the `p` smallest distances.
    prefix: Vec<f64>,
    scale: f64,
}

impl PairDistances {
    /// The pairwise distances of `points` (at least 2).
    pub(crate) fn of(points: &[Point3<f64>]) -> Self {
        let mut sorted = Vec::with_capacity(points.len() * (points.len() - 1) / 2);
        for (i, p) in points.iter().enumerate() {
            sorted.extend(points[i + 1..].iter().map(|q| (p - q).norm()));
        }
        sorted.sort_unstable_by(f64::total_cmp);
        let mut prefix = Vec::with_capacity(sorted.len() + 1);
        prefix.push(0.0);
        for d in &sorted {
            prefix.push(prefix[prefix.len() - 1] + d);
        }
        PairDistances {
            sorted,
            prefix,
            scale: coordinate_scale(points),
        }
    }

    /// A lower bound on the mean of the `keep` smallest nearest-neighbour distances from this
    /// cloud, moved by any rigid transform, to a target of diameter `diameter` whose largest
    /// coordinate magnitude is `target_scale` (see the module doc). Needs `keep ≥ 2`.
    pub(crate) fn lower_bound(&self, diameter: f64, target_scale: f64, keep: usize) -> f64 {
        let count = (keep * (keep - 1) / 2).min(self.sorted.len());
        let within = self.sorted[..count].partition_point(|&d| d <= diameter);
        let excess =
            (self.prefix[count] - self.prefix[within]) - (count - within) as f64 * diameter;
        let bound = excess / (keep * (keep - 1)) as f64;
        bound - 1e-9 * (1.0 + self.scale.max(target_scale))
    }
}

/// The largest distance between two points of `points`.
pub(crate) fn diameter(points: &[Point3<f64>]) -> f64 {
    let mut d2 = 0.0f64;
    for (i, p) in points.iter().enumerate() {
        for q in &points[i + 1..] {
            d2 = d2.max((p - q).norm_squared());
        }
    }
    d2.sqrt()
}

/// The largest coordinate magnitude of `points`.
pub(crate) fn coordinate_scale(points: &[Point3<f64>]) -> f64 {
    points.iter().map(|p| p.coords.amax()).fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::registration::{icp, IcpOptions, Restarts, Rigid};
    use nalgebra::{Rotation3, Vector3};

    fn lcg(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn a_cloud_larger_than_the_target_is_bounded_away_from_zero() {
        // A 1 m segment of 11 points onto a 0.2 m one: most pairs exceed the target's diameter.
        let src: Vec<_> = (0..11)
            .map(|i| Point3::new(0.1 * i as f64, 0.0, 0.0))
            .collect();
        let dst: Vec<_> = (0..11)
            .map(|i| Point3::new(0.02 * i as f64, 0.0, 0.0))
            .collect();
        let pairs = PairDistances::of(&src);
        let bound = pairs.lower_bound(diameter(&dst), coordinate_scale(&dst), 11);
        let best = icp(
            &src,
            &dst,
            &IcpOptions {
                restarts: Restarts::Count(60),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(bound > 0.1, "{bound}");
        assert!(bound <= best.mean_error, "{bound} vs {}", best.mean_error);
        // Exactly: 8·0.1 + 7·0.2 + … + 1·0.8 = 12 m of excess over D, divided by m (m − 1) = 110.
        assert!((bound - 12.0 / 110.0).abs() < 1e-8, "{bound}");
    }

    #[test]
    fn never_above_the_error_at_any_rigid_transform() {
        let mut next = lcg(3);
        for trial in 0..200 {
            let n = 5 + trial % 20;
            let size = 0.2 + 2.0 * next();
            let src: Vec<_> = (0..n)
                .map(|_| Point3::new(size * next(), size * next(), 0.3 * size * next()))
                .collect();
            let dst: Vec<_> = (0..4 + trial % 30)
                .map(|_| Point3::new(next(), 0.5 * next(), 0.2 * next()))
                .collect();
            let pairs = PairDistances::of(&src);
            let (d, scale) = (diameter(&dst), coordinate_scale(&dst));
            for _ in 0..20 {
                let t = Rigid {
                    rotation: *Rotation3::from_euler_angles(
                        6.3 * next(),
                        6.3 * next(),
                        6.3 * next(),
                    )
                    .matrix(),
                    translation: Vector3::new(next(), next(), next()) - Vector3::repeat(0.5),
                };
                let mut dist: Vec<f64> = src
                    .iter()
                    .map(|p| {
                        let q = t.apply(p);
                        dst.iter()
                            .map(|y| (q - y).norm())
                            .fold(f64::INFINITY, f64::min)
                    })
                    .collect();
                dist.sort_unstable_by(f64::total_cmp);
                for keep in [n, n - 1, 3] {
                    let mean = dist[..keep].iter().sum::<f64>() / keep as f64;
                    let bound = pairs.lower_bound(d, scale, keep);
                    assert!(
                        bound <= mean,
                        "trial {trial}, keep {keep}: {bound} > {mean}"
                    );
                }
            }
        }
    }
}
