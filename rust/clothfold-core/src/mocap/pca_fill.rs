//! Gap filling from the other markers through principal components (after Gløersen &
//! Federolf 2016, "Predicting missing marker trajectories in human motion data using marker
//! intercorrelations").
//!
//! For each gap of a marker: the complete frames in a window around it form a data matrix;
//! each marker's columns are weighted by how close it stays to the gap's marker (a Gaussian of
//! the mean distance), so nearby markers dominate the components; the principal components
//! that carry `variance` of the weighted variance are kept; in every gap frame, the component
//! scores are fitted by least squares to the observed coordinates and the gap's marker is read
//! off the reconstruction.

use nalgebra::{DMatrix, DVector, SymmetricEigen};

use super::fill_method::{gaps, present_mask, FillMethod};
use super::spline_fill::check_labelled;
use crate::error::{Error, Result};

/// Options of [`fill_pca`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PcaOptions {
    /// Fraction of the weighted variance the kept components carry, in `(0, 1]`.
    pub variance: f64,
    /// Longest gap (frames) that is filled; longer ones stay missing.
    pub max_gap: usize,
    /// Frames searched on each side of a gap for complete frames.
    pub window: usize,
    /// Fewest complete frames a fill needs.
    pub min_complete: usize,
}

impl Default for PcaOptions {
    fn default() -> Self {
        PcaOptions {
            variance: 0.9999,
            max_gap: 120,
            window: 240,
            min_complete: 20,
        }
    }
}

/// Fills, in place, gaps of at most `max_gap` frames in labelled points `(T, K, 3)` with
/// `K ≥ 2`, marking them [`FillMethod::Pca`]; returns the number of samples filled. Gaps whose
/// window lacks `min_complete` complete frames stay missing.
///
/// # Errors
/// Mismatched lengths, a marker with no sample at all, `variance` outside `(0, 1]`,
/// `min_complete < 2`.
pub fn fill_pca(
    points: &mut [f64],
    methods: &mut [u8],
    frames: usize,
    k: usize,
    options: &PcaOptions,
) -> Result<usize> {
    check_labelled(points, methods, frames, k)?;
    if !(options.variance > 0.0 && options.variance <= 1.0) {
        return Err(Error::invalid(
            "variance",
            format!("must be in (0, 1], got {}", options.variance),
        ));
    }
    if options.min_complete < 2 {
        return Err(Error::invalid("min_complete", "must be >= 2"));
    }
    if k < 2 {
        return Err(Error::invalid(
            "points",
            "PCA filling needs at least 2 markers",
        ));
    }
    let present = present_mask(points);
    let complete: Vec<bool> = (0..frames)
        .map(|t| (0..k).all(|m| present[t * k + m]))
        .collect();
    let source = points.to_vec();
    let mut filled = 0;
    for m in 0..k {
        for (s, len) in gaps(&present, frames, k, m) {
            if len > options.max_gap {
                continue;
            }
            let lo = s.saturating_sub(options.window.max(len));
            let hi = (s + len + options.window.max(len)).min(frames);
            let rows: Vec<usize> = (lo..hi).filter(|&t| complete[t]).collect();
            if rows.len() < options.min_complete {
                continue;
            }
            if let Some(rebuilt) = fill_gap(&source, &present, k, m, s, len, &rows, options) {
                for (i, p) in rebuilt.iter().enumerate() {
                    let t = s + i;
                    if let Some(p) = p {
                        points[(t * k + m) * 3..(t * k + m) * 3 + 3].copy_from_slice(p);
                        methods[t * k + m] = FillMethod::Pca as u8;
                        filled += 1;
                    }
                }
            }
        }
    }
    Ok(filled)
}

