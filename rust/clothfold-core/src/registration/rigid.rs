//! A rigid transform kept as a rotation matrix and a translation.

use nalgebra::{Matrix3, Matrix4, Point3, Vector3};

/// A proper rigid transform `p ↦ R p + t`.
///
/// Kept as a plain rotation matrix (not a quaternion) because registration composes and applies
/// it many times per solve and never interpolates it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rigid {
    /// Rotation matrix `R` (orthonormal, determinant +1).
    pub rotation: Matrix3<f64>,
    /// Translation `t`.
    pub translation: Vector3<f64>,
}

impl Rigid {
    /// The identity transform.
    pub fn identity() -> Self {
        Rigid {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// Applies the transform to one point.
    #[inline]
    pub fn apply(&self, p: &Point3<f64>) -> Point3<f64> {
        Point3::from(self.rotation * p.coords + self.translation)
    }

    /// `self ∘ first`: first apply `first`, then `self`.
    pub fn after(&self, first: &Rigid) -> Rigid {
        Rigid {
            rotation: self.rotation * first.rotation,
            translation: self.rotation * first.translation + self.translation,
        }
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Rigid {
        let rt = self.rotation.transpose();
        Rigid {
            rotation: rt,
            translation: -(rt * self.translation),
        }
    }

    /// The homogeneous 4 × 4 matrix.
    pub fn to_homogeneous(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotation);
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.translation);
        m
    }

    /// The homogeneous matrix as 16 values in row-major (C) order, as numpy lays a `(4, 4)` array.
    pub fn to_row_major(&self) -> [f64; 16] {
        let m = self.to_homogeneous();
        let mut out = [0.0; 16];
        for r in 0..4 {
            for c in 0..4 {
                out[4 * r + c] = m[(r, c)];
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn inverse_and_compose_round_trip() {
        let a = Rigid {
            rotation: *Rotation3::from_euler_angles(0.3, -0.2, 1.1).matrix(),
            translation: Vector3::new(0.1, -2.0, 0.5),
        };
        let p = Point3::new(0.4, 0.5, -0.6);
        let back = a.inverse().after(&a).apply(&p);
        assert!((back - p).norm() < 1e-14);
        let m = a.to_row_major();
        assert_eq!(m[3], 0.1);
        assert_eq!(m[15], 1.0);
    }
}
