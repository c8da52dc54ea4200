//! Starting poses for ICP restarts: the centroid alignment, the rotations between two clouds'
//! principal frames, and a near-uniform grid over SO(3).
//!
//! Principal axes are defined up to sign, and up to order where two principal variances are
//! close. The starts map the source's axes onto the target's with every sign (the proper
//! rotations among them) and with every order that the variances leave ambiguous: an axis is
//! only exchanged with one whose variance lies within 15 % of its own in either cloud. A flat
//! near-square towel thus gets 8 rotations (its two in-plane axes exchanged, its normal kept),
//! an elongated one 4, and only a cloud with three close variances all 24.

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

/// Which neighbouring principal axes (first and second, second and third) are too close in
/// variance to tell apart.
fn ambiguous_pairs(values: &Vector3<f64>) -> [bool; 2] {
    let gap = |a: f64, b: f64| (a - b) / a.max(f64::MIN_POSITIVE);
    [
        gap(values[0], values[1]) < AXIS_GAP,
        gap(values[1], values[2]) < AXIS_GAP,
    ]
}

/// The axis orders (indices into [`PERMS`]) that keep every axis among those it cannot be told
/// apart from, given which neighbouring pairs are ambiguous. The identity order comes first and
/// the others follow in [`PERMS`] order, so a smaller set is a subsequence of a larger one.
fn orders(pairs: [bool; 2]) -> &'static [usize] {
    match pairs {
        [false, false] => &[0],
        [true, false] => &[0, 1],
        [false, true] => &[0, 2],
        [true, true] => &[0, 1, 2, 3, 4, 5],
    }
}

/// The six orders of three axes; row `r` of order `p` picks source axis `p[r]`.
const PERMS: [[usize; 3]; 6] = [
    [0, 1, 2],
    [1, 0, 2],
    [0, 2, 1],
    [2, 1, 0],
    [1, 2, 0],
    [2, 0, 1],
];

/// The 48 signed permutation matrices, eight signs per order of [`PERMS`].
static SIGNED_PERMUTATIONS: std::sync::LazyLock<Vec<Matrix3<f64>>> =
    std::sync::LazyLock::new(|| {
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
/// sign: 4 proper rotations per axis order), over the axis orders that the principal variances
/// leave ambiguous (see the module doc), or over all 6 orders (24 rotations) with `all_orders`.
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
    let (a, b) = (
        ambiguous_pairs(&source.variances),
        ambiguous_pairs(&target.variances),
    );
    let orders = orders(if all_orders {
        [true, true]
    } else {
        [a[0] || b[0], a[1] || b[1]]
    });
    starts.push(Rigid {
        rotation: Matrix3::identity(),
        translation: ct - cs,
    });
    for m in orders
        .iter()
        .flat_map(|&o| &SIGNED_PERMUTATIONS[8 * o..8 * o + 8])
    {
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

#[cfg(test)]
mod tests {
    use super::*;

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
        // A flat square: its in-plane axes may be exchanged, its normal may not.
        let square: Vec<Point3<f64>> = (0..16)
            .map(|i| Point3::new((i % 4) as f64 * 0.1, (i / 4) as f64 * 0.1, 0.0))
            .collect();
        assert_eq!(principal_axes_starts(&square, &rect, false).len(), 9);
        // Three equal variances (the corners of a cube): every order.
        let cube: Vec<Point3<f64>> = (0..8)
            .map(|i| Point3::new((i & 1) as f64, ((i >> 1) & 1) as f64, (i >> 2) as f64))
            .collect();
        assert_eq!(principal_axes_starts(&cube, &cube, false).len(), 25);
    }

    #[test]
    fn fewer_orders_give_a_subsequence_of_all_starts() {
        let frame = |scale: f64| PrincipalFrame {
            centroid: Vector3::new(0.1, -0.2, 0.3),
            axes: *nalgebra::Rotation3::from_euler_angles(0.3, scale, 1.0).matrix(),
            variances: Vector3::new(1.0, scale, 0.01),
        };
        for (scale, count) in [(0.5, 5), (0.95, 9)] {
            let mut all = Vec::new();
            starts_between(&frame(0.5), &frame(scale), true, &mut all);
            let mut some = Vec::new();
            starts_between(&frame(0.5), &frame(scale), false, &mut some);
            assert_eq!(some.len(), count);
            let mut rest = all.iter();
            assert!(some.iter().all(|s| rest.any(|a| a == s)));
        }
    }
}
