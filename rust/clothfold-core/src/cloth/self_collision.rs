//! Self-collision: particle–triangle repulsion that keeps folded layers a thickness apart.
//!
//! Once per output frame a spatial hash of the triangles' bounding boxes (grown by the thickness
//! and the distance the cloth can travel in a frame) gives the candidate particle–triangle pairs;
//! every substep then projects each close pair apart along the triangle's normal, on the side
//! the particle was on at the start of the substep (so a layer that would cross within a
//! substep is pushed back). A particle never collides with its own triangles or with triangles
//! that touch its mesh neighbours up to two edges away (folds that tight are beyond the
//! bending springs anyway, and on a flat sheet those pairs would only cost time).

use nalgebra::Vector3;

/// Candidate pairs and the exclusion data of self-collision.
pub struct SelfCollision {
    /// Minimum distance kept between a particle and a non-neighbouring triangle (m).
    pub thickness: f64,
    neighbours: Vec<Vec<u32>>,
    pairs: Vec<(u32, u32)>,
    cell: f64,
}

fn key(c: [i64; 3]) -> u64 {
    (c[0].wrapping_mul(73_856_093) ^ c[1].wrapping_mul(19_349_663) ^ c[2].wrapping_mul(83_492_791))
        as u64
}

impl SelfCollision {
    /// Prepares self-collision for `n` particles joined by the mesh `edges`.
    pub fn new(n: usize, edges: &[(usize, usize)], thickness: f64) -> SelfCollision {
        let mut neighbours = vec![Vec::new(); n];
        for &(i, j) in edges {
            neighbours[i].push(j as u32);
            neighbours[j].push(i as u32);
        }
        let ring: Vec<Vec<u32>> = neighbours.clone();
        for (i, nb) in neighbours.iter_mut().enumerate() {
            let first: Vec<u32> = nb.clone();
            for j in first {
                nb.extend(
                    ring[j as usize]
                        .iter()
                        .copied()
                        .filter(|&k| k as usize != i),
                );
            }
            nb.sort_unstable();
            nb.dedup();
        }
        SelfCollision {
            thickness,
            neighbours,
            pairs: Vec::new(),
            cell: 0.0,
        }
    }

    /// Number of candidate pairs found by the last [`SelfCollision::find_pairs`].
    pub fn candidates(&self) -> usize {
        self.pairs.len()
    }

