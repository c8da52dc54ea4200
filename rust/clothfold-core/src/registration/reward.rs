//! The towel paper's reward (Algorithm 1): the smallest registration error between the current
//! final frame and every training final frame, `exp(−error_mm / 100)`.
//!
//! With ICP, a training frame is skipped when a lower bound on its error over every rigid
//! transform (see [`super::error_bound`]) is no better than the best error so far: the frames
//! are visited in index order and ties go to the lowest index, so a skipped frame could neither
//! have lowered the minimum nor won a tie, and the result is exactly the exhaustive search's.
//! `Restarts::All` skips nothing.

use nalgebra::Point3;
use rayon::prelude::*;

use super::error_bound::{coordinate_scale, diameter, PairDistances};
use super::icp::{icp_indexed, kept_count, needs_frames, IcpOptions, Restarts, Workspace};
use super::kabsch::Moments;
use super::nearest::NearestNeighbours;
use super::starts::PrincipalFrame;
use crate::error::{Error, Result};

/// The reward's length scale: `R = exp(−e / ERROR_SCALE_MM)` with `e` in millimetres.
pub const ERROR_SCALE_MM: f64 = 100.0;

/// How the error between two final frames is measured.
#[derive(Debug, Clone, PartialEq)]
pub enum ErrorMethod {
    /// The paper's: ICP of the training frame onto the current one, mean nearest-neighbour error.
    Icp(IcpOptions),
    /// Labelled markers: Kabsch on corresponding markers, best over the given relabelings of the
    /// current frame (each a permutation of `0..K`; e.g. the symmetries of the towel's marker
    /// ring). Needs no correspondence search.
    Labelled(Vec<Vec<usize>>),
}

/// The best match of a current frame among the training frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatchResult {
    /// Registration error in metres (mean distance).
    pub error: f64,
    /// Index of the training frame that matched best (lowest index on ties).
    pub index: usize,
}

impl MatchResult {
    /// The paper's reward for this match.
    pub fn reward(&self) -> f64 {
        reward_from_error_m(self.error)
    }
}

/// `exp(−1000 e / 100)`: the reward for a registration error of `e` metres.
pub fn reward_from_error_m(error_m: f64) -> f64 {
    (-(error_m * 1000.0) / ERROR_SCALE_MM).exp()
}

/// Training frames checked against the method's settings, with their principal frames when the
/// ICP restarts need them.
struct Training<'a> {
    frames: &'a [Point3<f64>],
    k: usize,
    principal: Vec<PrincipalFrame>,
    /// Each frame's pairwise distances, for the lower bound; empty when nothing is skipped.
    pairs: Vec<PairDistances>,
}

impl<'a> Training<'a> {
    fn new(frames: &'a [Point3<f64>], s: usize, k: usize, method: &ErrorMethod) -> Result<Self> {
        if s == 0 {
            return Err(Error::invalid(
                "training_finals",
                "the training set is empty",
            ));
        }
        if k < 3 {
            return Err(Error::invalid(
                "training_finals",
                format!("needs at least 3 markers per frame, got {k}"),
            ));
        }
        for (i, frame) in frames.chunks_exact(k).enumerate() {
            if frame.iter().all(|p| (p - frame[0]).norm_squared() < 1e-18) {
                return Err(Error::degenerate(
                    "training_finals",
                    format!("all points of frame {i} coincide"),
                ));
            }
        }
        match method {
            ErrorMethod::Icp(opts) => {
                opts.validate()?;
                if opts.trim * k as f64 > (k - 3) as f64 {
                    return Err(Error::invalid(
                        "trim",
                        format!("keeps fewer than 3 of {k} pairs"),
                    ));
                }
            }
            ErrorMethod::Labelled(perms) => {
                if perms.is_empty() {
                    return Err(Error::invalid("permutations", "must not be empty"));
                }
                for (i, p) in perms.iter().enumerate() {
                    let mut seen = vec![false; k];
                    let ok = p.len() == k
                        && p.iter()
                            .all(|&j| j < k && !std::mem::replace(&mut seen[j], true));
                    if !ok {
                        return Err(Error::invalid(
                            "permutations",
                            format!("row {i} is not a permutation of 0..{k}"),
                        ));
                    }
                }
            }
        }
        let principal = match method {
            ErrorMethod::Icp(opts) if needs_frames(opts.restarts) => {
                frames.chunks_exact(k).map(PrincipalFrame::of).collect()
            }
            _ => Vec::new(),
        };
        let pairs = match method {
            ErrorMethod::Icp(opts) if opts.restarts != Restarts::All => {
                frames.chunks_exact(k).map(PairDistances::of).collect()
            }
            _ => Vec::new(),
        };
        Ok(Training {
            frames,
            k,
            principal,
            pairs,
        })
    }

