//! Resampling of multichannel trajectories (linear or natural cubic spline) and the paper's
//! fixed-length layout: `n` frames, each `[t, x₁, y₁, z₁, …]`, `t` the time since the start.

use crate::error::{Error, Result};
use crate::mocap::check_times;

/// How values between samples are interpolated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Piecewise linear.
    Linear,
    /// Natural cubic spline (zero second derivative at both ends), C² everywhere.
    Cubic,
}

impl Interpolation {
    /// Parses `"linear"` or `"cubic"`.
    ///
    /// # Errors
    /// Any other name.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "linear" => Ok(Interpolation::Linear),
            "cubic" => Ok(Interpolation::Cubic),
            other => Err(Error::invalid(
                "method",
                format!("must be 'linear' or 'cubic', got {other:?}"),
            )),
        }
    }
}

fn check_values(times: &[f64], values: &[f64], dims: usize) -> Result<()> {
    check_times(times)?;
    if dims == 0 || values.len() != times.len() * dims {
        return Err(Error::shape(
            "values",
            format!("({}, D) with D >= 1", times.len()),
            format!("{} values for D = {dims}", values.len()),
        ));
    }
    crate::validate::finite("values", values)
}

/// Second derivatives of the natural cubic spline through `(times, column)` for every column
/// of `values (T, D)`, by the tridiagonal (Thomas) solve, factored once for all columns.
fn spline_moments(times: &[f64], values: &[f64], dims: usize) -> Vec<f64> {
    let n = times.len();
    let mut m = vec![0.0; n * dims];
    if n < 3 {
        return m;
    }
    let h: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    // Unknowns M₁ … M_{n−2}; row i: h_{i−1} M_{i−1} + 2(h_{i−1} + h_i) M_i + h_i M_{i+1} = r_i.
    let inner = n - 2;
    let mut diag = vec![0.0; inner];
    let mut upper = vec![0.0; inner];
    let mut lower_factor = vec![0.0; inner];
    for i in 0..inner {
        let d = 2.0 * (h[i] + h[i + 1]);
        if i == 0 {
            diag[i] = d;
        } else {
            lower_factor[i] = h[i] / diag[i - 1];
            diag[i] = d - lower_factor[i] * upper[i - 1];
        }
        upper[i] = h[i + 1];
    }
    let mut rhs = vec![0.0; inner];
    for c in 0..dims {
        let y = |i: usize| values[i * dims + c];
        for i in 0..inner {
            let r = 6.0 * ((y(i + 2) - y(i + 1)) / h[i + 1] - (y(i + 1) - y(i)) / h[i]);
            rhs[i] = if i == 0 {
                r
            } else {
                r - lower_factor[i] * rhs[i - 1]
            };
        }
        for i in (0..inner).rev() {
            let next = if i + 1 < inner {
                m[(i + 2) * dims + c]
            } else {
                0.0
            };
            m[(i + 1) * dims + c] = (rhs[i] - upper[i] * next) / diag[i];
        }
    }
    m
}

