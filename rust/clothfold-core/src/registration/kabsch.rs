//! Best rigid transform between labelled correspondences (Kabsch / Umeyama without scale).

use nalgebra::{Matrix3, Point3, Vector3};

use super::rigid::Rigid;
use crate::error::{Error, Result};

/// Spread below which a cloud counts as coincident (all points at one place), in metres².
const COINCIDENT_SPREAD: f64 = 1e-18;

/// The proper rigid transform minimising `Σ wᵢ ‖R sᵢ + t − tᵢ‖²` over the labelled pairs
/// `(source[i], target[i])`.
///
/// The reflection case is handled: when the optimal orthogonal matrix would be a reflection, the
/// singular vector of the smallest singular value is flipped, giving the best proper rotation.
/// For collinear clouds the rotation about the common line is not determined by the data; one
/// of the minimisers is returned.
///
/// # Errors
/// Fewer than 3 pairs, mismatched lengths, non-finite values, negative or all-zero weights,
/// or a cloud whose (weighted) points all coincide.
///
/// # Example
/// ```
/// use clothfold_core::registration::kabsch;
/// use nalgebra::Point3;
/// let src = [Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0)];
/// let dst: Vec<_> = src.iter().map(|p| Point3::new(p.x + 1.0, p.y, p.z)).collect();
/// let t = kabsch(&src, &dst, None).unwrap();
/// assert!((t.translation.x - 1.0).abs() < 1e-12);
/// ```
pub fn kabsch(
    source: &[Point3<f64>],
    target: &[Point3<f64>],
    weights: Option<&[f64]>,
) -> Result<Rigid> {
    if source.len() < 3 {
        return Err(Error::invalid(
            "source",
            format!("needs at least 3 points, got {}", source.len()),
        ));
    }
    if target.len() != source.len() {
        return Err(Error::shape(
            "target",
            format!("({}, 3) like source", source.len()),
            format!("({}, 3)", target.len()),
        ));
    }
    for (name, cloud) in [("source", source), ("target", target)] {
        if let Some(i) = cloud
            .iter()
            .position(|p| !p.coords.iter().all(|v| v.is_finite()))
        {
            return Err(Error::NonFinite {
                argument: name.to_owned(),
                index: 3 * i,
            });
        }
    }
    if let Some(w) = weights {
        if w.len() != source.len() {
            return Err(Error::shape(
                "weights",
                format!("({},)", source.len()),
                format!("({},)", w.len()),
            ));
        }
        if let Some(i) = w.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                argument: "weights".into(),
                index: i,
            });
        }
        if w.iter().any(|&v| v < 0.0) {
            return Err(Error::invalid("weights", "must be non-negative"));
        }
        if w.iter().sum::<f64>() <= 0.0 {
            return Err(Error::invalid("weights", "must not all be zero"));
        }
    }
    let fit = Moments::accumulate(source.iter().zip(target), weights);
    if fit.source_spread() < COINCIDENT_SPREAD {
        return Err(Error::degenerate("source", "all points coincide"));
    }
    if fit.target_spread() < COINCIDENT_SPREAD {
        return Err(Error::degenerate("target", "all points coincide"));
    }
    Ok(fit.solve())
}

/// [`kabsch`] without any checks, for inner loops whose input is already valid.
pub fn kabsch_unchecked<'a, I>(pairs: I) -> Rigid
where
    I: IntoIterator<Item = (&'a Point3<f64>, &'a Point3<f64>)>,
{
    Moments::accumulate(pairs, None).solve()
}

/// First and second moments of a set of weighted correspondences, accumulated in one pass about
/// the first pair (a shifted origin keeps far-from-origin clouds free of cancellation).
pub(crate) struct Moments {
    shift_s: Vector3<f64>,
    shift_t: Vector3<f64>,
    weight: f64,
    sum_s: Vector3<f64>,
    sum_t: Vector3<f64>,
    sum_st: Matrix3<f64>,
    sum_ss: f64,
    sum_tt: f64,
}

