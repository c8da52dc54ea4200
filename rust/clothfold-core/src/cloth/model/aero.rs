//! Air drag and lift on each triangle, from its velocity relative to the (possibly moving) air.

use nalgebra::Vector3;

use crate::error::{Error, Result};

/// Still or moving air acting on the sheet's triangles.
#[derive(Debug, Clone, PartialEq)]
pub struct Air {
    /// Air density ρ (kg/m³); 1.2 at sea level and 20 °C.
    pub density: f64,
    /// Drag coefficient of the normal force, `C_d` (a flat plate face-on: ≈ 1.17–1.28).
    pub drag: f64,
    /// Lift coefficient `C_L` of the force perpendicular to the relative velocity.
    pub lift: f64,
    /// Air velocity per output frame, one `[x, y, z]` per row (a single row holds throughout).
    pub velocity: Vec<[f64; 3]>,
}

impl Air {
    /// Checks the coefficients and the velocity rows.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("density", self.density),
            ("drag", self.drag),
            ("lift", self.lift),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(
                    name,
                    format!("must be finite and >= 0, got {v}"),
                ));
            }
        }
        if self.velocity.is_empty() {
            return Err(Error::shape("velocity", "(3,) or (T, 3)", "(0, 3)"));
        }
        let flat: Vec<f64> = self.velocity.iter().flatten().copied().collect();
        crate::validate::finite("velocity", &flat)
    }

    /// The air velocity at time `t` for output rate `frame_rate`, linear between rows.
    pub fn velocity_at(&self, t: f64, frame_rate: f64) -> Vector3<f64> {
        sample_rows(&self.velocity, t * frame_rate)
    }
}

/// Linear interpolation of `rows` at fractional row `s`; before row 0 or past the end, the first
/// or last row holds.
pub fn sample_rows(rows: &[[f64; 3]], s: f64) -> Vector3<f64> {
    let last = rows.len() - 1;
    if s <= 0.0 || last == 0 {
        return Vector3::from(rows[0]);
    }
    let i = s.floor() as usize;
    if i >= last {
        return Vector3::from(rows[last]);
    }
    let f = s - i as f64;
    Vector3::from(rows[i]) * (1.0 - f) + Vector3::from(rows[i + 1]) * f
}

/// Adds the aerodynamic force on every triangle to `force`, a third to each vertex.
///
/// With `n` the unit normal, `A` the current area and `u = v̄ − v_air` the triangle's mean
/// velocity relative to the air, the drag is the normal pressure force
/// `F_D = −½ ρ C_d A |u·n| (u·n) n`, which for a face-on plate is `½ ρ C_d A |u|²` against the
/// motion; the lift is `F_L = −½ ρ C_L A |u|² cos φ (n − û cos φ)` with `cos φ = û·n`,
/// perpendicular to `u` in the plane of `u` and `n`, zero face-on and edge-on.
pub fn add_air_forces(
    air: &Air,
    air_velocity: Vector3<f64>,
    triangles: &[[usize; 3]],
    x: &[Vector3<f64>],
    v: &[Vector3<f64>],
    force: &mut [Vector3<f64>],
) {
    let half_rho = 0.5 * air.density;
    for t in triangles {
        let (a, b, c) = (t[0], t[1], t[2]);
        let cross = (x[b] - x[a]).cross(&(x[c] - x[a]));
        let twice_area = cross.norm();
        if twice_area == 0.0 {
            continue;
        }
        let n = cross / twice_area;
        let area = 0.5 * twice_area;
        let u = (v[a] + v[b] + v[c]) / 3.0 - air_velocity;
        let un = u.dot(&n);
        let mut f = n * (-half_rho * air.drag * area * un.abs() * un);
        if air.lift > 0.0 {
            let speed2 = u.norm_squared();
            if speed2 > 0.0 {
                let cos = un / speed2.sqrt();
                let across = n - u * (cos / speed2.sqrt());
                f -= across * (half_rho * air.lift * area * speed2 * cos);
            }
        }
        let third = f / 3.0;
        force[a] += third;
        force[b] += third;
        force[c] += third;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one_triangle() -> (Vec<[usize; 3]>, Vec<Vector3<f64>>) {
        let x = vec![
            Vector3::zeros(),
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.0, 1.0, 0.0),
        ];
        (vec![[0, 1, 2]], x)
    }

    #[test]
    fn face_on_drag_is_half_rho_cd_a_v2_against_motion() {
        let (t, x) = one_triangle();
        let air = Air {
            density: 1.2,
            drag: 1.1,
            lift: 0.7,
            velocity: vec![[0.0; 3]],
        };
        let v = vec![Vector3::new(0.0, 0.0, -2.0); 3];
        let mut f = vec![Vector3::zeros(); 3];
        add_air_forces(&air, Vector3::zeros(), &t, &x, &v, &mut f);
        let total: Vector3<f64> = f.iter().sum();
        let expected = 0.5 * 1.2 * 1.1 * 0.5 * 4.0;
        assert!(
            (total.z - expected).abs() < 1e-12 && total.x.abs() < 1e-15 && total.y.abs() < 1e-15
        );
    }

    #[test]
    fn moving_air_is_relative_and_edge_on_gives_nothing() {
        let (t, x) = one_triangle();
        let air = Air {
            density: 1.2,
            drag: 1.2,
            lift: 0.5,
            velocity: vec![[3.0, 0.0, 0.0]],
        };
        let v = vec![Vector3::zeros(); 3];
        let mut f = vec![Vector3::zeros(); 3];
        add_air_forces(&air, air.velocity_at(0.0, 120.0), &t, &x, &v, &mut f);
        assert!(f.iter().all(|g| g.norm() < 1e-15));
    }

    #[test]
    fn lift_is_perpendicular_to_the_relative_velocity() {
        let (t, x) = one_triangle();
        let air = Air {
            density: 1.2,
            drag: 0.0,
            lift: 1.0,
            velocity: vec![[0.0; 3]],
        };
        let u = Vector3::new(1.0, 0.3, -0.8);
        let v = vec![u; 3];
        let mut f = vec![Vector3::zeros(); 3];
        add_air_forces(&air, Vector3::zeros(), &t, &x, &v, &mut f);
        let total: Vector3<f64> = f.iter().sum();
        assert!(total.norm() > 1e-3);
        assert!(total.dot(&u).abs() < 1e-12);
        assert!(total.z > 0.0, "moving down, the plate is pushed up");
    }

    #[test]
    fn rows_hold_past_the_end() {
        let rows = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        assert_eq!(sample_rows(&rows, 0.5).x, 1.0);
        assert_eq!(sample_rows(&rows, 7.0).x, 2.0);
        assert_eq!(sample_rows(&rows, -1.0).x, 0.0);
    }
}
