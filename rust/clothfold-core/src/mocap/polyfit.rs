//! Least-squares polynomials through a Vandermonde matrix, solved by QR.

use nalgebra::{DMatrix, DVector};

/// Coefficients `c₀ … c_d` (lowest degree first) of the degree-`degree` polynomial minimising
/// `Σ (p(xᵢ) − yᵢ)²`, or `None` when the Vandermonde matrix is rank deficient (fewer distinct
/// abscissae than coefficients). Callers scale `x` to about `[-1, 1]` for conditioning.
pub fn polyfit(x: &[f64], y: &[f64], degree: usize) -> Option<Vec<f64>> {
    let n = x.len();
    let m = degree + 1;
    if n < m || y.len() != n {
        return None;
    }
    let v = DMatrix::from_fn(n, m, |i, j| x[i].powi(j as i32));
    let qr = v.qr();
    let r = qr.r();
    let scale = (0..m).fold(0.0f64, |a, i| a.max(r[(i, i)].abs()));
    if (0..m).any(|i| r[(i, i)].abs() <= 1e-12 * scale.max(1e-300)) {
        return None;
    }
    let qty = qr.q().transpose() * DVector::from_column_slice(y);
    let c = r.solve_upper_triangular(&qty)?;
    Some(c.iter().copied().collect())
}

/// Value of the polynomial `c` at `x` (Horner).
pub fn polyval(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |a, &ci| a * x + ci)
}

/// Value of the derivative of the polynomial `c` at `x`.
pub fn polyder(c: &[f64], x: f64) -> f64 {
    c.iter()
        .enumerate()
        .skip(1)
        .rev()
        .fold(0.0, |a, (i, &ci)| a * x + i as f64 * ci)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_an_exact_cubic_and_its_derivative() {
        let c = [0.5, -1.0, 2.0, 0.25];
        let x: Vec<f64> = (0..9).map(|i| -1.0 + 0.25 * i as f64).collect();
        let y: Vec<f64> = x.iter().map(|&x| polyval(&c, x)).collect();
        let fit = polyfit(&x, &y, 3).unwrap();
        for (a, b) in fit.iter().zip(c) {
            assert!((a - b).abs() < 1e-12);
        }
        let h = 1e-6;
        let num = (polyval(&c, 0.3 + h) - polyval(&c, 0.3 - h)) / (2.0 * h);
        assert!((polyder(&c, 0.3) - num).abs() < 1e-8);
    }

    #[test]
    fn too_few_distinct_points_fail() {
        assert!(polyfit(&[0.0, 1.0, 2.0], &[0.0, 1.0, 4.0], 3).is_none());
        assert!(polyfit(&[0.0, 0.0, 1.0, 1.0], &[0.0, 0.0, 1.0, 1.0], 3).is_none());
    }
}