impl Moments {
    pub(crate) fn accumulate<'a, I>(pairs: I, weights: Option<&[f64]>) -> Self
    where
        I: IntoIterator<Item = (&'a Point3<f64>, &'a Point3<f64>)>,
    {
        let mut m = Moments {
            shift_s: Vector3::zeros(),
            shift_t: Vector3::zeros(),
            weight: 0.0,
            sum_s: Vector3::zeros(),
            sum_t: Vector3::zeros(),
            sum_st: Matrix3::zeros(),
            sum_ss: 0.0,
            sum_tt: 0.0,
        };
        // Plain scalar sums: this loop runs for every ICP iteration.
        let (mut ss, mut st, mut sst) = ([0.0f64; 3], [0.0f64; 3], [0.0f64; 9]);
        let (mut sss, mut stt, mut sw) = (0.0, 0.0, 0.0);
        for (i, (s, t)) in pairs.into_iter().enumerate() {
            if i == 0 {
                m.shift_s = s.coords;
                m.shift_t = t.coords;
            }
            let a = [s.x - m.shift_s.x, s.y - m.shift_s.y, s.z - m.shift_s.z];
            let b = [t.x - m.shift_t.x, t.y - m.shift_t.y, t.z - m.shift_t.z];
            let w = match weights {
                Some(w) => w[i],
                None => 1.0,
            };
            sw += w;
            for r in 0..3 {
                ss[r] += w * a[r];
                st[r] += w * b[r];
                for c in 0..3 {
                    sst[3 * r + c] += w * b[r] * a[c];
                }
            }
            sss += w * (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
            stt += w * (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
        }
        m.weight = sw;
        m.sum_s = Vector3::from(ss);
        m.sum_t = Vector3::from(st);
        m.sum_st = Matrix3::from_row_slice(&sst);
        m.sum_ss = sss;
        m.sum_tt = stt;
        m
    }

    /// Unweighted moments of the matched pairs `(source[i], target[j])`, for ICP's inner loop:
    /// straight-line sums with no per-pair branching.
    pub(crate) fn from_matches(
        source: &[Point3<f64>],
        target: &[Point3<f64>],
        pairs: &[(usize, usize, f64)],
    ) -> Self {
        let Some(&(i0, j0, _)) = pairs.first() else {
            return Moments::accumulate(std::iter::empty(), None);
        };
        let (o, p) = (source[i0].coords, target[j0].coords);
        let (mut sa, mut sb) = ([0.0f64; 3], [0.0f64; 3]);
        let mut sab = [0.0f64; 9];
        let (mut saa, mut sbb) = (0.0, 0.0);
        for &(i, j, _) in pairs {
            let (s, t) = (&source[i], &target[j]);
            let a = [s.x - o.x, s.y - o.y, s.z - o.z];
            let b = [t.x - p.x, t.y - p.y, t.z - p.z];
            sa[0] += a[0];
            sa[1] += a[1];
            sa[2] += a[2];
            sb[0] += b[0];
            sb[1] += b[1];
            sb[2] += b[2];
            sab[0] += b[0] * a[0];
            sab[1] += b[0] * a[1];
            sab[2] += b[0] * a[2];
            sab[3] += b[1] * a[0];
            sab[4] += b[1] * a[1];
            sab[5] += b[1] * a[2];
            sab[6] += b[2] * a[0];
            sab[7] += b[2] * a[1];
            sab[8] += b[2] * a[2];
            saa += a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
            sbb += b[0] * b[0] + b[1] * b[1] + b[2] * b[2];
        }
        Moments {
            shift_s: o,
            shift_t: p,
            weight: pairs.len() as f64,
            sum_s: Vector3::from(sa),
            sum_t: Vector3::from(sb),
            sum_st: Matrix3::from_row_slice(&sab),
            sum_ss: saa,
            sum_tt: sbb,
        }
    }

    fn source_spread(&self) -> f64 {
        (self.sum_ss - self.sum_s.norm_squared() / self.weight) / self.weight
    }

    fn target_spread(&self) -> f64 {
        (self.sum_tt - self.sum_t.norm_squared() / self.weight) / self.weight
    }

    /// Solves for the optimal proper rotation: by the quaternion (QCP) method, or by SVD of
    /// the cross-covariance where the optimum is nearly degenerate.
    pub(crate) fn solve_fast(&self) -> Rigid {
        let cs = self.sum_s / self.weight;
        let ct = self.sum_t / self.weight;
        let h = self.sum_st - self.weight * ct * cs.transpose();
        let spread = (self.sum_ss - self.weight * cs.norm_squared())
            + (self.sum_tt - self.weight * ct.norm_squared());
        match super::qcp::rotation(&h, spread) {
            Some(rotation) => {
                let (cs, ct) = (cs + self.shift_s, ct + self.shift_t);
                Rigid {
                    rotation,
                    translation: ct - rotation * cs,
                }
            }
            None => self.solve(),
        }
    }

    /// Solves for the optimal proper rotation by SVD of the cross-covariance.
    pub(crate) fn solve(&self) -> Rigid {
        let cs = self.sum_s / self.weight;
        let ct = self.sum_t / self.weight;
        // Cross-covariance Σ w (t − ct)(s − cs)ᵀ, from the shifted sums.
        let h = self.sum_st - self.weight * ct * cs.transpose();
        let (cs, ct) = (cs + self.shift_s, ct + self.shift_t);
        let svd = h.svd(true, true);
        let (u, v_t) = match (svd.u, svd.v_t) {
            (Some(u), Some(v_t)) => (u, v_t),
            _ => return Rigid::identity(),
        };
        let mut d = Matrix3::identity();
        if (u * v_t).determinant() < 0.0 {
            // nalgebra sorts singular values in decreasing order: flip the smallest.
            let smallest = svd
                .singular_values
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(b.1))
                .map_or(2, |(i, _)| i);
            d[(smallest, smallest)] = -1.0;
        }
        let rotation = u * d * v_t;
        Rigid {
            rotation,
            translation: ct - rotation * cs,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn cloud() -> Vec<Point3<f64>> {
        (0..12)
            .map(|i| {
                let a = i as f64 * 0.7;
                Point3::new(a.cos(), (1.3 * a).sin(), 0.2 * a)
            })
            .collect()
    }

    #[test]
    fn recovers_a_rigid_transform() {
        let truth = Rigid {
            rotation: *Rotation3::from_euler_angles(2.9, -1.2, 0.4).matrix(),
            translation: Vector3::new(0.3, -0.1, 2.0),
        };
        let src = cloud();
        let dst: Vec<_> = src.iter().map(|p| truth.apply(p)).collect();
        let fit = kabsch(&src, &dst, None).unwrap();
        assert!((fit.rotation - truth.rotation).norm() < 1e-12);
        assert!((fit.translation - truth.translation).norm() < 1e-12);
    }

    #[test]
    fn reflected_target_still_gives_a_rotation() {
        let src = cloud();
        let dst: Vec<_> = src.iter().map(|p| Point3::new(-p.x, p.y, p.z)).collect();
        let fit = kabsch(&src, &dst, None).unwrap();
        assert!((fit.rotation.determinant() - 1.0).abs() < 1e-12);
        assert!((fit.rotation * fit.rotation.transpose() - Matrix3::identity()).norm() < 1e-12);
    }

    #[test]
    fn zero_weights_ignore_outliers() {
        let src = cloud();
        let mut dst = src.clone();
        dst[3] = Point3::new(100.0, 100.0, 100.0);
        let mut w = vec![1.0; src.len()];
        w[3] = 0.0;
        let fit = kabsch(&src, &dst, Some(&w)).unwrap();
        assert!((fit.rotation - Matrix3::identity()).norm() < 1e-12);
    }

    #[test]
    fn bad_input_is_reported() {
        let src = cloud();
        assert!(matches!(
            kabsch(&src[..2], &src[..2], None),
            Err(Error::InvalidArgument { .. })
        ));
        assert!(matches!(
            kabsch(&src, &src[..5], None),
            Err(Error::Shape { .. })
        ));
        let same = vec![Point3::new(1.0, 2.0, 3.0); 5];
        assert_eq!(
            kabsch(&same, &src[..5], None).unwrap_err().argument(),
            "source"
        );
        let mut nan = src.clone();
        nan[1].y = f64::NAN;
        assert!(matches!(
            kabsch(&src, &nan, None),
            Err(Error::NonFinite { index: 3, .. })
        ));
        assert!(kabsch(&src, &src, Some(&vec![0.0; src.len()])).is_err());
        assert!(kabsch(&src, &src, Some(&vec![-1.0; src.len()])).is_err());
    }
}
