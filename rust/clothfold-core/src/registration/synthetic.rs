//! Synthetic towel frames for tests and benchmarks: 28 edge markers of a rectangle in ring order
//! from a corner, flat or deformed, placed by a rigid motion with capture noise.

use std::f64::consts::{PI, TAU};

use nalgebra::{Point3, Rotation3, Vector3};

use super::rigid::Rigid;

/// Deterministic pseudo-random numbers (a 64-bit linear congruential generator).
#[derive(Debug, Clone)]
pub struct Lcg(pub u64);

impl Lcg {
    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[a, b)`.
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }

    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform().max(1e-300), self.uniform());
        (-2.0 * u.ln()).sqrt() * (TAU * v).cos()
    }
}

/// How a synthetic towel lies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TowelShape {
    /// Flat on the table.
    Flat,
    /// Sagging by up to `depth` metres in the middle.
    Sagging(f64),
    /// The part beyond `at` of its height lifted by `angle` radians about the fold line.
    Folded {
        /// Fold line as a fraction of the height.
        at: f64,
        /// Lift angle (radians).
        angle: f64,
    },
    /// Edges waving up and down: `amplitude` metres, `waves` periods around the ring, `phase`.
    Wavy {
        /// Height of the waves (metres).
        amplitude: f64,
        /// Periods around the ring.
        waves: f64,
        /// Phase (radians).
        phase: f64,
    },
}

impl TowelShape {
    /// One of the four shapes, its parameters drawn from `rng`.
    pub fn random(rng: &mut Lcg) -> Self {
        match (rng.uniform() * 4.0) as usize {
            0 => TowelShape::Flat,
            1 => TowelShape::Sagging(rng.range(0.02, 0.1)),
            2 => TowelShape::Folded {
                at: rng.range(0.2, 0.5),
                angle: rng.range(0.3, 2.8),
            },
            _ => TowelShape::Wavy {
                amplitude: rng.range(0.005, 0.02),
                waves: rng.range(2.0, 6.0),
                phase: rng.range(0.0, TAU),
            },
        }
    }
}

/// 28 markers around a `width` × `height` towel in ring order from corner `(0, 0)`, spaced evenly
/// along each side, the sides' counts in proportion to their lengths.
pub fn towel(width: f64, height: f64, shape: TowelShape) -> Vec<Point3<f64>> {
    let a = ((14.0 * width / (width + height)).round() as usize).clamp(2, 12);
    let per = [a, 14 - a, a, 14 - a];
    let corners = [
        (0.0, 0.0),
        (width, 0.0),
        (width, height),
        (0.0, height),
        (0.0, 0.0),
    ];
    let mut out = Vec::with_capacity(28);
    for e in 0..4 {
        for j in 0..per[e] {
            let f = j as f64 / per[e] as f64;
            let (p, q) = (corners[e], corners[e + 1]);
            let (x, y) = (p.0 + f * (q.0 - p.0), p.1 + f * (q.1 - p.1));
            let s = out.len() as f64 / 28.0;
            out.push(match shape {
                TowelShape::Flat => Point3::new(x, y, 0.0),
                TowelShape::Sagging(depth) => {
                    let across = (PI * y / height).sin().max(0.3);
                    Point3::new(x, y, -depth * (PI * x / width).sin() * across)
                }
                TowelShape::Folded { at, angle } => {
                    let y0 = at * height;
                    if y > y0 {
                        let dy = y - y0;
                        Point3::new(x, y0 + dy * angle.cos(), dy * angle.sin())
                    } else {
                        Point3::new(x, y, 0.0)
                    }
                }
                TowelShape::Wavy {
                    amplitude,
                    waves,
                    phase,
                } => Point3::new(x, y, amplitude * (TAU * waves * s + phase).sin()),
            });
        }
    }
    out
}

/// A final frame as the reward sees one: a towel of height 0.35–0.5 m and width `aspect` times
/// that (`aspect` drawn from `aspects`), of a random shape, turned by a random yaw, shifted up to
/// 0.2 m on the table and captured with 1 mm noise.
pub fn random_final(rng: &mut Lcg, aspects: (f64, f64)) -> Vec<Point3<f64>> {
    let height = rng.range(0.35, 0.5);
    let width = height * rng.range(aspects.0, aspects.1);
    let shape = TowelShape::random(rng);
    let motion = Rigid {
        rotation: *Rotation3::from_euler_angles(0.0, 0.0, rng.range(0.0, TAU)).matrix(),
        translation: Vector3::new(rng.range(-0.2, 0.2), rng.range(-0.2, 0.2), 0.0),
    };
    towel(width, height, shape)
        .iter()
        .map(|p| motion.apply(p) + Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 1e-3)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_towel_has_seven_markers_a_side() {
        let t = towel(0.5, 0.5, TowelShape::Flat);
        assert_eq!(t.len(), 28);
        assert_eq!(t[7], Point3::new(0.5, 0.0, 0.0));
        assert_eq!(t[14], Point3::new(0.5, 0.5, 0.0));
        let long = towel(1.0, 0.5, TowelShape::Flat);
        assert_eq!(long[9], Point3::new(1.0, 0.0, 0.0));
    }

    #[test]
    fn a_fold_keeps_the_marker_spacing() {
        let flat = towel(0.6, 0.4, TowelShape::Flat);
        let folded = towel(
            0.6,
            0.4,
            TowelShape::Folded {
                at: 0.5,
                angle: 2.0,
            },
        );
        for i in 0..28 {
            let (a, b) = (i, (i + 1) % 28);
            let d0 = (flat[a] - flat[b]).norm();
            let d1 = (folded[a] - folded[b]).norm();
            // A side crossing the fold line is bent there, so it can only get shorter.
            assert!(d1 <= d0 + 1e-12);
        }
    }
}