    /// Rebuilds the candidate pairs for positions `x` and velocities `v` over the coming
    /// `dt`: each particle's and triangle's box covers its straight-line motion over `dt`, grown
    /// by half that motion (for acceleration), `slack` and the thickness; boxes are hashed into
    /// cells twice the mean edge (measured fastest on the benchmark scene).
    pub fn find_pairs(
        &mut self,
        x: &[Vector3<f64>],
        v: &[Vector3<f64>],
        triangles: &[[usize; 3]],
        dt: f64,
        slack: f64,
    ) {
        let n = x.len();
        let mut lo = Vec::with_capacity(n);
        let mut hi = Vec::with_capacity(n);
        for i in 0..n {
            let d = v[i] * dt;
            let grow = 0.5 * self.thickness + slack + 0.5 * d.norm();
            let end = x[i] + d;
            lo.push(x[i].inf(&end).add_scalar(-grow));
            hi.push(x[i].sup(&end).add_scalar(grow));
        }
        let mut total = 0.0;
        for t in triangles {
            total += (x[t[0]] - x[t[1]]).norm()
                + (x[t[1]] - x[t[2]]).norm()
                + (x[t[2]] - x[t[0]]).norm();
        }
        self.cell = (2.0 * total / (3.0 * triangles.len().max(1) as f64))
            .max(2.0 * self.thickness)
            .max(1e-6);
        let inv = 1.0 / self.cell;
        let cell_of = |p: &Vector3<f64>| [cell(p.x * inv), cell(p.y * inv), cell(p.z * inv)];
        let mut tri_lo = Vec::with_capacity(triangles.len());
        let mut tri_hi = Vec::with_capacity(triangles.len());
        let mut cells: Vec<u64> = Vec::with_capacity(triangles.len() * 8);
        let mut owner: Vec<u32> = Vec::with_capacity(triangles.len() * 8);
        for (f, t) in triangles.iter().enumerate() {
            let l = lo[t[0]].inf(&lo[t[1]]).inf(&lo[t[2]]);
            let h = hi[t[0]].sup(&hi[t[1]]).sup(&hi[t[2]]);
            let (a, b) = (cell_of(&l), cell_of(&h));
            for cx in a[0]..=b[0] {
                for cy in a[1]..=b[1] {
                    for cz in a[2]..=b[2] {
                        cells.push(key([cx, cy, cz]));
                        owner.push(f as u32);
                    }
                }
            }
            tri_lo.push(l);
            tri_hi.push(h);
        }
        // A dense hash table filled by counting sort (Teschner et al. 2003): bucket b holds
        // the triangles of every cell hashing to b, in triangle order.
        let size = (2 * cells.len()).next_power_of_two().max(16);
        let mask = (size - 1) as u64;
        let mut start = vec![0u32; size + 1];
        for &c in &cells {
            start[(c & mask) as usize + 1] += 1;
        }
        for b in 0..size {
            start[b + 1] += start[b];
        }
        let mut fill = start.clone();
        let mut bucket = vec![0u32; cells.len()];
        for (&c, &f) in cells.iter().zip(&owner) {
            let b = (c & mask) as usize;
            bucket[fill[b] as usize] = f;
            fill[b] += 1;
        }
        self.pairs.clear();
        let mut seen = vec![u32::MAX; triangles.len()];
        let mut found: Vec<u32> = Vec::new();
        let mut near = vec![u32::MAX; n];
        for q in 0..n {
            let (a, b) = (cell_of(&lo[q]), cell_of(&hi[q]));
            found.clear();
            near[q] = q as u32;
            for &k in &self.neighbours[q] {
                near[k as usize] = q as u32;
            }
            for cx in a[0]..=b[0] {
                for cy in a[1]..=b[1] {
                    for cz in a[2]..=b[2] {
                        let k = (key([cx, cy, cz]) & mask) as usize;
                        for &f in &bucket[start[k] as usize..start[k + 1] as usize] {
                            if seen[f as usize] == q as u32 {
                                continue;
                            }
                            seen[f as usize] = q as u32;
                            let (l, h) = (&tri_lo[f as usize], &tri_hi[f as usize]);
                            let t = &triangles[f as usize];
                            if (0..3).all(|d| lo[q][d] <= h[d] && hi[q][d] >= l[d])
                                && t.iter().all(|&v| near[v] != q as u32)
                            {
                                found.push(f);
                            }
                        }
                    }
                }
            }
            found.sort_unstable();
            self.pairs.extend(found.iter().map(|&f| (q as u32, f)));
        }
    }

    /// Projects the candidate pairs apart; returns how many were in contact.
    pub fn project(
        &self,
        triangles: &[[usize; 3]],
        inv_mass: &[f64],
        p: &mut [Vector3<f64>],
        x_prev: &[Vector3<f64>],
    ) -> usize {
        let mut contacts = 0;
        for &(q, f) in &self.pairs {
            let q = q as usize;
            let t = triangles[f as usize];
            let (a, b, c) = (t[0], t[1], t[2]);
            let cross = (p[b] - p[a]).cross(&(p[c] - p[a]));
            let len = cross.norm();
            if len == 0.0 {
                continue;
            }
            let n = cross / len;
            let Some(bary) = barycentric(&p[q], &p[a], &p[b], &p[c]) else {
                continue;
            };
            if bary.iter().any(|&w| !(-0.05..=1.05).contains(&w)) {
                continue;
            }
            let prev_n = (x_prev[b] - x_prev[a]).cross(&(x_prev[c] - x_prev[a]));
            let prev_side = (x_prev[q] - x_prev[a]).dot(&prev_n);
            let sign = if prev_side >= 0.0 { 1.0 } else { -1.0 };
            let s = (p[q] - (p[a] * bary[0] + p[b] * bary[1] + p[c] * bary[2])).dot(&n) * sign;
            if s >= self.thickness {
                continue;
            }
            let ws = [inv_mass[a], inv_mass[b], inv_mass[c]];
            let denom = inv_mass[q]
                + ws[0] * bary[0] * bary[0]
                + ws[1] * bary[1] * bary[1]
                + ws[2] * bary[2] * bary[2];
            if denom == 0.0 {
                continue;
            }
            contacts += 1;
            let lambda = (self.thickness - s) / denom;
            let dir = n * sign;
            p[q] += dir * (lambda * inv_mass[q]);
            for k in 0..3 {
                p[t[k]] -= dir * (lambda * ws[k] * bary[k]);
            }
        }
        contacts
    }
}

