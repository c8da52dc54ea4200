//! The planes of the cloth's triangles as self-collision projects against them: unit normal
//! and barycentric frame per triangle, shared by every pair on that triangle within a substep.

use nalgebra::Vector3;

/// What the projection needs of a triangle `(a, b, c)` at the current positions, whatever the
/// particle: its unit normal and the parts of the barycentric coordinates that depend on the
/// triangle alone.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Plane {
    /// The cross product of the edges is zero (no normal).
    pub(crate) degenerate: bool,
    pub(crate) n: Vector3<f64>,
    e0: Vector3<f64>,
    e1: Vector3<f64>,
    d00: f64,
    d01: f64,
    d11: f64,
    det: f64,
}

impl Plane {
    #[inline(always)]
    pub(crate) fn new(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>) -> Plane {
        let (e0, e1) = (b - a, c - a);
        let cross = e0.cross(&e1);
        let len = cross.norm();
        let (d00, d01, d11) = (e0.dot(&e0), e0.dot(&e1), e1.dot(&e1));
        Plane {
            degenerate: len == 0.0,
            n: cross / len,
            e0,
            e1,
            d00,
            d01,
            d11,
            det: d00 * d11 - d01 * d01,
        }
    }

    /// Barycentric coordinates of the projection of `q` onto the plane (`a`: the first vertex).
    #[inline(always)]
    pub(crate) fn barycentric(&self, q: &Vector3<f64>, a: &Vector3<f64>) -> Option<[f64; 3]> {
        let d = q - a;
        let (d20, d21) = (d.dot(&self.e0), d.dot(&self.e1));
        if self.det <= 0.0 {
            return None;
        }
        let v = (self.d11 * d20 - self.d01 * d21) / self.det;
        let w = (self.d00 * d21 - self.d01 * d20) / self.det;
        Some([1.0 - v - w, v, w])
    }
}

/// Each triangle's [`Plane`], computed at most once per substep and again only after a contact
/// has moved one of its vertices, so that the many pairs sharing a triangle share its work.
#[derive(Default)]
pub(crate) struct PlaneCache {
    /// Each triangle of the pair list: its normal (unnormalised) at the substep's start positions
    /// (the other entries are stale).
    pub(crate) prev: Vec<Vector3<f64>>,
    planes: Vec<Plane>,
    /// A triangle's plane is current when its stamp is `epoch`.
    stamp: Vec<u32>,
    epoch: u32,
    /// The triangles around each particle: `around[start[v]..start[v + 1]]`.
    start: Vec<usize>,
    around: Vec<u32>,
}

impl PlaneCache {
    /// Starts a substep (every plane stale) for `n` particles and `triangles`, with the normals
    /// of the triangles `used` at the substep's start positions `x_prev`.
    pub(crate) fn start(
        &mut self,
        n: usize,
        triangles: &[[usize; 3]],
        used: &[u32],
        x_prev: &[Vector3<f64>],
    ) {
        if self.planes.len() != triangles.len() || self.start.len() != n + 1 {
            self.prev = vec![Vector3::zeros(); triangles.len()];
            self.planes = vec![Plane::default(); triangles.len()];
            self.stamp = vec![0; triangles.len()];
            self.epoch = 0;
            self.start = vec![0; n + 1];
            for t in triangles {
                for &v in t {
                    self.start[v + 1] += 1;
                }
            }
            for v in 0..n {
                self.start[v + 1] += self.start[v];
            }
            let mut fill = self.start.clone();
            self.around = vec![0; self.start[n]];
            for (f, t) in triangles.iter().enumerate() {
                for &v in t {
                    self.around[fill[v]] = f as u32;
                    fill[v] += 1;
                }
            }
        }
        if self.epoch == u32::MAX {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.epoch = 0;
        }
        self.epoch += 1;
        for &f in used {
            let [a, b, c] = triangles[f as usize];
            self.prev[f as usize] = (x_prev[b] - x_prev[a]).cross(&(x_prev[c] - x_prev[a]));
        }
    }

    /// Triangle `f`'s (`t`) plane at positions `p`.
    #[inline(always)]
    pub(crate) fn get(&mut self, f: usize, t: [usize; 3], p: &[Vector3<f64>]) -> Plane {
        if self.stamp[f] != self.epoch {
            self.planes[f] = Plane::new(&p[t[0]], &p[t[1]], &p[t[2]]);
            self.stamp[f] = self.epoch;
        }
        self.planes[f]
    }

    /// Marks stale the planes of every triangle around the `moved` particles.
    pub(crate) fn moved(&mut self, moved: &[usize]) {
        for &v in moved {
            for &f in &self.around[self.start[v]..self.start[v + 1]] {
                self.stamp[f as usize] = self.epoch.wrapping_sub(1);
            }
        }
    }
}

/// Barycentric coordinates of the projection of `q` onto the plane of triangle `(a, b, c)`.
#[inline]
pub fn barycentric(
    q: &Vector3<f64>,
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    c: &Vector3<f64>,
) -> Option<[f64; 3]> {
    Plane::new(a, b, c).barycentric(q, a)
}
