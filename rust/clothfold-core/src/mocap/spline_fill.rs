//! Temporal gap filling: a least-squares polynomial in time across each gap.
//!
//! Like Vicon's spline fill and Qualisys' polynomial fill, each gap of one marker is bridged by
//! a cubic (or quintic) fitted to up to `context` observed frames on each side of it; the
//! polynomial is one piece spanning the gap and its context. Works on any capture.

use super::fill_method::{gaps, present_mask, FillMethod};
use super::polyfit::{polyfit, polyval};
use crate::error::{Error, Result};

/// Options of [`fill_spline`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplineOptions {
    /// Polynomial degree: 3 (cubic) or 5 (quintic). With fewer context frames than
    /// `degree + 1`, the degree drops to what they determine (down to 1, linear).
    pub degree: usize,
    /// Frames used on each side of a gap.
    pub context: usize,
    /// Longest gap (frames) that is filled; longer ones stay missing.
    pub max_gap: usize,
}

impl Default for SplineOptions {
    fn default() -> Self {
        SplineOptions {
            degree: 3,
            context: 4,
            max_gap: 120,
        }
    }
}

/// Checks `times (T,)`: at least two frames, finite, strictly increasing.
pub fn check_times(times: &[f64]) -> Result<()> {
    if times.len() < 2 {
        return Err(Error::invalid(
            "times",
            format!("needs at least 2 frames, got {}", times.len()),
        ));
    }
    crate::validate::finite("times", times)?;
    if let Some(i) = times.windows(2).position(|w| w[1] <= w[0]) {
        return Err(Error::invalid(
            "times",
            format!(
                "must be strictly increasing: times[{}] = {} follows {}",
                i + 1,
                times[i + 1],
                times[i]
            ),
        ));
    }
    Ok(())
}

/// Fills, in place, every gap of at most `max_gap` frames that has observed frames on both
/// sides, in labelled points `(T, K, 3)`; marks the samples [`FillMethod::Spline`].
/// Returns the number of samples filled.
///
/// # Errors
/// Invalid `times`, mismatched lengths, a degree other than 3 or 5, `context = 0`.
pub fn fill_spline(
    times: &[f64],
    points: &mut [f64],
    methods: &mut [u8],
    k: usize,
    options: &SplineOptions,
) -> Result<usize> {
    check_times(times)?;
    let frames = times.len();
    check_labelled(points, methods, frames, k)?;
    if options.degree != 3 && options.degree != 5 {
        return Err(Error::invalid(
            "degree",
            format!("must be 3 or 5, got {}", options.degree),
        ));
    }
    if options.context == 0 {
        return Err(Error::invalid("context", "must be >= 1"));
    }
    let present = present_mask(points);
    let mut filled = 0;
    for m in 0..k {
        for (s, len) in gaps(&present, frames, k, m) {
            if len > options.max_gap || s == 0 || s + len == frames {
                continue;
            }
            let before: Vec<usize> = (s.saturating_sub(options.context)..s)
                .rev()
                .take_while(|&t| present[t * k + m])
                .collect();
            let after: Vec<usize> = (s + len..(s + len + options.context).min(frames))
                .take_while(|&t| present[t * k + m])
                .collect();
            let window: Vec<usize> = before.into_iter().rev().chain(after).collect();
            let degree = options.degree.min(window.len() - 1);
            let (t0, t1) = (times[window[0]], times[window[window.len() - 1]]);
            let (mid, half) = (0.5 * (t0 + t1), 0.5 * (t1 - t0));
            let tau: Vec<f64> = window.iter().map(|&t| (times[t] - mid) / half).collect();
            let mut coeffs = Vec::with_capacity(3);
            for c in 0..3 {
                let y: Vec<f64> = window
                    .iter()
                    .map(|&t| points[(t * k + m) * 3 + c])
                    .collect();
                match polyfit(&tau, &y, degree) {
                    Some(fit) => coeffs.push(fit),
                    None => break,
                }
            }
            if coeffs.len() < 3 {
                continue;
            }
            for t in s..s + len {
                let x = (times[t] - mid) / half;
                for (c, fit) in coeffs.iter().enumerate() {
                    points[(t * k + m) * 3 + c] = polyval(fit, x);
                }
                methods[t * k + m] = FillMethod::Spline as u8;
                filled += 1;
            }
        }
    }
    Ok(filled)
}

/// Checks labelled points `(T, K, 3)` and methods `(T, K)`, and that no marker is NaN in every
/// frame (nothing could ever fill it).
pub fn check_labelled(points: &[f64], methods: &[u8], frames: usize, k: usize) -> Result<()> {
    if k == 0 || points.len() != frames * k * 3 {
        return Err(Error::shape(
            "points",
            format!("({frames}, K, 3) with K >= 1"),
            format!("{} values", points.len()),
        ));
    }
    if methods.len() != frames * k {
        return Err(Error::shape(
            "methods",
            format!("({frames}, {k})"),
            format!("{} values", methods.len()),
        ));
    }
    if let Some(i) = points.iter().position(|v| v.is_infinite()) {
        return Err(Error::NonFinite {
            argument: "points".into(),
            index: i,
        });
    }
    let present = present_mask(points);
    if let Some(m) = (0..k).find(|&m| (0..frames).all(|t| !present[t * k + m])) {
        return Err(Error::invalid(
            "points",
            format!("marker {m} has no finite sample in any frame"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cubic_motion_is_filled_exactly() {
        let times: Vec<f64> = (0..40).map(|i| i as f64 / 120.0).collect();
        let f = |t: f64| [1.0 + 2.0 * t - 3.0 * t * t + t * t * t, 0.5 * t, -t * t];
        let mut pts: Vec<f64> = times.iter().flat_map(|&t| f(t)).collect();
        for t in 10..25 {
            pts[3 * t..3 * t + 3].fill(f64::NAN);
        }
        let mut methods = super::super::fill_method::initial_methods(&pts);
        let n = fill_spline(&times, &mut pts, &mut methods, 1, &SplineOptions::default()).unwrap();
        assert_eq!(n, 15);
        for t in 10..25 {
            for c in 0..3 {
                assert!((pts[3 * t + c] - f(times[t])[c]).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn long_gaps_and_edge_gaps_stay_missing() {
        let times: Vec<f64> = (0..20).map(|i| i as f64).collect();
        let mut pts: Vec<f64> = times.iter().flat_map(|&t| [t, 0.0, 0.0]).collect();
        for t in (0..2).chain(5..15) {
            pts[3 * t..3 * t + 3].fill(f64::NAN);
        }
        let mut methods = super::super::fill_method::initial_methods(&pts);
        let opts = SplineOptions {
            max_gap: 5,
            ..SplineOptions::default()
        };
        assert_eq!(
            fill_spline(&times, &mut pts, &mut methods, 1, &opts).unwrap(),
            0
        );
    }

    #[test]
    fn bad_times_are_named() {
        let mut pts = vec![0.0; 9];
        let mut methods = vec![0u8; 3];
        let o = SplineOptions::default();
        for times in [
            vec![0.0, 1.0, 1.0],
            vec![0.0, 2.0, 1.0],
            vec![0.0, f64::NAN, 1.0],
        ] {
            let e = fill_spline(&times, &mut pts, &mut methods, 1, &o).unwrap_err();
            assert_eq!(e.argument(), "times");
        }
        let mut nan = vec![f64::NAN; 9];
        let e = fill_spline(&[0.0, 1.0, 2.0], &mut nan, &mut methods, 1, &o).unwrap_err();
        assert!(e.to_string().contains("marker 0"));
    }
}
