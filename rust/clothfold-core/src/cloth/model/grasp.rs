//! Grasps: particles held as hard constraints on a gripper (or hand) path.

use nalgebra::Vector3;

use crate::cloth::model::aero::sample_rows;
use crate::error::{Error, Result};

/// A set of particles attached to a path from `start` until `release`.
///
/// The path is sampled at the output frame rate from t = 0, one row per frame, linear in
/// between; past its end it holds its last row. With one point per row (`(T, 3)`) the particles
/// keep the offsets from the gripper they had when the grasp began; with one point per particle
/// per row (`(T, n, 3)`) each particle follows its own point exactly.
#[derive(Debug, Clone, PartialEq)]
pub struct Grasp {
    /// The held particles.
    pub particles: Vec<usize>,
    /// `rows × points` points, row-major; `points` is 1 or `particles.len()`.
    pub path: Vec<[f64; 3]>,
    /// Number of rows (frames) of the path.
    pub rows: usize,
    /// Points per row: 1 (a rigid gripper) or one per particle.
    pub points: usize,
    /// When the grasp begins (s).
    pub start: f64,
    /// When it lets go (s); `None` holds to the end.
    pub release: Option<f64>,
}

impl Grasp {
    /// Checks the particle indices against `n` particles, the path shape and the times.
    pub fn validate(&self, n: usize, index: usize) -> Result<()> {
        let arg = |field: &str| format!("grasps[{index}].{field}");
        if self.particles.is_empty() {
            return Err(Error::invalid(
                &arg("particles"),
                "must hold at least one particle",
            ));
        }
        if let Some(&p) = self.particles.iter().find(|&&p| p >= n) {
            return Err(Error::invalid(
                &arg("particles"),
                format!("particle {p} does not exist (the cloth has {n})"),
            ));
        }
        let mut sorted = self.particles.clone();
        sorted.sort_unstable();
        if sorted.windows(2).any(|w| w[0] == w[1]) {
            return Err(Error::invalid(&arg("particles"), "lists a particle twice"));
        }
        if self.rows == 0 || (self.points != 1 && self.points != self.particles.len()) {
            return Err(Error::shape(
                &arg("path"),
                format!("(T, 3) or (T, {}, 3) with T >= 1", self.particles.len()),
                format!("({}, {}, 3)", self.rows, self.points),
            ));
        }
        if self.path.len() != self.rows * self.points {
            return Err(Error::shape(
                &arg("path"),
                "rows × points",
                format!("{}", self.path.len()),
            ));
        }
        let flat: Vec<f64> = self.path.iter().flatten().copied().collect();
        crate::validate::finite(&arg("path"), &flat)?;
        if !(self.start.is_finite() && self.start >= 0.0) {
            return Err(Error::invalid(
                &arg("start"),
                format!("must be finite and >= 0, got {}", self.start),
            ));
        }
        if let Some(r) = self.release {
            if !(r.is_finite() && r >= self.start) {
                return Err(Error::invalid(
                    &arg("release"),
                    format!("must be finite and >= start ({}), got {r}", self.start),
                ));
            }
        }
        Ok(())
    }

    /// Whether the grasp holds at time `t`.
    pub fn active(&self, t: f64) -> bool {
        t >= self.start && self.release.is_none_or(|r| t < r)
    }

    /// The path point `k` (0 for a rigid gripper) at fractional frame `s`.
    pub fn point(&self, k: usize, s: f64) -> Vector3<f64> {
        let row = |r: usize| self.path[r * self.points + k];
        let last = self.rows - 1;
        if s <= 0.0 || last == 0 {
            return Vector3::from(row(0));
        }
        let i = s.floor() as usize;
        if i >= last {
            return Vector3::from(row(last));
        }
        sample_rows(&[row(i), row(i + 1)], s - i as f64)
    }
}

/// Checks that no particle is held by two grasps whose time windows overlap.
pub fn check_overlaps(grasps: &[Grasp]) -> Result<()> {
    for (a, ga) in grasps.iter().enumerate() {
        for (b, gb) in grasps.iter().enumerate().skip(a + 1) {
            let end = |g: &Grasp| g.release.unwrap_or(f64::INFINITY);
            let overlap = ga.start < end(gb) && gb.start < end(ga);
            if overlap {
                if let Some(p) = ga.particles.iter().find(|p| gb.particles.contains(p)) {
                    return Err(Error::invalid(
                        &format!("grasps[{b}].particles"),
                        format!("particle {p} is already held by grasps[{a}] at the same time"),
                    ));
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn g() -> Grasp {
        Grasp {
            particles: vec![0, 3],
            path: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
            rows: 2,
            points: 1,
            start: 0.0,
            release: Some(1.0),
        }
    }

    #[test]
    fn path_interpolates_and_holds() {
        let g = g();
        assert_eq!(g.point(0, 0.25).x, 0.25);
        assert_eq!(g.point(0, 9.0).x, 1.0);
        assert!(g.active(0.5) && !g.active(1.0));
    }

    #[test]
    fn bad_grasps_name_the_field() {
        assert_eq!(
            Grasp {
                particles: vec![9],
                ..g()
            }
            .validate(4, 2)
            .unwrap_err()
            .argument(),
            "grasps[2].particles"
        );
        assert_eq!(
            Grasp { points: 3, ..g() }
                .validate(4, 0)
                .unwrap_err()
                .argument(),
            "grasps[0].path"
        );
        assert_eq!(
            Grasp {
                release: Some(-1.0),
                ..g()
            }
            .validate(4, 0)
            .unwrap_err()
            .argument(),
            "grasps[0].release"
        );
        let err = check_overlaps(&[
            g(),
            Grasp {
                particles: vec![3],
                ..g()
            },
        ])
        .unwrap_err();
        assert_eq!(err.argument(), "grasps[1].particles");
        assert!(check_overlaps(&[
            g(),
            Grasp {
                particles: vec![3],
                start: 1.0,
                release: None,
                ..g()
            }
        ])
        .is_ok());
    }
}
