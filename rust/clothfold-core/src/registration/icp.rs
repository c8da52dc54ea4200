//! Point-to-point ICP with nearest-neighbour correspondences, optional trimming and restarts
//! from several starting poses.

use nalgebra::Point3;

use super::kabsch::Moments;
use super::nearest::{NearestNeighbours, Soa};
use super::rigid::Rigid;
use super::starts::{so3_grid, starts_between, PrincipalFrame};
use crate::error::{Error, Result};

/// How many starting poses ICP tries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Restarts {
    /// Centroid alignment plus the principal-axes rotations over the axis orders the principal
    /// variances leave ambiguous: 5 starts when the clouds' principal axes are distinct, 9 when
    /// two of them are nearly interchangeable (a flat near-square towel), 25 when all three are.
    Auto,
    /// Centroid alignment plus the principal-axes rotations over all 6 axis orders: 25 starts.
    /// In the reward, every training frame is then aligned from every start (no bound prunes
    /// any): the exhaustive search.
    All,
    /// Exactly this many starts: centroid alignment, then the 24 principal-axes rotations, then
    /// rotations from a uniform grid over SO(3). `Count(1)` is plain ICP.
    Count(usize),
}

/// ICP settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IcpOptions {
    /// Maximum transform updates per start.
    pub max_iterations: usize,
    /// Convergence: stop when the mean error changes by less than this (metres).
    pub tolerance: f64,
    /// Fraction in [0, 1) of the worst pairs left out of each fit.
    pub trim: f64,
    /// Starting poses to try; the one with the lowest final mean error wins.
    pub restarts: Restarts,
}

impl Default for IcpOptions {
    fn default() -> Self {
        IcpOptions {
            max_iterations: 50,
            tolerance: 1e-6,
            trim: 0.0,
            restarts: Restarts::Auto,
        }
    }
}

impl IcpOptions {
    /// Checks the settings, naming the field at fault.
    pub fn validate(&self) -> Result<()> {
        if self.max_iterations == 0 {
            return Err(Error::invalid("max_iterations", "must be at least 1"));
        }
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return Err(Error::invalid(
                "tolerance",
                format!("must be finite and >= 0, got {}", self.tolerance),
            ));
        }
        if !(self.trim >= 0.0 && self.trim < 1.0) {
            return Err(Error::invalid(
                "trim",
                format!("must be in [0, 1), got {}", self.trim),
            ));
        }
        if self.restarts == Restarts::Count(0) {
            return Err(Error::invalid("restarts", "must be 'auto' or at least 1"));
        }
        Ok(())
    }
}

/// The outcome of [`icp`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IcpResult {
    /// Maps source onto target: `target ≈ R · source + t`.
    pub transform: Rigid,
    /// Mean distance (metres) from each kept source point, aligned, to its nearest target point.
    pub mean_error: f64,
    /// Root-mean-square of the same distances.
    pub rmse: f64,
    /// Transform updates made by the winning start.
    pub iterations: usize,
    /// Whether the winning start met the tolerance before `max_iterations`.
    pub converged: bool,
    /// Index of the winning start (0 is the centroid alignment).
    pub start: usize,
}

/// Scratch space reused across iterations, starts and calls.
#[derive(Default)]
pub(crate) struct Workspace {
    moved: Soa,
    index: Vec<usize>,
    previous: Vec<usize>,
    dist2: Vec<f64>,
    scratch: Vec<f64>,
    pairs: Vec<(usize, usize, f64)>,
    starts: Vec<Rigid>,
}

/// Registers `source` onto `target` by point-to-point ICP.
///
/// Errors are over the source points' nearest neighbours (the kept ones when `trim > 0`).
///
/// # Errors
/// Fewer than 3 points in either cloud, a trim that keeps fewer than 3 pairs, a cloud whose
/// points all coincide, or invalid options.
pub fn icp(
    source: &[Point3<f64>],
    target: &[Point3<f64>],
    options: &IcpOptions,
) -> Result<IcpResult> {
    options.validate()?;
    for (name, cloud) in [("source", source), ("target", target)] {
        if cloud.len() < 3 {
            return Err(Error::invalid(
                name,
                format!("needs at least 3 points, got {}", cloud.len()),
            ));
        }
        if cloud.iter().all(|p| (p - cloud[0]).norm_squared() < 1e-18) {
            return Err(Error::degenerate(name, "all points coincide"));
        }
    }
    if kept_count(source.len(), options.trim) < 3 {
        return Err(Error::invalid(
            "trim",
            format!("keeps fewer than 3 of {} pairs", source.len()),
        ));
    }
    let index = NearestNeighbours::new(target);
    let frames = needs_frames(options.restarts)
        .then(|| (PrincipalFrame::of(source), PrincipalFrame::of(target)));
    // Large clouds are queried in spatial (Morton) order: neighbouring queries then walk the same
    // branches of the tree, which keeps it in cache. The errors and the fit are sums over all
    // points, so the order changes nothing but rounding.
    let ordered;
    let source = if matches!(index, NearestNeighbours::Tree(_)) {
        ordered = morton_ordered(source);
        &ordered[..]
    } else {
        source
    };
    Ok(icp_indexed(
        source,
        target,
        &index,
        frames.as_ref().map(|(a, b)| (a, b)),
        options,
        &mut Workspace::default(),
    ))
}

