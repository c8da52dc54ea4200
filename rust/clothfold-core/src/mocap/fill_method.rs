//! How each labelled sample of a cleaned recording came to be.

use crate::error::{Error, Result};

/// The origin of one sample `(frame, marker)` of a cleaned recording, stored as a `u8`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum FillMethod {
    /// Measured by the capture system.
    Observed = 0,
    /// Rebuilt from the other markers of its towel edge in the same frame (the paper's method).
    Edge = 1,
    /// Interpolated in time by a least-squares polynomial across the gap.
    Spline = 2,
    /// Predicted from the other markers through principal components.
    Pca = 3,
    /// Nothing could fill it; the sample is NaN.
    Missing = 4,
}

impl FillMethod {
    /// The method's name as the Python API spells it.
    pub fn name(self) -> &'static str {
        match self {
            FillMethod::Observed => "observed",
            FillMethod::Edge => "edge",
            FillMethod::Spline => "spline",
            FillMethod::Pca => "pca",
            FillMethod::Missing => "missing",
        }
    }

    /// Parses a fill method's name (`"edge"`, `"spline"` or `"pca"`).
    ///
    /// # Errors
    /// Any other name.
    pub fn parse_fill(name: &str) -> Result<Self> {
        match name {
            "edge" => Ok(FillMethod::Edge),
            "spline" => Ok(FillMethod::Spline),
            "pca" => Ok(FillMethod::Pca),
            other => Err(Error::invalid(
                "methods",
                format!("unknown fill method {other:?}: use 'edge', 'spline' or 'pca'"),
            )),
        }
    }
}

/// Per-sample methods `(T, K)` for labelled points `(T, K, 3)`: observed where finite,
/// missing elsewhere.
pub fn initial_methods(points: &[f64]) -> Vec<u8> {
    points
        .chunks_exact(3)
        .map(|p| {
            if p.iter().all(|v| v.is_finite()) {
                FillMethod::Observed as u8
            } else {
                FillMethod::Missing as u8
            }
        })
        .collect()
}

/// The runs `(start, length)` of consecutive missing samples of marker `m` in a `(T, K)` mask
/// (`true` = present).
pub fn gaps(present: &[bool], frames: usize, k: usize, m: usize) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut t = 0;
    while t < frames {
        if present[t * k + m] {
            t += 1;
            continue;
        }
        let s = t;
        while t < frames && !present[t * k + m] {
            t += 1;
        }
        out.push((s, t - s));
    }
    out
}

/// `(T, K)` mask of the samples whose three coordinates are finite.
pub fn present_mask(points: &[f64]) -> Vec<bool> {
    points
        .chunks_exact(3)
        .map(|p| p.iter().all(|v| v.is_finite()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gap_runs() {
        let present = [true, false, false, true, false];
        assert_eq!(gaps(&present, 5, 1, 0), vec![(1, 2), (4, 1)]);
        assert!(FillMethod::parse_fill("linear").is_err());
    }
}