/// Values `(M, D)` of the trajectory `values (T, D)` sampled at `times (T,)`, interpolated at
/// `new_times (M,)`, which must lie within `[times[0], times[T−1]]`.
///
/// # Errors
/// Fewer than 2 frames, unsorted or repeated or non-finite times, non-finite values (clean a
/// capture before resampling it), `new_times` outside the recorded span.
///
/// # Example
/// ```
/// use clothfold_core::trajectory::{resample_at, Interpolation};
/// let v = resample_at(&[0.0, 1.0, 2.0], &[0.0, 2.0, 4.0], 1, &[0.5, 1.5], Interpolation::Cubic)
///     .unwrap();
/// assert!((v[0] - 1.0).abs() < 1e-12 && (v[1] - 3.0).abs() < 1e-12);
/// ```
pub fn resample_at(
    times: &[f64],
    values: &[f64],
    dims: usize,
    new_times: &[f64],
    method: Interpolation,
) -> Result<Vec<f64>> {
    check_values(times, values, dims)?;
    crate::validate::finite("new_times", new_times)?;
    let (t0, t1) = (times[0], times[times.len() - 1]);
    let tol = 1e-9 * (t1 - t0).abs().max(t0.abs()).max(t1.abs()).max(1e-300);
    if let Some(i) = new_times.iter().position(|&t| t < t0 - tol || t > t1 + tol) {
        return Err(Error::invalid(
            "new_times",
            format!(
                "new_times[{i}] = {} is outside the recorded span [{t0}, {t1}]",
                new_times[i]
            ),
        ));
    }
    let moments = match method {
        Interpolation::Cubic => Some(spline_moments(times, values, dims)),
        Interpolation::Linear => None,
    };
    let mut out = Vec::with_capacity(new_times.len() * dims);
    for &t in new_times {
        let t = t.clamp(t0, t1);
        let i = times.partition_point(|&s| s <= t).clamp(1, times.len() - 1) - 1;
        let h = times[i + 1] - times[i];
        let a = (times[i + 1] - t) / h;
        let b = 1.0 - a;
        for c in 0..dims {
            let (y0, y1) = (values[i * dims + c], values[(i + 1) * dims + c]);
            let mut v = a * y0 + b * y1;
            if let Some(m) = &moments {
                let (m0, m1) = (m[i * dims + c], m[(i + 1) * dims + c]);
                v += ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
            }
            out.push(v);
        }
    }
    Ok(out)
}

/// The trajectory resampled at `rate` (Hz) from its first time: new times
/// `t₀, t₀ + 1/rate, …` up to the last recorded time, and the values `(M, D)`.
///
/// # Errors
/// As [`resample_at`], and a rate that is not finite and positive.
pub fn resample(
    times: &[f64],
    values: &[f64],
    dims: usize,
    rate: f64,
    method: Interpolation,
) -> Result<(Vec<f64>, Vec<f64>)> {
    if !(rate.is_finite() && rate > 0.0) {
        return Err(Error::invalid("rate", format!("must be > 0, got {rate}")));
    }
    check_times(times)?;
    let (t0, t1) = (times[0], times[times.len() - 1]);
    let span = ((t1 - t0) * rate * (1.0 + 1e-12)).floor();
    if !(span.is_finite() && span < crate::validate::MAX_ELEMENTS as f64) {
        return Err(Error::invalid(
            "rate",
            format!("{rate} Hz over {} s asks for too many frames", t1 - t0),
        ));
    }
    let count = span as usize + 1;
    crate::validate::elements("rate", count, dims)?;
    let new_times: Vec<f64> = (0..count).map(|i| t0 + i as f64 / rate).collect();
    let v = resample_at(times, values, dims, &new_times, method)?;
    Ok((new_times, v))
}

