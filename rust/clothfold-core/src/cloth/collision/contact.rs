//! Contact of the particles with the table, with Coulomb friction (static and kinetic) applied as
//! position corrections (Macklin et al. 2014, "Unified particle physics", §6.1).

use nalgebra::Vector3;

use crate::error::{Error, Result};

/// The table: a horizontal top at height `top`, either unbounded (a half-space) or a box top of
/// the given extent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table {
    /// Height of the top (m).
    pub top: f64,
    /// Static friction coefficient μ_s.
    pub static_friction: f64,
    /// Kinetic friction coefficient μ_k (≤ μ_s).
    pub kinetic_friction: f64,
    /// `[x_min, x_max, y_min, y_max]` of a box top; `None` for a half-space. A box has the
    /// depth of its extent's shorter side below the top, and pushes particles out of its sides.
    pub extent: Option<[f64; 4]>,
}

impl Table {
    /// Checks finiteness, friction ordering and the extent.
    pub fn validate(&self) -> Result<()> {
        if !self.top.is_finite() {
            return Err(Error::invalid("top", "must be finite"));
        }
        for (name, v) in [
            ("friction", self.static_friction),
            ("kinetic_friction", self.kinetic_friction),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(
                    name,
                    format!("must be finite and >= 0, got {v}"),
                ));
            }
        }
        if self.kinetic_friction > self.static_friction {
            return Err(Error::invalid(
                "kinetic_friction",
                format!(
                    "must not exceed the static friction {}, got {}",
                    self.static_friction, self.kinetic_friction
                ),
            ));
        }
        if let Some(e) = self.extent {
            crate::validate::finite("extent", &e)?;
            if !(e[1] > e[0] && e[3] > e[2]) {
                return Err(Error::invalid(
                    "extent",
                    "must be (x_min, x_max, y_min, y_max) with min < max",
                ));
            }
        }
        Ok(())
    }
}

/// The friction correction of a particle that has just been pushed out of a surface by `depth`
/// along `normal`: `slip` is its tangential displacement over the substep relative to the
/// surface. Below `μ_s depth` the slip is undone (sticking), above it is shortened by
/// `μ_k depth` (sliding), so a particle on a slope of angle α sticks exactly when tan α < μ_s.
pub fn friction_correction(slip: Vector3<f64>, depth: f64, mu_s: f64, mu_k: f64) -> Vector3<f64> {
    let s = slip.norm();
    if s == 0.0 {
        return Vector3::zeros();
    }
    if s < mu_s * depth {
        -slip
    } else {
        -slip * (mu_k * depth / s).min(1.0)
    }
}

/// Projects particle `p` (previous position `x_prev`) out of the table; returns whether it
/// touched. `radius` is half the cloth's thickness: the particle's centre stays that far above.
pub fn table_contact(
    table: &Table,
    radius: f64,
    p: &mut Vector3<f64>,
    x_prev: &Vector3<f64>,
) -> bool {
    let level = table.top + radius;
    let (normal, depth) = match table.extent {
        None => {
            if p.z >= level {
                return false;
            }
            (Vector3::z(), level - p.z)
        }
        Some([x0, x1, y0, y1]) => {
            let bottom = table.top - (x1 - x0).min(y1 - y0);
            let (x0, x1, y0, y1) = (x0 - radius, x1 + radius, y0 - radius, y1 + radius);
            if !(p.z < level && p.z > bottom && p.x > x0 && p.x < x1 && p.y > y0 && p.y < y1) {
                return false;
            }
            let faces = [
                (level - p.z, Vector3::z()),
                (p.x - x0, -Vector3::x()),
                (x1 - p.x, Vector3::x()),
                (p.y - y0, -Vector3::y()),
                (y1 - p.y, Vector3::y()),
            ];
            let (d, n) = faces
                .iter()
                .copied()
                .fold((f64::INFINITY, Vector3::z()), |best, f| {
                    if f.0 < best.0 {
                        f
                    } else {
                        best
                    }
                });
            (n, d)
        }
    };
    *p += normal * depth;
    let moved = *p - x_prev;
    let slip = moved - normal * moved.dot(&normal);
    *p += friction_correction(slip, depth, table.static_friction, table.kinetic_friction);
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: Table = Table {
        top: 0.0,
        static_friction: 0.5,
        kinetic_friction: 0.4,
        extent: None,
    };

    #[test]
    fn pushes_out_to_the_thickness_and_sticks_under_static_friction() {
        let prev = Vector3::new(0.0, 0.0, 0.001);
        let mut p = Vector3::new(0.0001, 0.0, -0.001);
        assert!(table_contact(&T, 0.001, &mut p, &prev));
        assert!((p - Vector3::new(0.0, 0.0, 0.001)).norm() < 1e-15);
    }

    #[test]
    fn slides_with_kinetic_friction_above_the_cone() {
        let prev = Vector3::new(0.0, 0.0, 0.0);
        let mut p = Vector3::new(0.01, 0.0, -0.001);
        assert!(table_contact(&T, 0.0, &mut p, &prev));
        assert!((p.x - (0.01 - 0.4 * 0.001)).abs() < 1e-15 && p.z == 0.0);
    }

    #[test]
    fn box_table_only_acts_over_its_top() {
        let t = Table {
            extent: Some([0.0, 1.0, 0.0, 1.0]),
            ..T
        };
        let start = Vector3::new(1.5, 0.5, -0.01);
        let mut outside = start;
        assert!(!table_contact(&t, 0.0, &mut outside, &start));
        let start = Vector3::new(0.99, 0.5, -0.5);
        let mut side = start;
        assert!(table_contact(&t, 0.0, &mut side, &start));
        assert!((side.x - 1.0).abs() < 1e-12);
        assert!(t.validate().is_ok());
        let bad = Table {
            kinetic_friction: 0.9,
            ..T
        };
        assert_eq!(bad.validate().unwrap_err().argument(), "kinetic_friction");
    }
}
