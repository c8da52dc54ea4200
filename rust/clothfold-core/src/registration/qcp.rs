//! The optimal rotation from a cross-covariance by Horn's quaternion method, with the largest
//! eigenvalue found by Newton's method on the characteristic polynomial (Theobald 2005; Liu,
//! Agrafiotis & Theobald 2010, "QCP"). About ten times cheaper than a 3 × 3 SVD, which matters
//! inside ICP; it falls back to the SVD when the top eigenvalue is (nearly) degenerate.

use nalgebra::{Matrix3, Matrix4, Vector4};

/// The proper rotation `R` maximising `tr(R Hᵀ)` for `h = Σ (t − t̄)(s − s̄)ᵀ`, i.e. the rotation
/// that best maps centred sources onto centred targets. `spread` is `Σ|s − s̄|² + Σ|t − t̄|²`,
/// an upper bound of twice the largest eigenvalue. Returns `None` when the optimum is not unique
/// enough for the quaternion's cofactors to be trusted.
pub(crate) fn rotation(h: &Matrix3<f64>, spread: f64) -> Option<Matrix3<f64>> {
    // Horn's S_ab = Σ s_a t_b = h[(b, a)].
    let s = h.transpose();
    let (sxx, sxy, sxz) = (s[(0, 0)], s[(0, 1)], s[(0, 2)]);
    let (syx, syy, syz) = (s[(1, 0)], s[(1, 1)], s[(1, 2)]);
    let (szx, szy, szz) = (s[(2, 0)], s[(2, 1)], s[(2, 2)]);
    let n = Matrix4::new(
        sxx + syy + szz,
        syz - szy,
        szx - sxz,
        sxy - syx,
        syz - szy,
        sxx - syy - szz,
        sxy + syx,
        szx + sxz,
        szx - sxz,
        sxy + syx,
        -sxx + syy - szz,
        syz + szy,
        sxy - syx,
        szx + sxz,
        syz + szy,
        -sxx - syy + szz,
    );
    // Characteristic polynomial λ⁴ + c2 λ² + c1 λ + c0 (N is traceless).
    let c2 = -2.0 * s.norm_squared();
    let c1 = -8.0 * s.determinant();
    let c0 = n.determinant();
    let mut lambda = 0.5 * spread;
    if lambda <= 0.0 {
        return None;
    }
    for _ in 0..50 {
        let l2 = lambda * lambda;
        let f = (l2 + c2) * l2 + c1 * lambda + c0;
        let df = 4.0 * l2 * lambda + 2.0 * c2 * lambda + c1;
        if df == 0.0 {
            break;
        }
        let step = f / df;
        lambda -= step;
        if step.abs() <= 1e-14 * lambda.abs() {
            break;
        }
    }
    let a = n - Matrix4::identity() * lambda;
    // Any non-zero column of adj(A) is the eigenvector; take the largest.
    let mut best = Vector4::zeros();
    let mut best_norm = 0.0;
    for col in 0..4 {
        let mut v = Vector4::zeros();
        for row in 0..4 {
            let minor = minor3(&a, col, row);
            v[row] = if (row + col) % 2 == 0 { minor } else { -minor };
        }
        let norm = v.norm_squared();
        if norm > best_norm {
            best_norm = norm;
            best = v;
        }
    }
    let scale = lambda.abs().max(f64::MIN_POSITIVE);
    let norm = best_norm.sqrt();
    if norm.is_nan() || norm <= 1e-7 * scale.powi(3) {
        return None;
    }
    let q = best / best_norm.sqrt();
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    Some(Matrix3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    ))
}

/// The three indices left when one of 0..4 is removed.
const REST: [[usize; 3]; 4] = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];

/// Determinant of `a` without row `skip_row` and column `skip_col`.
#[inline]
fn minor3(a: &Matrix4<f64>, skip_row: usize, skip_col: usize) -> f64 {
    let (r, c) = (REST[skip_row], REST[skip_col]);
    let m = |i: usize, j: usize| a[(r[i], c[j])];
    m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1))
        - m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0))
        + m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Point3, Rotation3, Vector3};

    fn covariance(src: &[Point3<f64>], dst: &[Point3<f64>]) -> (Matrix3<f64>, f64) {
        let n = src.len() as f64;
        let cs = src.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
        let ct = dst.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
        let mut h = Matrix3::zeros();
        let mut spread = 0.0;
        for (s, t) in src.iter().zip(dst) {
            let (a, b) = (s.coords - cs, t.coords - ct);
            h += b * a.transpose();
            spread += a.norm_squared() + b.norm_squared();
        }
        (h, spread)
    }

    #[test]
    fn agrees_with_the_svd_solution() {
        let mut seed = 9u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for _ in 0..500 {
            let src: Vec<Point3<f64>> = (0..12)
                .map(|_| Point3::new(next(), next(), next()))
                .collect();
            let r = Rotation3::from_euler_angles(6.0 * next(), 6.0 * next(), 6.0 * next());
            let dst: Vec<Point3<f64>> = src
                .iter()
                .map(|p| r * p + Vector3::new(next(), next(), next()) * 0.2)
                .collect();
            let (h, spread) = covariance(&src, &dst);
            let fast = rotation(&h, spread).expect("well conditioned");
            let svd = super::super::kabsch::kabsch(&src, &dst, None)
                .unwrap()
                .rotation;
            assert!((fast - svd).norm() < 1e-9, "{}", (fast - svd).norm());
        }
    }
}