/// The paper's fixed-length vector: `n` frames evenly spaced over the motion, frame-major, each
/// `[t, v₁ … v_D]` with `t` the real time since the motion's start (so the last `t` is the
/// duration). Length `n (1 + D)`: 12750 for 28 markers and `n = 150`.
///
/// # Errors
/// As [`resample_at`], and `n < 2`.
pub fn to_fixed(
    times: &[f64],
    values: &[f64],
    dims: usize,
    n: usize,
    method: Interpolation,
) -> Result<Vec<f64>> {
    if n < 2 {
        return Err(Error::invalid("n", format!("must be >= 2, got {n}")));
    }
    crate::validate::elements("n", n, dims + 1)?;
    check_times(times)?;
    let (t0, t1) = (times[0], times[times.len() - 1]);
    let rel: Vec<f64> = (0..n)
        .map(|j| (t1 - t0) * j as f64 / (n - 1) as f64)
        .collect();
    let abs: Vec<f64> = rel.iter().map(|r| t0 + r).collect();
    let v = resample_at(times, values, dims, &abs, method)?;
    let mut out = Vec::with_capacity(n * (dims + 1));
    for j in 0..n {
        out.push(rel[j]);
        out.extend_from_slice(&v[j * dims..(j + 1) * dims]);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cubic_matches_a_natural_spline_identity() {
        // A natural cubic spline reproduces any straight line and, on uneven knots, agrees with
        // the knots themselves.
        let times = [0.0, 0.3, 0.5, 1.2, 2.0];
        let values: Vec<f64> = times.iter().flat_map(|&t| [2.0 * t - 1.0, t * t]).collect();
        let out = resample_at(&times, &values, 2, &times, Interpolation::Cubic).unwrap();
        for (a, b) in out.iter().zip(&values) {
            assert!((a - b).abs() < 1e-12);
        }
        let mid = resample_at(&times, &values, 2, &[0.9], Interpolation::Cubic).unwrap();
        assert!((mid[0] - 0.8).abs() < 1e-12);
    }

    #[test]
    fn sine_is_resampled_accurately() {
        let times: Vec<f64> = (0..121).map(|i| i as f64 / 120.0).collect();
        let values: Vec<f64> = times.iter().map(|&t| (2.0 * t).sin()).collect();
        let (nt, v) = resample(&times, &values, 1, 30.0, Interpolation::Cubic).unwrap();
        assert_eq!(nt.len(), 31);
        for (t, y) in nt.iter().zip(&v) {
            assert!((y - (2.0 * t).sin()).abs() < 1e-6);
        }
    }

    #[test]
    fn fixed_layout_has_time_first() {
        let times = [1.0, 2.0, 3.0];
        let values = [0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 2.0, 2.0, 2.0];
        let f = to_fixed(&times, &values, 3, 5, Interpolation::Linear).unwrap();
        assert_eq!(f.len(), 20);
        assert_eq!(&f[..4], &[0.0, 0.0, 0.0, 0.0]);
        assert_eq!(&f[16..], &[2.0, 2.0, 2.0, 2.0]);
        assert_eq!(&f[8..12], &[1.0, 1.0, 1.0, 1.0]);
    }

    proptest::proptest! {
        #[test]
        fn both_methods_reproduce_straight_lines(
            steps in proptest::collection::vec(0.001f64..0.5, 2..40),
            a in -5.0f64..5.0,
            b in -5.0f64..5.0,
            at in proptest::collection::vec(0.0f64..1.0, 1..20),
        ) {
            let mut times = vec![0.0];
            for s in &steps {
                times.push(times[times.len() - 1] + s);
            }
            let end = times[times.len() - 1];
            let values: Vec<f64> = times.iter().map(|t| a + b * t).collect();
            let new: Vec<f64> = at.iter().map(|f| f * end).collect();
            for m in [Interpolation::Linear, Interpolation::Cubic] {
                let v = resample_at(&times, &values, 1, &new, m).unwrap();
                for (t, y) in new.iter().zip(&v) {
                    proptest::prop_assert!((y - (a + b * t)).abs() < 1e-9 * (1.0 + a.abs() + b.abs() * end));
                }
            }
            let fixed = to_fixed(&times, &values, 1, 150, Interpolation::Cubic).unwrap();
            proptest::prop_assert_eq!(fixed.len(), 300);
            proptest::prop_assert!((fixed[298] - end).abs() < 1e-12 * end.max(1.0));
        }
    }

    #[test]
    fn bad_input_is_named() {
        let v = [0.0, 1.0];
        let e = resample(&[0.0, 1.0], &v, 1, 0.0, Interpolation::Linear).unwrap_err();
        assert_eq!(e.argument(), "rate");
        let e = to_fixed(&[0.0], &[0.0], 1, 150, Interpolation::Linear).unwrap_err();
        assert_eq!(e.argument(), "times");
        let e = to_fixed(&[0.0, 1.0], &[0.0, f64::NAN], 1, 150, Interpolation::Linear).unwrap_err();
        assert_eq!(e.argument(), "values");
        let e = resample_at(&[0.0, 1.0], &v, 1, &[2.0], Interpolation::Linear).unwrap_err();
        assert_eq!(e.argument(), "new_times");
    }
}
