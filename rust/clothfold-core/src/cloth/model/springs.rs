//! Structural, shear and bending springs built from the mesh, with stiffness from the material.

use std::collections::HashMap;

use crate::cloth::model::mesh::Mesh;
use crate::error::{Error, Result};

/// What a spring models.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpringKind {
    /// Along the weave (a grid line, or any triangle edge of a general mesh): resists stretch.
    Structural,
    /// Across a quad's diagonal: resists in-plane shear.
    Shear,
    /// Across an interior edge, between the two opposite vertices: resists bending.
    Bending,
}

impl SpringKind {
    /// The kind's code as the bindings pass it (0 structural, 1 shear, 2 bending).
    pub fn code(self) -> i64 {
        match self {
            SpringKind::Structural => 0,
            SpringKind::Shear => 1,
            SpringKind::Bending => 2,
        }
    }
}

/// A linear spring between two particles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spring {
    /// First particle.
    pub i: usize,
    /// Second particle.
    pub j: usize,
    /// Rest length (m).
    pub rest: f64,
    /// Stiffness (N/m).
    pub stiffness: f64,
    /// Damping coefficient along the spring (N s/m).
    pub damping: f64,
    /// What it models.
    pub kind: SpringKind,
}

/// The sheet's elastic material in continuum units, mapped onto springs by [`mesh_springs`] and
/// [`grid_springs`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Membrane stretch stiffness: force per unit width per unit strain (N/m).
    pub stretch: f64,
    /// Membrane shear stiffness (N/m).
    pub shear: f64,
    /// Bending rigidity (N m): bending moment per unit width per unit curvature.
    pub bending: f64,
    /// Spring damping as a relaxation time: each spring's damping coefficient is
    /// `damping_time × stiffness` (s).
    pub damping_time: f64,
}

impl Material {
    /// Checks that every parameter is finite and non-negative, stretch positive.
    pub fn validate(&self) -> Result<()> {
        let fields = [
            ("stretch", self.stretch),
            ("shear", self.shear),
            ("bending", self.bending),
            ("damping_time", self.damping_time),
        ];
        for (name, v) in fields {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(
                    name,
                    format!("must be finite and >= 0, got {v}"),
                ));
            }
        }
        if self.stretch == 0.0 {
            return Err(Error::invalid("stretch", "must be > 0"));
        }
        Ok(())
    }
}

fn spring(mesh: &Mesh, i: usize, j: usize, k: f64, tau: f64, kind: SpringKind) -> Spring {
    Spring {
        i,
        j,
        rest: (mesh.rest[i] - mesh.rest[j]).norm(),
        stiffness: k,
        damping: tau * k,
        kind,
    }
}

/// The area of the triangles sharing each edge, keyed by the sorted edge.
fn edge_areas(mesh: &Mesh) -> HashMap<[usize; 2], f64> {
    let mut out = HashMap::new();
    for (t, &area) in mesh.triangles.iter().zip(&mesh.triangle_area) {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *out.entry([a.min(b), a.max(b)]).or_insert(0.0) += area;
        }
    }
    out
}

/// Springs of a general triangle mesh: every triangle edge is structural, with stiffness
/// `stretch × A / L²` (A: the area of the triangles sharing it, L: its rest length, which gives
/// a square grid's line springs exactly `stretch`); every interior edge adds a bending spring
/// between its two opposite vertices with stiffness `bending × A / L⁴`. Shear is carried by the
/// triangles' own edges.
pub fn mesh_springs(mesh: &Mesh, material: &Material) -> Result<Vec<Spring>> {
    material.validate()?;
    let areas = edge_areas(mesh);
    let tau = material.damping_time;
    let mut out = Vec::new();
    for (e, opposite) in mesh.edges() {
        let a = areas[&e];
        let l = (mesh.rest[e[0]] - mesh.rest[e[1]]).norm();
        out.push(spring(
            mesh,
            e[0],
            e[1],
            material.stretch * a / (l * l),
            tau,
            SpringKind::Structural,
        ));
        if let [c, d] = opposite[..] {
            let lb = (mesh.rest[c] - mesh.rest[d]).norm();
            if lb > 0.0 && material.bending > 0.0 {
                out.push(spring(
                    mesh,
                    c.min(d),
                    c.max(d),
                    material.bending * a / lb.powi(4),
                    tau,
                    SpringKind::Bending,
                ));
            }
        }
    }
    Ok(out)
}

