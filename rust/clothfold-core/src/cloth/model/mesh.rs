//! The cloth's triangle mesh: rest positions, triangles and particle masses from areal density.

use nalgebra::Vector3;

use crate::error::{Error, Result};
use crate::validate::finite;

/// A triangulated sheet at rest. Each particle carries a third of the mass of every triangle it
/// belongs to, so the total mass is `areal_density × area`.
#[derive(Debug, Clone)]
pub struct Mesh {
    /// Rest positions of the particles.
    pub rest: Vec<Vector3<f64>>,
    /// Triangles as particle indices, counter-clockwise seen from the sheet's normal.
    pub triangles: Vec<[usize; 3]>,
    /// Mass of each particle (kg).
    pub mass: Vec<f64>,
    /// Rest area of each triangle (m²).
    pub triangle_area: Vec<f64>,
}

impl Mesh {
    /// Builds a mesh from flat `(N, 3)` vertices and `(F, 3)` triangle indices.
    ///
    /// Fails on non-finite vertices, indices out of range, repeated indices in a triangle,
    /// zero-area triangles, particles that belong to no triangle and a non-positive density.
    pub fn new(vertices: &[f64], triangles: &[usize], areal_density: f64) -> Result<Mesh> {
        if !vertices.len().is_multiple_of(3) || vertices.is_empty() {
            return Err(Error::shape(
                "vertices",
                "(N, 3) with N >= 3",
                format!("{} values", vertices.len()),
            ));
        }
        finite("vertices", vertices)?;
        if !triangles.len().is_multiple_of(3) || triangles.is_empty() {
            return Err(Error::shape(
                "triangles",
                "(F, 3) with F >= 1",
                format!("{} values", triangles.len()),
            ));
        }
        if !(areal_density.is_finite() && areal_density > 0.0) {
            return Err(Error::invalid(
                "mass",
                format!("must be positive and finite, got areal density {areal_density}"),
            ));
        }
        let rest: Vec<Vector3<f64>> = vertices
            .chunks_exact(3)
            .map(|c| Vector3::new(c[0], c[1], c[2]))
            .collect();
        let n = rest.len();
        let mut tris = Vec::with_capacity(triangles.len() / 3);
        let mut mass = vec![0.0; n];
        let mut triangle_area = Vec::with_capacity(triangles.len() / 3);
        let scale = rest.iter().map(|p| p.norm()).fold(1.0, f64::max);
        for (f, t) in triangles.chunks_exact(3).enumerate() {
            let t = [t[0], t[1], t[2]];
            if let Some(&bad) = t.iter().find(|&&i| i >= n) {
                return Err(Error::invalid(
                    "triangles",
                    format!("triangle {f} refers to particle {bad}, but there are {n}"),
                ));
            }
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                return Err(Error::degenerate(
                    "triangles",
                    format!("triangle {f} repeats a particle: {t:?}"),
                ));
            }
            let area = 0.5
                * (rest[t[1]] - rest[t[0]])
                    .cross(&(rest[t[2]] - rest[t[0]]))
                    .norm();
            if area <= 1e-14 * scale * scale {
                return Err(Error::degenerate(
                    "triangles",
                    format!("triangle {f} has zero area"),
                ));
            }
            for &i in &t {
                mass[i] += areal_density * area / 3.0;
            }
            triangle_area.push(area);
            tris.push(t);
        }
        if let Some(i) = mass.iter().position(|&m| m == 0.0) {
            return Err(Error::invalid(
                "triangles",
                format!("particle {i} belongs to no triangle"),
            ));
        }
        Ok(Mesh {
            rest,
            triangles: tris,
            mass,
            triangle_area,
        })
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.rest.len()
    }

    /// Whether the mesh has no particles (never true for a built mesh).
    pub fn is_empty(&self) -> bool {
        self.rest.is_empty()
    }

    /// Total rest area (m²).
    pub fn area(&self) -> f64 {
        self.triangle_area.iter().sum()
    }

    /// The undirected edges of the triangles, each once, sorted, with the opposite vertex of
    /// each adjacent triangle (one for a boundary edge, two for an interior edge).
    pub fn edges(&self) -> Vec<([usize; 2], Vec<usize>)> {
        let mut all: Vec<([usize; 2], usize)> = Vec::with_capacity(self.triangles.len() * 3);
        for t in &self.triangles {
            for k in 0..3 {
                let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
                all.push(([a.min(b), a.max(b)], c));
            }
        }
        all.sort_unstable();
        let mut out: Vec<([usize; 2], Vec<usize>)> = Vec::new();
        for (e, c) in all {
            match out.last_mut() {
                Some((last, opp)) if *last == e => opp.push(c),
                _ => out.push((e, vec![c])),
            }
        }
        out
    }
}

