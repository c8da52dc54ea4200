//! Markers: points on the mesh by barycentric coordinates of a triangle.

use nalgebra::Vector3;

use crate::error::{Error, Result};

/// A point fixed on the sheet: `Σ_k weights[k] · x[triangle vertex k]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Marker {
    /// Index of the triangle it lies on.
    pub triangle: usize,
    /// Barycentric coordinates, each in [0, 1], summing to 1.
    pub weights: [f64; 3],
}

/// Checks every marker against `triangles` triangles.
pub fn validate(markers: &[Marker], triangles: usize) -> Result<()> {
    for (k, m) in markers.iter().enumerate() {
        if m.triangle >= triangles {
            return Err(Error::invalid(
                "markers",
                format!(
                    "marker {k} is on triangle {}, but there are {triangles}",
                    m.triangle
                ),
            ));
        }
        let ok = m
            .weights
            .iter()
            .all(|w| w.is_finite() && (-1e-9..=1.0 + 1e-9).contains(w))
            && (m.weights.iter().sum::<f64>() - 1.0).abs() <= 1e-9;
        if !ok {
            return Err(Error::invalid(
                "markers",
                format!(
                    "marker {k} has barycentric coordinates {:?}: each must be in [0, 1] and they must sum to 1",
                    m.weights
                ),
            ));
        }
    }
    Ok(())
}

/// Appends the markers' positions for particle positions `x` to `out` (3 values each).
pub fn write_markers(
    markers: &[Marker],
    triangles: &[[usize; 3]],
    x: &[Vector3<f64>],
    out: &mut Vec<f64>,
) {
    for m in markers {
        let t = triangles[m.triangle];
        let p = x[t[0]] * m.weights[0] + x[t[1]] * m.weights[1] + x[t[2]] * m.weights[2];
        out.extend_from_slice(&[p.x, p.y, p.z]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markers_interpolate_and_are_checked() {
        let x = vec![
            Vector3::zeros(),
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.0, 1.0, 0.0),
        ];
        let m = [Marker {
            triangle: 0,
            weights: [0.5, 0.25, 0.25],
        }];
        let mut out = Vec::new();
        write_markers(&m, &[[0, 1, 2]], &x, &mut out);
        assert_eq!(out, vec![0.25, 0.25, 0.0]);
        assert!(validate(&m, 1).is_ok());
        assert!(validate(&m, 0).is_err());
        assert!(validate(
            &[Marker {
                triangle: 0,
                weights: [1.5, -0.5, 0.0]
            }],
            1
        )
        .is_err());
    }
}