/// Whether the starts for `restarts` use the clouds' principal frames.
pub(crate) fn needs_frames(restarts: Restarts) -> bool {
    restarts != Restarts::Count(1)
}

/// [`icp`] against a prebuilt index of `target`, without input checks. `frames` are the
/// principal frames of source and target, needed unless `restarts` is `Count(1)`.
pub(crate) fn icp_indexed(
    source: &[Point3<f64>],
    target: &[Point3<f64>],
    index: &NearestNeighbours,
    frames: Option<(&PrincipalFrame, &PrincipalFrame)>,
    options: &IcpOptions,
    work: &mut Workspace,
) -> IcpResult {
    let mut starts = std::mem::take(&mut work.starts);
    starting_poses(source, target, frames, options.restarts, &mut starts);
    let mut best: Option<IcpResult> = None;
    for (i, start) in starts.iter().enumerate() {
        let mut result = refine(source, target, index, *start, options, work);
        result.start = i;
        if best.is_none_or(|b| result.mean_error < b.mean_error) {
            best = Some(result);
        }
    }
    work.starts = starts;
    best.expect("at least one start")
}

/// The points sorted along a Morton (Z-order) curve over their bounding box.
fn morton_ordered(points: &[Point3<f64>]) -> Vec<Point3<f64>> {
    let mut lo = points[0];
    let mut hi = points[0];
    for p in points {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let span = (hi - lo).map(|s| if s > 0.0 { s } else { 1.0 });
    let spread = |v: u64| {
        // Interleave 21 bits with two zero bits between each.
        let mut x = v & 0x1f_ffff;
        x = (x | (x << 32)) & 0x1f_0000_0000_ffff;
        x = (x | (x << 16)) & 0x1f_0000_ff00_00ff;
        x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
        x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
        (x | (x << 2)) & 0x1249_2492_4924_9249
    };
    let scale = ((1u64 << 21) - 1) as f64;
    let mut keyed: Vec<(u64, Point3<f64>)> = points
        .iter()
        .map(|p| {
            let q = (p - lo).component_div(&span) * scale;
            let code = spread(q.x as u64) | (spread(q.y as u64) << 1) | (spread(q.z as u64) << 2);
            (code, *p)
        })
        .collect();
    keyed.sort_by_key(|&(code, _)| code);
    keyed.into_iter().map(|(_, p)| p).collect()
}

/// How many of `n` pairs a trim keeps.
pub(crate) fn kept_count(n: usize, trim: f64) -> usize {
    n - (trim * n as f64).floor() as usize
}

fn centroid(points: &[Point3<f64>]) -> nalgebra::Vector3<f64> {
    points
        .iter()
        .fold(nalgebra::Vector3::zeros(), |a, p| a + p.coords)
        / points.len() as f64
}

fn starting_poses(
    source: &[Point3<f64>],
    target: &[Point3<f64>],
    frames: Option<(&PrincipalFrame, &PrincipalFrame)>,
    restarts: Restarts,
    starts: &mut Vec<Rigid>,
) {
    starts.clear();
    let (fs, ft) = match (restarts, frames) {
        (Restarts::Count(1), _) | (_, None) => {
            starts.push(Rigid {
                rotation: nalgebra::Matrix3::identity(),
                translation: centroid(target) - centroid(source),
            });
            return;
        }
        (_, Some(frames)) => frames,
    };
    match restarts {
        Restarts::Auto => starts_between(fs, ft, false, starts),
        Restarts::All => starts_between(fs, ft, true, starts),
        Restarts::Count(n) => {
            starts_between(fs, ft, true, starts);
            starts.truncate(n);
            let (cs, ct) = (fs.centroid, ft.centroid);
            for rotation in so3_grid(n.saturating_sub(starts.len())) {
                starts.push(Rigid {
                    rotation,
                    translation: ct - rotation * cs,
                });
            }
        }
    }
}

/// One ICP run from `start`.
fn refine(
    source: &[Point3<f64>],
    target: &[Point3<f64>],
    index: &NearestNeighbours,
    start: Rigid,
    options: &IcpOptions,
    work: &mut Workspace,
) -> IcpResult {
    let keep = kept_count(source.len(), options.trim);
    let mut transform = start;
    let mut previous = f64::INFINITY;
    let mut iterations = 0;
    loop {
        work.moved.fill(source.iter().map(|p| transform.apply(p)));
        // After the first pass, each point's previous match bounds its search.
        let warm = iterations > 0;
        if warm {
            std::mem::swap(&mut work.index, &mut work.previous);
            work.index.clone_from(&work.previous);
        }
        index.nearest_all(
            &work.moved,
            &mut work.index,
            &mut work.dist2,
            &mut work.scratch,
            warm,
        );
        work.pairs.clear();
        work.pairs.extend(
            work.index
                .iter()
                .zip(&work.dist2)
                .enumerate()
                .map(|(i, (&j, &d2))| (i, j, d2)),
        );
        if keep < work.pairs.len() {
            work.pairs
                .select_nth_unstable_by(keep - 1, |a, b| a.2.total_cmp(&b.2));
            work.pairs.truncate(keep);
        }
        let (sum, sum2) = work
            .pairs
            .iter()
            .fold((0.0, 0.0), |(s, s2), p| (s + p.2.sqrt(), s2 + p.2));
        let mean = sum / keep as f64;
        let converged = (previous - mean).abs() <= options.tolerance;
        // Untrimmed matches unchanged since the last fit: the next fit, a function of the matches
        // alone (in source order), would return this very transform, whose next pass repeats
        // this one's matches and mean and so converges. Return what that pass would, without
        // running it. (With trimming the kept subset also depends on the distances.)
        let repeats = warm
            && keep == source.len()
            && iterations < options.max_iterations
            && work.index == work.previous;
        if converged || repeats || iterations == options.max_iterations {
            return IcpResult {
                transform,
                mean_error: mean,
                rmse: (sum2 / keep as f64).sqrt(),
                iterations: iterations + usize::from(repeats && !converged),
                converged: converged || repeats,
                start: 0,
            };
        }
        previous = mean;
        transform = Moments::from_matches(source, target, &work.pairs).solve_fast();
        iterations += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Vector3};

    fn towel_ring() -> Vec<Point3<f64>> {
        // 28 points around a 0.5 x 0.3 rectangle, gently curved.
        let mut pts = Vec::new();
        let (w, h) = (0.5, 0.3);
        let per = [9usize, 5, 9, 5];
        let corners = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h), (0.0, 0.0)];
        for e in 0..4 {
            for k in 0..per[e] {
                let f = k as f64 / per[e] as f64;
                let x = corners[e].0 + f * (corners[e + 1].0 - corners[e].0);
                let y = corners[e].1 + f * (corners[e + 1].1 - corners[e].1);
                pts.push(Point3::new(x, y, 0.05 * (3.0 * x).sin()));
            }
        }
        pts
    }

    #[test]
    fn recovers_small_rotation_exactly() {
        let src = towel_ring();
        let truth = Rigid {
            rotation: *Rotation3::from_euler_angles(0.03, -0.02, 0.05).matrix(),
            translation: Vector3::new(0.01, 0.005, -0.01),
        };
        let dst: Vec<_> = src.iter().map(|p| truth.apply(p)).collect();
        let opts = IcpOptions {
            restarts: Restarts::Count(1),
            tolerance: 0.0,
            max_iterations: 200,
            ..Default::default()
        };
        let r = icp(&src, &dst, &opts).unwrap();
        assert!(r.mean_error < 1e-9, "{}", r.mean_error);
        assert!((r.transform.rotation - truth.rotation).norm() < 1e-8);
    }

    #[test]
    fn restarts_escape_a_flipped_start() {
        let src = towel_ring();
        // Half a turn about the normal: plain ICP from the centroid is stuck far away.
        let truth = Rigid {
            rotation: *Rotation3::from_euler_angles(0.0, 0.0, 3.0).matrix(),
            translation: Vector3::new(1.0, 0.0, 0.0),
        };
        let dst: Vec<_> = src.iter().map(|p| truth.apply(p)).collect();
        let r = icp(&src, &dst, &IcpOptions::default()).unwrap();
        assert!(r.mean_error < 1e-6, "{}", r.mean_error);
    }

    #[test]
    fn trimming_ignores_an_outlier() {
        let src = towel_ring();
        let mut dst = src.clone();
        dst[5] += Vector3::new(0.0, 0.0, 0.5);
        let opts = IcpOptions {
            trim: 0.1,
            ..Default::default()
        };
        let r = icp(&src, &dst, &opts).unwrap();
        assert!(r.mean_error < 1e-9);
    }

    #[test]
    fn options_are_checked() {
        let src = towel_ring();
        for bad in [
            IcpOptions {
                max_iterations: 0,
                ..Default::default()
            },
            IcpOptions {
                tolerance: -1.0,
                ..Default::default()
            },
            IcpOptions {
                trim: 1.0,
                ..Default::default()
            },
            IcpOptions {
                restarts: Restarts::Count(0),
                ..Default::default()
            },
        ] {
            assert!(icp(&src, &src, &bad).is_err());
        }
        let tiny = IcpOptions {
            trim: 0.95,
            ..Default::default()
        };
        assert_eq!(icp(&src, &src, &tiny).unwrap_err().argument(), "trim");
    }
}