/// The two in-plane axes of a grid sheet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plane {
    /// First axis x, second y (normal +z).
    Xy,
    /// First axis x, second z (normal −y).
    Xz,
    /// First axis y, second z (normal +x).
    Yz,
}

impl Plane {
    /// Parses `"xy"`, `"xz"` or `"yz"`.
    pub fn parse(name: &str) -> Result<Plane> {
        match name {
            "xy" => Ok(Plane::Xy),
            "xz" => Ok(Plane::Xz),
            "yz" => Ok(Plane::Yz),
            other => Err(Error::invalid(
                "plane",
                format!("must be 'xy', 'xz' or 'yz', got {other:?}"),
            )),
        }
    }

    fn axes(self) -> (Vector3<f64>, Vector3<f64>) {
        let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
        match self {
            Plane::Xy => (x, y),
            Plane::Xz => (x, z),
            Plane::Yz => (y, z),
        }
    }
}

/// A `width × height` sheet of `nx × ny` particles centred on `origin`: particle `i + nx j` sits
/// at `origin + (i dx − width/2) a + (j dy − height/2) b` for the plane's axes `a`, `b`.
/// Returns flat vertices `(nx ny, 3)` and triangles `(2 (nx−1)(ny−1), 3)`, each quad split
/// along alternating diagonals so the sheet has no preferred shear direction.
pub fn grid(
    width: f64,
    height: f64,
    nx: usize,
    ny: usize,
    origin: [f64; 3],
    plane: Plane,
) -> Result<(Vec<f64>, Vec<usize>)> {
    for (name, v) in [("width", width), ("height", height)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::invalid(
                name,
                format!("must be positive and finite, got {v}"),
            ));
        }
    }
    for (name, v) in [("nx", nx), ("ny", ny)] {
        if v < 2 {
            return Err(Error::invalid(name, format!("must be >= 2, got {v}")));
        }
    }
    // Six triangle indices per grid cell: the largest array, checked before allocation.
    crate::validate::elements("nx", nx.saturating_mul(ny), 6)?;
    finite("origin", &origin)?;
    let (a, b) = plane.axes();
    let o = Vector3::from(origin);
    let (dx, dy) = (width / (nx - 1) as f64, height / (ny - 1) as f64);
    let mut vertices = Vec::with_capacity(3 * nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let p = o + a * (i as f64 * dx - 0.5 * width) + b * (j as f64 * dy - 0.5 * height);
            vertices.extend_from_slice(&[p.x, p.y, p.z]);
        }
    }
    let mut triangles = Vec::with_capacity(6 * (nx - 1) * (ny - 1));
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let (p00, p10) = (i + nx * j, i + 1 + nx * j);
            let (p01, p11) = (i + nx * (j + 1), i + 1 + nx * (j + 1));
            if (i + j) % 2 == 0 {
                triangles.extend_from_slice(&[p00, p10, p11, p00, p11, p01]);
            } else {
                triangles.extend_from_slice(&[p00, p10, p01, p10, p11, p01]);
            }
        }
    }
    Ok((vertices, triangles))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_mass_sums_to_density_times_area() {
        let (v, t) = grid(0.9, 0.5, 10, 6, [0.0, 0.0, 1.0], Plane::Xy).unwrap();
        let m = Mesh::new(&v, &t, 0.3).unwrap();
        let total: f64 = m.mass.iter().sum();
        assert!((total - 0.3 * 0.45).abs() < 1e-12);
        assert!((m.area() - 0.45).abs() < 1e-12);
        assert_eq!(m.len(), 60);
        let n = (m.rest[1] - m.rest[0]).cross(&(m.rest[10] - m.rest[0]));
        assert!(n.z > 0.0);
    }

    #[test]
    fn bad_meshes_are_rejected_with_the_argument() {
        let v = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 2.0, 0.0, 0.0];
        assert_eq!(
            Mesh::new(&v, &[0, 1, 2], 1.0).unwrap_err().argument(),
            "triangles"
        );
        let v = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
        assert_eq!(
            Mesh::new(&v, &[0, 1, 3], 1.0).unwrap_err().argument(),
            "triangles"
        );
        assert_eq!(
            Mesh::new(&v, &[0, 1, 2], -1.0).unwrap_err().argument(),
            "mass"
        );
        let mut w = v;
        w[4] = f64::NAN;
        assert_eq!(
            Mesh::new(&w, &[0, 1, 2], 1.0).unwrap_err().argument(),
            "vertices"
        );
    }

    #[test]
    fn interior_edges_have_two_opposite_vertices() {
        let (v, t) = grid(1.0, 1.0, 3, 3, [0.0; 3], Plane::Xz).unwrap();
        let m = Mesh::new(&v, &t, 1.0).unwrap();
        let edges = m.edges();
        assert_eq!(edges.len(), 16);
        assert_eq!(edges.iter().filter(|(_, o)| o.len() == 2).count(), 8);
    }
}