/// Rebuilds marker `m` in frames `s..s+len` from the complete frames `rows`.
#[allow(clippy::too_many_arguments)]
fn fill_gap(
    points: &[f64],
    present: &[bool],
    k: usize,
    m: usize,
    s: usize,
    len: usize,
    rows: &[usize],
    options: &PcaOptions,
) -> Option<Vec<Option<[f64; 3]>>> {
    let d = 3 * k;
    let n = rows.len();
    let at = |t: usize, j: usize| points[t * d + j];
    let mut mean = vec![0.0; d];
    for &t in rows {
        for (j, mj) in mean.iter_mut().enumerate() {
            *mj += at(t, j);
        }
    }
    mean.iter_mut().for_each(|v| *v /= n as f64);
    // Marker weights: Gaussian of the mean distance to marker m, scaled by the mean of those
    // distances, so the weight halves at about 1.18 times the typical spacing.
    let dist: Vec<f64> = (0..k)
        .map(|j| {
            rows.iter()
                .map(|&t| {
                    (0..3)
                        .map(|c| (at(t, 3 * j + c) - at(t, 3 * m + c)).powi(2))
                        .sum::<f64>()
                        .sqrt()
                })
                .sum::<f64>()
                / n as f64
        })
        .collect();
    let scale = dist.iter().sum::<f64>() / (k - 1) as f64;
    if scale <= 0.0 || !scale.is_finite() {
        return None;
    }
    let weight: Vec<f64> = dist
        .iter()
        .map(|&dj| (-0.5 * (dj / scale).powi(2)).exp().max(1e-3))
        .collect();
    let w = |j: usize| weight[j / 3];
    let mut cov = DMatrix::<f64>::zeros(d, d);
    let mut z = DVector::<f64>::zeros(d);
    for &t in rows {
        for j in 0..d {
            z[j] = (at(t, j) - mean[j]) * w(j);
        }
        cov.ger(1.0, &z, &z, 1.0);
    }
    let eig = SymmetricEigen::new(cov);
    let mut order: Vec<usize> = (0..d).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let total: f64 = eig.eigenvalues.iter().map(|v| v.max(0.0)).sum();
    if total <= 0.0 {
        return None;
    }
    let mut q = 0;
    let mut acc = 0.0;
    while q < d && acc < options.variance * total {
        acc += eig.eigenvalues[order[q]].max(0.0);
        q += 1;
    }
    q = q.max(1).min(n - 1);
    let basis = DMatrix::from_fn(d, q, |j, c| eig.eigenvectors[(j, order[c])]);
    let mut out = Vec::with_capacity(len);
    for t in s..s + len {
        let observed: Vec<usize> = (0..d).filter(|&j| present[t * k + j / 3]).collect();
        let qt = q.min(observed.len().saturating_sub(1)).max(1);
        if observed.len() < 3 {
            out.push(None);
            continue;
        }
        let a = DMatrix::from_fn(observed.len(), qt, |i, c| basis[(observed[i], c)]);
        let b = DVector::from_fn(observed.len(), |i, _| {
            let j = observed[i];
            (at(t, j) - mean[j]) * w(j)
        });
        let scores = a.svd(true, true).solve(&b, 1e-12).ok()?;
        let mut p = [0.0; 3];
        for (c, pc) in p.iter_mut().enumerate() {
            let j = 3 * m + c;
            let zj: f64 = (0..qt).map(|i| basis[(j, i)] * scores[i]).sum();
            *pc = mean[j] + zj / w(j);
        }
        out.push(p.iter().all(|v| v.is_finite()).then_some(p));
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rigid_body_marker_is_recovered() {
        // Four markers of a rigid body translating and rotating about z: the missing marker is
        // a linear function of the others' coordinates, so PCA recovers it almost exactly.
        let body = [
            [0.0, 0.0, 0.0],
            [0.3, 0.0, 0.0],
            [0.0, 0.2, 0.0],
            [0.1, 0.1, 0.25],
        ];
        let frames = 300;
        let k = body.len();
        let mut pts = Vec::with_capacity(frames * k * 3);
        for t in 0..frames {
            let a = 0.3 * (t as f64 * 0.02).sin();
            let (c, s) = (a.cos(), a.sin());
            let shift = [0.002 * t as f64, 0.1 * (t as f64 * 0.05).cos(), 1.0];
            for b in &body {
                pts.extend_from_slice(&[
                    c * b[0] - s * b[1] + shift[0],
                    s * b[0] + c * b[1] + shift[1],
                    b[2] + shift[2],
                ]);
            }
        }
        let truth = pts.clone();
        for t in 100..160 {
            let o = (t * k + 3) * 3;
            pts[o..o + 3].fill(f64::NAN);
        }
        let mut methods = super::super::fill_method::initial_methods(&pts);
        let n = fill_pca(&mut pts, &mut methods, frames, k, &PcaOptions::default()).unwrap();
        assert_eq!(n, 60);
        let worst = (100..160)
            .map(|t| {
                let o = (t * k + 3) * 3;
                (0..3)
                    .map(|c| (pts[o + c] - truth[o + c]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(0.0, f64::max);
        assert!(worst < 2e-3, "worst error {worst}");
    }

    #[test]
    fn bad_variance_is_named() {
        let mut pts = vec![0.0; 12];
        let mut methods = vec![0u8; 4];
        let o = PcaOptions {
            variance: 0.0,
            ..PcaOptions::default()
        };
        assert_eq!(
            fill_pca(&mut pts, &mut methods, 2, 2, &o)
                .unwrap_err()
                .argument(),
            "variance"
        );
    }
}
