//! Starting poses for ICP restarts and the relabelings that map a marker ring onto itself.

use nalgebra::{Matrix3, Point3, SymmetricEigen, Vector3};

use super::rigid::Rigid;

/// Relative eigenvalue gap below which two principal axes count as interchangeable.
const AXIS_GAP: f64 = 0.15;

/// A cloud's centroid and principal axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrincipalFrame {
    /// Mean of the points.
    pub centroid: Vector3<f64>,
    /// Principal axes as columns, by decreasing variance.
    pub axes: Matrix3<f64>,
    /// The variances along those axes.
    pub variances: Vector3<f64>,
}

impl PrincipalFrame {
    /// The principal frame of a non-empty cloud.
    pub fn of(points: &[Point3<f64>]) -> Self {
        let n = points.len() as f64;
        let centroid = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
        let cov = points.iter().fold(Matrix3::zeros(), |a, p| {
            let d = p.coords - centroid;
            a + d * d.transpose()
        }) / n;
        let eig = SymmetricEigen::new(cov);
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        PrincipalFrame {
            centroid,
            axes: Matrix3::from_columns(&order.map(|i| eig.eigenvectors.column(i).into_owned())),
            variances: Vector3::new(
                eig.eigenvalues[order[0]],
                eig.eigenvalues[order[1]],
                eig.eigenvalues[order[2]],
            ),
        }
    }
}

/// True when two of the three principal variances are too close to tell their axes apart.
fn ambiguous(values: &Vector3<f64>) -> bool {
    let gap = |a: f64, b: f64| (a - b) / a.max(f64::MIN_POSITIVE);
    gap(values[0], values[1]) < AXIS_GAP || gap(values[1], values[2]) < AXIS_GAP
}

/// The 48 signed permutation matrices, those that keep the axis order first.
static SIGNED_PERMUTATIONS: std::sync::LazyLock<Vec<Matrix3<f64>>> =
    std::sync::LazyLock::new(|| {
        const PERMS: [[usize; 3]; 6] = [
            [0, 1, 2],
            [1, 0, 2],
            [0, 2, 1],
            [2, 1, 0],
            [1, 2, 0],
            [2, 0, 1],
        ];
        let mut out = Vec::with_capacity(48);
        for perm in PERMS {
            for signs in 0..8u32 {
                let mut m = Matrix3::zeros();
                for (row, &col) in perm.iter().enumerate() {
                    m[(row, col)] = if signs & (1 << row) != 0 { -1.0 } else { 1.0 };
                }
                out.push(m);
            }
        }
        out
    });

/// Starting poses for ICP of `source` onto `target`: first the centroid alignment with no
/// rotation, then the rotations that map the source's principal axes onto the target's (up to
/// sign: 4 proper rotations; and, with `all_orders` or when two principal variances of either
/// cloud are within 15 %, also with the axes reordered: 24 in all).
pub fn principal_axes_starts(
    source: &[Point3<f64>],
    target: &[Point3<f64>],
    all_orders: bool,
) -> Vec<Rigid> {
    let mut starts = Vec::new();
    starts_between(
        &PrincipalFrame::of(source),
        &PrincipalFrame::of(target),
        all_orders,
        &mut starts,
    );
    starts
}

/// [`principal_axes_starts`] from precomputed frames, appended to `starts`.
pub fn starts_between(
    source: &PrincipalFrame,
    target: &PrincipalFrame,
    all_orders: bool,
    starts: &mut Vec<Rigid>,
) {
    let (cs, es) = (source.centroid, source.axes);
    let (ct, et) = (target.centroid, target.axes);
    let all_orders = all_orders || ambiguous(&source.variances) || ambiguous(&target.variances);
    starts.push(Rigid {
        rotation: Matrix3::identity(),
        translation: ct - cs,
    });
    for (i, m) in SIGNED_PERMUTATIONS.iter().enumerate() {
        if !all_orders && i >= 8 {
            break;
        }
        let rotation = et * m * es.transpose();
        if rotation.determinant() > 0.0 {
            starts.push(Rigid {
                rotation,
                translation: ct - rotation * cs,
            });
        }
    }
}

/// `n` rotations spread near-uniformly over SO(3), deterministic (super-Fibonacci spirals,
/// Alexa 2022).
pub fn so3_grid(n: usize) -> Vec<Matrix3<f64>> {
    let phi = std::f64::consts::SQRT_2;
    let psi = 1.533_751_168_755_204_3_f64; // root of ψ⁴ = ψ + 4
    (0..n)
        .map(|i| {
            let s = (i as f64 + 0.5) / n as f64;
            let r = s.sqrt();
            let big_r = (1.0 - s).sqrt();
            let alpha = 2.0 * std::f64::consts::PI * i as f64 / phi;
            let beta = 2.0 * std::f64::consts::PI * i as f64 / psi;
            let q = nalgebra::Quaternion::new(
                big_r * beta.cos(),
                r * alpha.sin(),
                r * alpha.cos(),
                big_r * beta.sin(),
            );
            *nalgebra::UnitQuaternion::from_quaternion(q)
                .to_rotation_matrix()
                .matrix()
        })
        .collect()
}

/// The relabelings of a closed ring of `n` markers that map it onto itself as a polygon with the
/// given corner indices: cyclic shifts and reversals that send corners to corners and keep the
/// number of markers along each edge. A rectangle (unequal sides) has 4, a square 8.
///
/// Each returned permutation `p` relabels marker `i` as `p[i]`; the identity comes first.
pub fn ring_permutations(n: usize, corners: &[usize]) -> Vec<Vec<usize>> {
    let mut sorted: Vec<usize> = corners.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    let is_corner = |i: usize| sorted.binary_search(&i).is_ok();
    let mut out = Vec::new();
    for reverse in [false, true] {
        for shift in 0..n {
            let p: Vec<usize> = (0..n)
                .map(|i| {
                    if reverse {
                        (shift + n - i) % n
                    } else {
                        (i + shift) % n
                    }
                })
                .collect();
            if (0..n).all(|i| is_corner(i) == is_corner(p[i])) {
                out.push(p);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangle_and_square_rings() {
        // 28 markers, sides of 9 and 5 segments: corners at 0, 9, 14, 23.
        assert_eq!(ring_permutations(28, &[0, 9, 14, 23]).len(), 4);
        // 28 markers, all sides 7 segments.
        assert_eq!(ring_permutations(28, &[0, 7, 14, 21]).len(), 8);
        assert_eq!(
            ring_permutations(28, &[0, 9, 14, 23])[0],
            (0..28).collect::<Vec<_>>()
        );
    }

    #[test]
    fn grid_rotations_are_proper() {
        for r in so3_grid(50) {
            assert!((r.determinant() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn starts_count() {
        let rect: Vec<Point3<f64>> = (0..20)
            .map(|i| Point3::new((i % 5) as f64 * 0.3, (i / 5) as f64 * 0.1, 0.0))
            .collect();
        assert_eq!(principal_axes_starts(&rect, &rect, false).len(), 5);
        assert_eq!(principal_axes_starts(&rect, &rect, true).len(), 25);
    }
}