/// Springs of an `nx × ny` grid sheet (Provot's layout): structural springs along the grid lines
/// (stiffness `stretch × A / L²` as in [`mesh_springs`]), shear springs along both diagonals of
/// every quad (`shear × A_quad / (2 L²)` each) and bending springs skipping one particle along
/// the grid lines (`bending × A / L⁴`, A the area they span).
pub fn grid_springs(mesh: &Mesh, nx: usize, ny: usize, material: &Material) -> Result<Vec<Spring>> {
    material.validate()?;
    if nx * ny != mesh.len() {
        return Err(Error::invalid(
            "nx",
            format!(
                "nx × ny = {} but the mesh has {} particles",
                nx * ny,
                mesh.len()
            ),
        ));
    }
    let areas = edge_areas(mesh);
    let tau = material.damping_time;
    let id = |i: usize, j: usize| i + nx * j;
    let mut out = Vec::new();
    let line = |a: usize, b: usize, out: &mut Vec<Spring>| {
        let e = [a.min(b), a.max(b)];
        let area = areas.get(&e).copied().unwrap_or(0.0);
        let l = (mesh.rest[a] - mesh.rest[b]).norm();
        out.push(spring(
            mesh,
            e[0],
            e[1],
            material.stretch * area / (l * l),
            tau,
            SpringKind::Structural,
        ));
    };
    for j in 0..ny {
        for i in 0..nx {
            if i + 1 < nx {
                line(id(i, j), id(i + 1, j), &mut out);
            }
            if j + 1 < ny {
                line(id(i, j), id(i, j + 1), &mut out);
            }
        }
    }
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let quad = (mesh.rest[id(i + 1, j)] - mesh.rest[id(i, j)])
                .cross(&(mesh.rest[id(i, j + 1)] - mesh.rest[id(i, j)]))
                .norm();
            for (a, b) in [(id(i, j), id(i + 1, j + 1)), (id(i + 1, j), id(i, j + 1))] {
                let l = (mesh.rest[a] - mesh.rest[b]).norm();
                let k = material.shear * quad / (2.0 * l * l);
                if k > 0.0 {
                    out.push(spring(mesh, a, b, k, tau, SpringKind::Shear));
                }
            }
        }
    }
    if material.bending > 0.0 {
        for j in 0..ny {
            for i in 0..nx {
                if i + 2 < nx {
                    let (a, b) = (id(i, j), id(i + 2, j));
                    let l = (mesh.rest[a] - mesh.rest[b]).norm();
                    let w = span(mesh, nx, ny, i, j, true);
                    out.push(spring(
                        mesh,
                        a,
                        b,
                        material.bending * l * w / l.powi(4),
                        tau,
                        SpringKind::Bending,
                    ));
                }
                if j + 2 < ny {
                    let (a, b) = (id(i, j), id(i, j + 2));
                    let l = (mesh.rest[a] - mesh.rest[b]).norm();
                    let w = span(mesh, nx, ny, i, j, false);
                    out.push(spring(
                        mesh,
                        a,
                        b,
                        material.bending * l * w / l.powi(4),
                        tau,
                        SpringKind::Bending,
                    ));
                }
            }
        }
    }
    Ok(out)
}

/// The width of sheet a bending spring along a grid line stands for: the grid spacing across it,
/// halved on the sheet's border.
fn span(mesh: &Mesh, nx: usize, ny: usize, i: usize, j: usize, along_x: bool) -> f64 {
    let id = |i: usize, j: usize| i + nx * j;
    if along_x {
        let step = if j + 1 < ny {
            (mesh.rest[id(i, j + 1)] - mesh.rest[id(i, j)]).norm()
        } else {
            (mesh.rest[id(i, j)] - mesh.rest[id(i, j - 1)]).norm()
        };
        if j == 0 || j + 1 == ny {
            0.5 * step
        } else {
            step
        }
    } else {
        let step = if i + 1 < nx {
            (mesh.rest[id(i + 1, j)] - mesh.rest[id(i, j)]).norm()
        } else {
            (mesh.rest[id(i, j)] - mesh.rest[id(i - 1, j)]).norm()
        };
        if i == 0 || i + 1 == nx {
            0.5 * step
        } else {
            step
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cloth::model::mesh::{grid, Plane};

    const M: Material = Material {
        stretch: 1000.0,
        shear: 100.0,
        bending: 1e-5,
        damping_time: 1e-3,
    };

    #[test]
    fn grid_counts_and_interior_stiffness() {
        let (v, t) = grid(0.4, 0.3, 5, 4, [0.0; 3], Plane::Xy).unwrap();
        let mesh = Mesh::new(&v, &t, 0.2).unwrap();
        let s = grid_springs(&mesh, 5, 4, &M).unwrap();
        let count = |k| s.iter().filter(|x| x.kind == k).count();
        assert_eq!(count(SpringKind::Structural), 4 * 4 + 5 * 3);
        assert_eq!(count(SpringKind::Shear), 2 * 4 * 3);
        assert_eq!(count(SpringKind::Bending), 3 * 4 + 5 * 2);
        // An interior x-line spring of a 0.1 × 0.1 grid carries exactly `stretch`.
        let inner = s.iter().find(|x| x.i == 6 && x.j == 7).unwrap();
        assert!((inner.stiffness - 1000.0).abs() < 1e-9);
        assert!((inner.damping - 1.0).abs() < 1e-12);
        // A border spring carries half.
        let border = s.iter().find(|x| x.i == 0 && x.j == 1).unwrap();
        assert!((border.stiffness - 500.0).abs() < 1e-9);
    }

    #[test]
    fn mesh_springs_cover_every_edge() {
        let (v, t) = grid(1.0, 1.0, 3, 3, [0.0; 3], Plane::Xy).unwrap();
        let mesh = Mesh::new(&v, &t, 0.2).unwrap();
        let s = mesh_springs(&mesh, &M).unwrap();
        assert_eq!(
            s.iter()
                .filter(|x| x.kind == SpringKind::Structural)
                .count(),
            16
        );
        assert_eq!(
            s.iter().filter(|x| x.kind == SpringKind::Bending).count(),
            8
        );
        assert!(s.iter().all(|x| x.rest > 0.0 && x.stiffness > 0.0));
    }

    #[test]
    fn bad_material_names_the_field() {
        let (v, t) = grid(1.0, 1.0, 3, 3, [0.0; 3], Plane::Xy).unwrap();
        let mesh = Mesh::new(&v, &t, 0.2).unwrap();
        let bad = Material { shear: -1.0, ..M };
        assert_eq!(mesh_springs(&mesh, &bad).unwrap_err().argument(), "shear");
    }
}
