//! Filtered, block-Jacobi preconditioned conjugate gradients (Baraff & Witkin 1998, §5.3) on the
//! spring systems of implicit Euler.
//!
//! The matrix is `A = M ⊗ I₃ + Σ_s (e_i − e_j)(e_i − e_j)ᵀ ⊗ H_s`: a positive diagonal of
//! masses plus, per spring `s` between particles `i` and `j`, a symmetric positive semidefinite
//! 3 × 3 block `H_s = along · u uᵀ + across · (I − u uᵀ)` (`u` a unit vector, `along`,
//! `across ≥ 0`). It is never assembled: a product with `A` is one sweep over the springs.
//!
//! Constraints are Baraff and Witkin's filter: a particle may have some (or all) of its
//! velocity-change directions prescribed. Its filter `S_i` projects onto the directions left
//! free; the solution `x` keeps the prescribed part `(I − S) x` of its initial value and solves
//! `S (A x − b) = 0` in the rest. Held particles have `S_i = 0`.

use nalgebra::{Matrix3, Vector3};

use crate::error::{Error, Result};

/// A particle's constraint filter: the particle and `S_i`, the symmetric projection onto the
/// directions its velocity change may take (zero for a held particle).
pub type Filter = (usize, Matrix3<f64>);

/// One spring's block `along · u uᵀ + across · (I − u uᵀ)` between particles `i` and `j`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Block {
    /// First particle.
    pub i: u32,
    /// Second particle.
    pub j: u32,
    /// Unit direction of the spring.
    pub u: Vector3<f64>,
    /// Coefficient along `u`, ≥ 0.
    pub along: f64,
    /// Coefficient across `u`, ≥ 0.
    pub across: f64,
}

impl Block {
    /// `H_s d`.
    #[inline]
    pub fn apply(&self, d: Vector3<f64>) -> Vector3<f64> {
        d * self.across + self.u * ((self.along - self.across) * self.u.dot(&d))
    }

    /// `H_s` as a matrix.
    pub fn matrix(&self) -> Matrix3<f64> {
        let uu = self.u * self.u.transpose();
        uu * self.along + (Matrix3::identity() - uu) * self.across
    }
}

/// The matrix `A`: particle masses and spring blocks.
#[derive(Debug, Clone, Default)]
pub struct System {
    /// Mass of each particle (> 0).
    pub mass: Vec<f64>,
    /// The spring blocks.
    pub blocks: Vec<Block>,
}

impl System {
    /// `y = A x`.
    pub fn apply(&self, x: &[Vector3<f64>], y: &mut [Vector3<f64>]) {
        for ((y, x), &m) in y.iter_mut().zip(x).zip(&self.mass) {
            *y = x * m;
        }
        for b in &self.blocks {
            let (i, j) = (b.i as usize, b.j as usize);
            let t = b.apply(x[i] - x[j]);
            y[i] += t;
            y[j] -= t;
        }
    }
}

/// When conjugate gradients stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Relative tolerance: stop once the preconditioned residual norm `√(rᵀ P⁻¹ r)` is at most
    /// this fraction of its value at the start (`r = S (b − A x)`).
    pub tolerance: f64,
    /// Most iterations per solve; the solve stops there whatever the residual.
    pub max_iterations: usize,
}

impl Default for Settings {
    /// A relative residual of 1e-3 within at most 200 iterations.
    fn default() -> Settings {
        Settings {
            tolerance: 1e-3,
            max_iterations: 200,
        }
    }
}

impl Settings {
    /// Checks the tolerance is in (0, 1) and the cap in 1..=100000, naming `cg_tolerance` or
    /// `cg_max_iterations`.
    pub fn validate(&self) -> Result<()> {
        if !(self.tolerance.is_finite() && self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(Error::invalid(
                "cg_tolerance",
                format!("must be in (0, 1), got {}", self.tolerance),
            ));
        }
        if self.max_iterations == 0 || self.max_iterations > 100_000 {
            return Err(Error::invalid(
                "cg_max_iterations",
                format!("must be in 1..=100000, got {}", self.max_iterations),
            ));
        }
        Ok(())
    }
}