/// Barycentric coordinates of the projection of `q` onto the plane of triangle `(a, b, c)`.
pub fn barycentric(
    q: &Vector3<f64>,
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    c: &Vector3<f64>,
) -> Option<[f64; 3]> {
    let (e0, e1, d) = (b - a, c - a, q - a);
    let (d00, d01, d11) = (e0.dot(&e0), e0.dot(&e1), e1.dot(&e1));
    let (d20, d21) = (d.dot(&e0), d.dot(&e1));
    let det = d00 * d11 - d01 * d01;
    if det <= 0.0 {
        return None;
    }
    let v = (d11 * d20 - d01 * d21) / det;
    let w = (d00 * d21 - d01 * d20) / det;
    Some([1.0 - v - w, v, w])
}

/// `floor(v)` as an integer without a libm call (the baseline x86-64 target has no rounding
/// instruction); exact for every finite `v` of magnitude below 2⁶³.
#[inline]
fn cell(v: f64) -> i64 {
    let i = v as i64;
    if (i as f64) > v {
        i - 1
    } else {
        i
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn cell_is_floor() {
        for v in [
            -2.5,
            -2.0,
            -1e-300,
            -0.0,
            0.0,
            0.3,
            1.0,
            7.999,
            -7.999,
            1e12 + 0.5,
            -1e12 - 0.5,
        ] {
            assert_eq!(cell(v), v.floor() as i64, "{v}");
        }
    }

    use super::*;

    #[test]
    fn a_particle_is_held_a_thickness_above_a_triangle_it_falls_onto() {
        let mut p = vec![
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(0.2, 0.2, -0.001),
        ];
        let x_prev = vec![p[0], p[1], p[2], Vector3::new(0.2, 0.2, 0.004)];
        let tris = [[0, 1, 2]];
        let mut sc = SelfCollision::new(4, &[(0, 1), (1, 2), (0, 2)], 0.003);
        sc.find_pairs(&x_prev, &[Vector3::zeros(); 4], &tris, 1.0 / 120.0, 0.01);
        assert_eq!(sc.candidates(), 1);
        let inv = [0.0, 0.0, 0.0, 1.0];
        assert_eq!(sc.project(&tris, &inv, &mut p, &x_prev), 1);
        assert!((p[3].z - 0.003).abs() < 1e-12);
    }

    #[test]
    fn neighbours_are_excluded() {
        let x = vec![
            Vector3::zeros(),
            Vector3::x(),
            Vector3::y(),
            Vector3::new(1.0, 1.0, 0.0),
        ];
        let tris = [[0, 1, 2]];
        let mut sc = SelfCollision::new(4, &[(0, 1), (1, 2), (0, 2), (1, 3)], 0.1);
        sc.find_pairs(&x, &[Vector3::zeros(); 4], &tris, 1.0 / 120.0, 0.0);
        assert_eq!(sc.candidates(), 0);
        let b = barycentric(&Vector3::new(0.25, 0.25, 1.0), &x[0], &x[1], &x[2]).unwrap();
        assert!((b[0] - 0.5).abs() < 1e-12 && (b[1] - 0.25).abs() < 1e-12);
    }
}