    fn check_current(&self, argument: &str, current: &[Point3<f64>]) -> Result<()> {
        if current.len() != self.k {
            return Err(Error::shape(
                argument,
                format!("({}, 3) like training_finals' frames", self.k),
                format!("({}, 3)", current.len()),
            ));
        }
        if current
            .iter()
            .all(|p| (p - current[0]).norm_squared() < 1e-18)
        {
            return Err(Error::degenerate(argument, "all points coincide"));
        }
        Ok(())
    }

    fn best(&self, current: &[Point3<f64>], method: &ErrorMethod) -> MatchResult {
        let mut best = MatchResult {
            error: f64::INFINITY,
            index: 0,
        };
        match method {
            ErrorMethod::Icp(opts) => {
                // The current frame is ICP's target in every pair: index it once.
                let index = NearestNeighbours::new(current);
                let current_frame =
                    needs_frames(opts.restarts).then(|| PrincipalFrame::of(current));
                let mut work = Workspace::default();
                let keep = kept_count(self.k, opts.trim);
                let (size, scale) = (diameter(current), coordinate_scale(current));
                for (i, frame) in self.frames.chunks_exact(self.k).enumerate() {
                    // Every earlier frame has a lower index: a bound equal to the best so far
                    // cannot win either.
                    if self
                        .pairs
                        .get(i)
                        .is_some_and(|p| p.lower_bound(size, scale, keep) >= best.error)
                    {
                        continue;
                    }
                    let frames = current_frame.as_ref().map(|c| (&self.principal[i], c));
                    let r = icp_indexed(frame, current, &index, frames, opts, &mut work);
                    if r.mean_error < best.error {
                        best = MatchResult {
                            error: r.mean_error,
                            index: i,
                        };
                    }
                }
            }
            ErrorMethod::Labelled(perms) => {
                for (i, frame) in self.frames.chunks_exact(self.k).enumerate() {
                    for p in perms {
                        let e = labelled_error(frame, current, p);
                        if e < best.error {
                            best = MatchResult { error: e, index: i };
                        }
                    }
                }
            }
        }
        best
    }
}

/// Mean distance after the best rigid fit of `frame[i]` onto `current[p[i]]`.
fn labelled_error(frame: &[Point3<f64>], current: &[Point3<f64>], p: &[usize]) -> f64 {
    let pairs = || frame.iter().zip(p.iter().map(|&j| &current[j]));
    let fit = Moments::accumulate(pairs(), None).solve_fast();
    pairs().map(|(s, t)| (fit.apply(s) - t).norm()).sum::<f64>() / frame.len() as f64
}

/// Algorithm 1 without the exponential: the smallest error between `current` (K points) and the
/// training frames (`s` frames of `k` points, frame-major), and which frame gave it.
///
/// # Errors
/// An empty training set, fewer than 3 markers, a K mismatch, coincident frames, non-finite
/// values (checked by the caller's conversion), or invalid method settings.
pub fn min_error(
    training: &[Point3<f64>],
    s: usize,
    k: usize,
    current: &[Point3<f64>],
    method: &ErrorMethod,
) -> Result<MatchResult> {
    let t = Training::new(training, s, k, method)?;
    t.check_current("final", current)?;
    Ok(t.best(current, method))
}