/// Vectors reused across solves.
#[derive(Debug, Clone, Default)]
pub struct Work {
    r: Vec<Vector3<f64>>,
    c: Vec<Vector3<f64>>,
    q: Vec<Vector3<f64>>,
    s: Vec<Vector3<f64>>,
    inverse: Vec<Matrix3<f64>>,
}

fn filter(filters: &[Filter], v: &mut [Vector3<f64>]) {
    for (i, s) in filters {
        v[*i] = s * v[*i];
    }
}

fn dot(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a.dot(b)).sum()
}

/// Solves `S (A x − b) = 0` for `x`, keeping the prescribed part `(I − S_i) x_i` of the initial
/// `x` of every particle in `filters` (`(particle, S_i)`, each `S_i` a symmetric projection, each
/// particle at most once); the free part of the initial `x` is the first guess. The
/// preconditioner is block Jacobi: the inverse of each particle's 3 × 3 diagonal block of `A`,
/// filtered (`S P⁻¹ S`). Returns the number of iterations taken.
pub fn solve(
    system: &System,
    filters: &[Filter],
    b: &[Vector3<f64>],
    x: &mut [Vector3<f64>],
    settings: &Settings,
    work: &mut Work,
) -> usize {
    let n = b.len();
    for v in [&mut work.r, &mut work.c, &mut work.q, &mut work.s] {
        v.resize(n, Vector3::zeros());
    }
    work.inverse.clear();
    work.inverse.extend(
        system
            .mass
            .iter()
            .map(|&m| Matrix3::from_diagonal_element(m)),
    );
    for blk in &system.blocks {
        let h = blk.matrix();
        work.inverse[blk.i as usize] += h;
        work.inverse[blk.j as usize] += h;
    }
    for p in work.inverse.iter_mut() {
        // Mass plus positive semidefinite blocks: symmetric positive definite, invertible.
        *p = p.try_inverse().unwrap_or_else(Matrix3::zeros);
    }
    let Work {
        r,
        c,
        q,
        s,
        inverse,
    } = work;
    system.apply(x, q);
    for ((r, b), q) in r.iter_mut().zip(b).zip(q.iter()) {
        *r = b - q;
    }
    filter(filters, r);
    for ((s, p), r) in s.iter_mut().zip(inverse.iter()).zip(r.iter()) {
        *s = p * r;
    }
    filter(filters, s);
    c.copy_from_slice(s);
    let mut delta = dot(r, s);
    let target = settings.tolerance * settings.tolerance * delta;
    let mut iterations = 0;
    while iterations < settings.max_iterations && delta > target && delta > 0.0 {
        system.apply(c, q);
        // c is filtered and each S_i symmetric, so cᵀ q = cᵀ S q: the dot before the filter.
        let curvature = dot(c, q);
        filter(filters, q);
        // A direction without positive curvature (only a zero one, in rounding) ends the solve.
        if curvature.is_nan() || curvature <= 0.0 {
            break;
        }
        let alpha = delta / curvature;
        // One pass for x, r, s = P⁻¹ r and rᵀ s (r is filtered, so rᵀ S P⁻¹ r = rᵀ P⁻¹ r).
        let mut next = 0.0;
        for ((((x, c), r), q), (s, p)) in x
            .iter_mut()
            .zip(c.iter())
            .zip(r.iter_mut())
            .zip(q.iter())
            .zip(s.iter_mut().zip(inverse.iter()))
        {
            *x += c * alpha;
            *r -= q * alpha;
            *s = p * *r;
            next += r.dot(s);
        }
        filter(filters, s);
        let beta = next / delta;
        for (c, s) in c.iter_mut().zip(s.iter()) {
            *c = s + *c * beta;
        }
        delta = next;
        iterations += 1;
    }
    iterations
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};
    use proptest::prelude::*;

    fn unit(a: f64, b: f64) -> Vector3<f64> {
        // A direction from two angles.
        Vector3::new(a.cos() * b.sin(), a.sin() * b.sin(), b.cos())
    }

    fn dense(system: &System) -> DMatrix<f64> {
        let n = system.mass.len();
        let mut a = DMatrix::zeros(3 * n, 3 * n);
        for (i, &m) in system.mass.iter().enumerate() {
            for k in 0..3 {
                a[(3 * i + k, 3 * i + k)] = m;
            }
        }
        for blk in &system.blocks {
            let h = blk.matrix();
            let (i, j) = (blk.i as usize, blk.j as usize);
            for r in 0..3 {
                for c in 0..3 {
                    a[(3 * i + r, 3 * i + c)] += h[(r, c)];
                    a[(3 * j + r, 3 * j + c)] += h[(r, c)];
                    a[(3 * i + r, 3 * j + c)] -= h[(r, c)];
                    a[(3 * j + r, 3 * i + c)] -= h[(r, c)];
                }
            }
        }
        a
    }

    /// A random system of `n` particles: masses over two decades, springs whose blocks reach 1e7
    /// times the smallest mass (stiff cloth at a frame-long step has `h² k / m` ≈ 1e4–1e5), and
    /// random filters that
    /// prescribe 0 to 3 directions of a random third of the particles.
    fn random_problem() -> impl Strategy<Value = (System, Vec<Filter>, Vec<f64>)> {
        (2usize..40).prop_flat_map(|n| {
            (
                proptest::collection::vec(-2.0f64..0.0, n),
                proptest::collection::vec(
                    (
                        0..n,
                        0..n,
                        0.0f64..6.3,
                        0.0f64..3.2,
                        -2.0f64..5.0,
                        -8.0f64..5.0,
                    ),
                    0..(3 * n),
                ),
                proptest::collection::vec(
                    (0..n, 0usize..4, 0.0f64..6.3, 0.0f64..3.2, 0.0f64..6.3),
                    0..(n / 3 + 1),
                ),
                proptest::collection::vec(-1.0f64..1.0, 6 * n),
            )
                .prop_map(|(masses, springs, cons, values)| {
                    let mass: Vec<f64> = masses.iter().map(|e| 10f64.powf(*e)).collect();
                    let blocks = springs
                        .iter()
                        .filter(|s| s.0 != s.1)
                        .map(|&(i, j, a, b, along, across)| Block {
                            i: i as u32,
                            j: j as u32,
                            u: unit(a, b),
                            along: 10f64.powf(along),
                            across: if across < -6.0 {
                                0.0
                            } else {
                                10f64.powf(across)
                            },
                        })
                        .collect();
                    let mut seen = vec![false; masses.len()];
                    let mut filters = Vec::new();
                    for &(i, k, a, b, c) in &cons {
                        if std::mem::replace(&mut seen[i], true) {
                            continue;
                        }
                        // k prescribed orthonormal directions.
                        let p = unit(a, b);
                        let t = p.cross(&unit(c, 1.0)).normalize();
                        let dirs = [p, t, p.cross(&t)];
                        let mut s = Matrix3::identity();
                        for d in &dirs[..k] {
                            s -= d * d.transpose();
                        }
                        filters.push((i, s));
                    }
                    (System { mass, blocks }, filters, values)
                })
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// The filtered solve against a dense direct solve of the same constrained problem:
        /// `x = z + Q w` with `Q` an orthonormal basis of the free directions and
        /// `(Qᵀ A Q) w = Qᵀ (b − A z)`, by nalgebra's Cholesky.
        #[test]
        fn matches_a_dense_solve_of_the_filtered_system((system, filters, values) in random_problem()) {
            let n = system.mass.len();
            let b: Vec<Vector3<f64>> = (0..n).map(|i| Vector3::new(values[3 * i], values[3 * i + 1], values[3 * i + 2])).collect();
            let z: Vec<Vector3<f64>> = (0..n).map(|i| Vector3::new(values[3 * n + 3 * i], values[3 * n + 3 * i + 1], values[3 * n + 3 * i + 2])).collect();
            // The initial guess: z on the prescribed directions, 0 on the free ones (as the
            // integrator starts).
            let mut x = vec![Vector3::zeros(); n];
            for (i, s) in &filters {
                x[*i] = z[*i] - s * z[*i];
            }
            let start = x.clone();
            let settings = Settings { tolerance: 1e-12, max_iterations: 20 * 3 * n };
            solve(&system, &filters, &b, &mut x, &settings, &mut Work::default());

            let a = dense(&system);
            let mut s_full = DMatrix::<f64>::identity(3 * n, 3 * n);
            for (i, s) in &filters {
                for r in 0..3 {
                    for c in 0..3 {
                        s_full[(3 * i + r, 3 * i + c)] = s[(r, c)];
                    }
                }
            }
            // Orthonormal basis of range(S): the eigenvectors of eigenvalue 1.
            let eig = s_full.clone().symmetric_eigen();
            let cols: Vec<DVector<f64>> = (0..3 * n)
                .filter(|&k| eig.eigenvalues[k] > 0.5)
                .map(|k| eig.eigenvectors.column(k).into_owned())
                .collect();
            let zf = DVector::from_iterator(3 * n, z.iter().flat_map(|v| [v.x, v.y, v.z]));
            let bf = DVector::from_iterator(3 * n, b.iter().flat_map(|v| [v.x, v.y, v.z]));
            let expected = if cols.is_empty() {
                zf.clone()
            } else {
                let q = DMatrix::from_columns(&cols);
                let reduced = q.transpose() * &a * &q;
                let w = reduced.cholesky().unwrap().solve(&(q.transpose() * (&bf - &a * &zf)));
                &zf + q * w
            };
            let got = DVector::from_iterator(3 * n, x.iter().flat_map(|v| [v.x, v.y, v.z]));
            // Prescribed directions are kept exactly (up to rounding of the projection).
            let fixed = (&DMatrix::<f64>::identity(3 * n, 3 * n) - &s_full) * (&got - &zf);
            prop_assert!(fixed.amax() <= 1e-12 * (1.0 + zf.amax()), "prescribed part moved by {}", fixed.amax());
            // The error in the energy norm of A, relative to the solution's.
            let e = &got - &expected;
            let err = (e.transpose() * &a * &e)[(0, 0)].sqrt();
            let size = (expected.transpose() * &a * &expected)[(0, 0)].sqrt();
            // Rounding bounds what CG attains on systems this ill-conditioned (κ up to ~1e7),
            // relative to the data's scale: the solution's energy norm or that of the prescribed
            // start `x₀`, whose motion into stiff springs dominates the right-hand side; the
            // residual must also have fallen by 1e-7 from `S (b − A x₀)`.
            let x0 = DVector::from_iterator(3 * n, start.iter().flat_map(|v| [v.x, v.y, v.z]));
            let scale = size.max((x0.transpose() * &a * &x0)[(0, 0)].sqrt());
            prop_assert!(err <= 1e-6 * scale.max(1e-300), "error {err:e} of {scale:e}");
            let initial = (&s_full * (&bf - &a * &x0)).amax();
            let residual = (&s_full * (&a * &got - &bf)).amax();
            prop_assert!(residual <= 1e-7 * initial.max(1e-300), "residual {residual:e} of {initial:e}");
        }
    }

    #[test]
    fn stops_at_the_cap_and_refuses_bad_settings() {
        let system = System {
            mass: vec![1.0; 3],
            blocks: vec![
                Block {
                    i: 0,
                    j: 1,
                    u: Vector3::x(),
                    along: 1e4,
                    across: 0.0,
                },
                Block {
                    i: 1,
                    j: 2,
                    u: Vector3::y(),
                    along: 1e4,
                    across: 1.0,
                },
            ],
        };
        let b = vec![Vector3::new(1.0, 2.0, 3.0); 3];
        let mut x = vec![Vector3::zeros(); 3];
        let settings = Settings {
            tolerance: 1e-15,
            max_iterations: 1,
        };
        assert_eq!(
            solve(&system, &[], &b, &mut x, &settings, &mut Work::default()),
            1
        );
        assert!(Settings::default().validate().is_ok());
        for (tolerance, max_iterations, name) in [
            (0.0, 10, "cg_tolerance"),
            (-1e-3, 10, "cg_tolerance"),
            (f64::NAN, 10, "cg_tolerance"),
            (1.0, 10, "cg_tolerance"),
            (1e-3, 0, "cg_max_iterations"),
        ] {
            let bad = Settings {
                tolerance,
                max_iterations,
            };
            assert_eq!(bad.validate().unwrap_err().argument(), name);
        }
    }
}