/// [`min_error`] for many current frames (`c` frames of `k` points), in parallel over frames.
pub fn rewards(
    training: &[Point3<f64>],
    s: usize,
    k: usize,
    currents: &[Point3<f64>],
    method: &ErrorMethod,
) -> Result<Vec<MatchResult>> {
    let t = Training::new(training, s, k, method)?;
    if !currents.len().is_multiple_of(k) {
        return Err(Error::shape(
            "finals",
            format!("(C, {k}, 3)"),
            format!("{} points", currents.len()),
        ));
    }
    for (i, frame) in currents.chunks_exact(k).enumerate() {
        t.check_current(&format!("finals[{i}]"), frame)?;
    }
    Ok(currents
        .par_chunks_exact(k)
        .map(|frame| t.best(frame, method))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::registration::{ring_permutations, Restarts, Rigid};
    use nalgebra::{Rotation3, Vector3};

    fn ring(scale: f64) -> Vec<Point3<f64>> {
        (0..28)
            .map(|i| {
                let a = i as f64 / 28.0 * std::f64::consts::TAU;
                Point3::new(0.4 * scale * a.cos(), 0.2 * a.sin(), 0.03 * (2.0 * a).cos())
            })
            .collect()
    }

    #[test]
    fn identical_frame_has_reward_one() {
        let training: Vec<_> = [ring(1.0), ring(1.3)].concat();
        let m = min_error(
            &training,
            2,
            28,
            &ring(1.0),
            &ErrorMethod::Icp(IcpOptions::default()),
        )
        .unwrap();
        assert_eq!(m.index, 0);
        assert!(m.error < 1e-12);
        assert!((m.reward() - 1.0).abs() < 1e-9);
    }

    /// 28 markers around a 0.5 × 0.3 rectangle, 9 and 5 per side, corners 0, 9, 14, 23, bent
    /// into a shape with no symmetry of its own.
    fn bent_towel() -> Vec<Point3<f64>> {
        let corners = [(0.0, 0.0), (0.5, 0.0), (0.5, 0.3), (0.0, 0.3), (0.0, 0.0)];
        let per = [9usize, 5, 9, 5];
        (0..4)
            .flat_map(|e| {
                (0..per[e]).map(move |k| {
                    let f = k as f64 / per[e] as f64;
                    let (a, b) = (corners[e], corners[e + 1]);
                    let (x, y) = (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1));
                    Point3::new(x, y, 0.3 * x * x + 0.1 * y)
                })
            })
            .collect()
    }

    #[test]
    fn labelled_method_sees_through_a_relabeling() {
        let frame = bent_towel();
        let truth = Rigid {
            rotation: *Rotation3::from_euler_angles(0.4, 0.1, 2.0).matrix(),
            translation: Vector3::new(0.5, 0.0, 1.0),
        };
        // The current frame is the same shape with the labels of the towel turned over (corner 0
        // where corner 9 was): ICP would not notice, plain Kabsch on the labels would.
        let perms = ring_permutations(28, &[0, 9, 14, 23]);
        let reversal = perms.iter().find(|p| p[0] == 9).unwrap();
        let current: Vec<_> = (0..28).map(|i| truth.apply(&frame[reversal[i]])).collect();
        let only_identity = ErrorMethod::Labelled(vec![(0..28).collect()]);
        let symmetric = ErrorMethod::Labelled(perms.clone());
        let plain = min_error(&frame, 1, 28, &current, &only_identity).unwrap();
        let best = min_error(&frame, 1, 28, &current, &symmetric).unwrap();
        assert!(best.error < 1e-9, "{}", best.error);
        assert!(plain.error > 1e-2);
    }

    #[test]
    fn batch_matches_single() {
        let training: Vec<_> = [ring(1.0), ring(1.2), ring(0.9)].concat();
        let currents: Vec<_> = [ring(1.1), ring(0.95)].concat();
        let method = ErrorMethod::Icp(IcpOptions {
            restarts: Restarts::Count(3),
            ..Default::default()
        });
        let batch = rewards(&training, 3, 28, &currents, &method).unwrap();
        for (c, b) in currents.chunks_exact(28).zip(&batch) {
            assert_eq!(*b, min_error(&training, 3, 28, c, &method).unwrap());
        }
    }

    /// The bound skips frames (on these shapes, about a third of them), yet the result is the
    /// exhaustive search's to the bit, with and without trimming, on towels from 1:1 to 2:1.
    #[test]
    fn skipping_frames_by_the_bound_changes_no_result() {
        use crate::registration::synthetic::{random_final, Lcg};
        let mut rng = Lcg(11);
        let mut skipped = 0;
        for trial in 0..40 {
            let training: Vec<Point3<f64>> = (0..30)
                .flat_map(|_| random_final(&mut rng, (1.0, 2.0)))
                .collect();
            // Smaller current frames (a crumpled or folded-up towel), where the bound bites.
            let shrink = if trial % 2 == 0 { 1.0 } else { 0.6 };
            let current: Vec<Point3<f64>> = random_final(&mut rng, (1.0, 2.0))
                .iter()
                .map(|p| Point3::from(p.coords * shrink))
                .collect();
            for (restarts, trim) in [
                (Restarts::Auto, 0.0),
                (Restarts::Count(3), 0.0),
                (Restarts::Auto, 0.1),
            ] {
                let method = ErrorMethod::Icp(IcpOptions {
                    restarts,
                    trim,
                    ..Default::default()
                });
                let mut t = Training::new(&training, 30, 28, &method).unwrap();
                let fast = t.best(&current, &method);
                let keep = kept_count(28, trim);
                let (size, scale) = (diameter(&current), coordinate_scale(&current));
                skipped += t
                    .pairs
                    .iter()
                    .filter(|p| p.lower_bound(size, scale, keep) >= fast.error)
                    .count();
                t.pairs.clear();
                let full = t.best(&current, &method);
                assert_eq!(fast.error.to_bits(), full.error.to_bits(), "trial {trial}");
                assert_eq!(fast.index, full.index, "trial {trial}");
            }
        }
        assert!(skipped > 300, "the bound skipped only {skipped} frames");
    }

    #[test]
    fn bad_input_names_the_argument() {
        let method = ErrorMethod::Icp(IcpOptions::default());
        assert_eq!(
            min_error(&[], 0, 28, &ring(1.0), &method)
                .unwrap_err()
                .argument(),
            "training_finals"
        );
        assert_eq!(
            min_error(&ring(1.0), 1, 28, &ring(1.0)[..27], &method)
                .unwrap_err()
                .argument(),
            "final"
        );
        let bad = ErrorMethod::Labelled(vec![vec![0; 28]]);
        assert_eq!(
            min_error(&ring(1.0), 1, 28, &ring(1.0), &bad)
                .unwrap_err()
                .argument(),
            "permutations"
        );
    }
}
