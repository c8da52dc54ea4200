//! The towel's four edges, found from the rectangle its markers form at frame 0.
//!
//! Follows `docs/conventions.md`: ring order starts at the corner at the minimum of both of the
//! sheet's in-plane axes, runs first along the long side, and the four edges are the runs
//! between consecutive corners, each including both its corners.

use nalgebra::{Matrix3, Point3, Vector3};

use crate::error::{Error, Result};

/// The edge layout of a towel: the ring order of its markers and the ring positions of the
/// corners.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EdgeLayout {
    /// `order[r]` is the input label of the marker at ring position `r`.
    pub order: Vec<usize>,
    /// Ring positions of the four corners, `corners[0] = 0`, increasing.
    pub corners: [usize; 4],
}

impl EdgeLayout {
    /// The ring positions of edge `e` (0..4), from corner `e` to corner `e + 1`, both included.
    pub fn edge(&self, e: usize) -> Vec<usize> {
        let k = self.order.len();
        let start = self.corners[e % 4];
        let end = if e % 4 == 3 {
            k
        } else {
            self.corners[e % 4 + 1]
        };
        (start..=end).map(|r| r % k).collect()
    }
}

/// Checks user-given ring corners: four strictly increasing ring positions, the first 0, the
/// last below `k`.
pub fn check_corners(corners: &[usize], k: usize) -> Result<[usize; 4]> {
    let ok = corners.len() == 4
        && corners[0] == 0
        && corners.windows(2).all(|w| w[0] < w[1])
        && corners[3] < k;
    if !ok {
        return Err(Error::invalid(
            "corners",
            format!(
                "must be 4 increasing ring positions starting at 0 and below {k}, got {corners:?}"
            ),
        ));
    }
    Ok([corners[0], corners[1], corners[2], corners[3]])
}

/// Finds the ring order and corners of a towel's `K ≥ 8` edge markers from one complete frame.
///
/// The points are projected on their best-fit plane, ordered by angle about their centroid
/// (the boundary of a rectangle is star-shaped about its centre), and the four points where
/// the ring turns most sharply are the corners.
///
/// # Errors
/// Fewer than 8 points, non-finite values, or points that do not form a rectangle's outline
/// (collinear, or corners next to each other).
pub fn towel_edges(frame0: &[Point3<f64>]) -> Result<EdgeLayout> {
    let k = frame0.len();
    if k < 8 {
        return Err(Error::invalid(
            "points",
            format!("a towel needs at least 8 edge markers, got {k}"),
        ));
    }
    if let Some(i) = frame0.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
        return Err(Error::NonFinite {
            argument: "points".into(),
            index: 3 * i,
        });
    }
    let centre = frame0.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / k as f64;
    let mut scatter = Matrix3::zeros();
    for p in frame0 {
        let d = p.coords - centre;
        scatter += d * d.transpose();
    }
    let svd = scatter.svd(true, false);
    let u = svd
        .u
        .ok_or_else(|| Error::degenerate("points", "no plane could be fitted"))?;
    let mut axes: Vec<(f64, Vector3<f64>)> = (0..3)
        .map(|i| (svd.singular_values[i], u.column(i).into_owned()))
        .collect();
    axes.sort_by(|a, b| b.0.total_cmp(&a.0));
    if axes[1].0 <= 1e-12 * axes[0].0.max(1e-300) {
        return Err(Error::degenerate("points", "frame 0 markers are collinear"));
    }
    let (a1, a2) = (axes[0].1, axes[1].1);
    let flat: Vec<[f64; 2]> = frame0
        .iter()
        .map(|p| {
            let d = p.coords - centre;
            [d.dot(&a1), d.dot(&a2)]
        })
        .collect();
    let mut cyclic: Vec<usize> = (0..k).collect();
    cyclic.sort_by(|&i, &j| {
        let ai = flat[i][1].atan2(flat[i][0]);
        let aj = flat[j][1].atan2(flat[j][0]);
        ai.total_cmp(&aj)
    });
    // Turning angle at each ring point: 0 on a straight edge, about π/2 at a corner.
    let turning: Vec<f64> = (0..k)
        .map(|i| {
            let p = flat[cyclic[i]];
            let a = flat[cyclic[(i + k - 1) % k]];
            let b = flat[cyclic[(i + 1) % k]];
            let (ux, uy) = (p[0] - a[0], p[1] - a[1]);
            let (vx, vy) = (b[0] - p[0], b[1] - p[1]);
            (ux * vy - uy * vx).atan2(ux * vx + uy * vy).abs()
        })
        .collect();
    let mut by_turn: Vec<usize> = (0..k).collect();
    by_turn.sort_by(|&i, &j| turning[j].total_cmp(&turning[i]));
    let mut corner_pos: Vec<usize> = by_turn[..4].to_vec();
    corner_pos.sort_unstable();
    for w in 0..4 {
        let gap = (corner_pos[(w + 1) % 4] + k - corner_pos[w]) % k;
        if gap < 2 {
            return Err(Error::degenerate(
                "points",
                "frame 0 markers do not outline a rectangle (two corners are neighbours)",
            ));
        }
    }
    let corner_pt = |w: usize| frame0[cyclic[corner_pos[w % 4]]].coords;
    // Sides w: corner w -> corner w + 1 in cyclic order; opposite sides are w and w + 2.
    let side = |w: usize| corner_pt(w + 1) - corner_pt(w);
    let len02 = side(0).norm() + side(2).norm();
    let len13 = side(1).norm() + side(3).norm();
    let (long, short) = if len02 >= len13 { (0, 1) } else { (1, 0) };
    let mut du = (side(long) - side(long + 2)).normalize();
    let mut dv = side(short) - side(short + 2);
    dv = (dv - du * du.dot(&dv)).normalize();
    for d in [&mut du, &mut dv] {
        let i = d.iamax();
        if d[i] < 0.0 {
            *d = -*d;
        }
    }
    let first = (0..4)
        .min_by(|&a, &b| {
            let sa =
                (corner_pt(a) - centre).dot(&du) * len13 + (corner_pt(a) - centre).dot(&dv) * len02;
            let sb =
                (corner_pt(b) - centre).dot(&du) * len13 + (corner_pt(b) - centre).dot(&dv) * len02;
            sa.total_cmp(&sb)
        })
        .unwrap_or(0);
    // Walk towards the neighbouring corner that lies further along the long axis.
    let next_u = (corner_pt(first + 1) - corner_pt(first)).dot(&du);
    let prev_u = (corner_pt(first + 3) - corner_pt(first)).dot(&du);
    let forward = next_u >= prev_u;
    let start = corner_pos[first];
    let order: Vec<usize> = (0..k)
        .map(|r| {
            let c = if forward {
                (start + r) % k
            } else {
                (start + k - r) % k
            };
            cyclic[c]
        })
        .collect();
    let mut corners: Vec<usize> = corner_pos
        .iter()
        .map(|&c| {
            if forward {
                (c + k - start) % k
            } else {
                (start + k - c) % k
            }
        })
        .collect();
    corners.sort_unstable();
    Ok(EdgeLayout {
        order,
        corners: [corners[0], corners[1], corners[2], corners[3]],
    })
}

#[cfg(test)]
pub(crate) mod tests_support {
    use nalgebra::Point3;

    /// The default towel's ring (0.9 × 0.5 m, 9 and 5 spacings) in the xy plane.
    pub fn ring() -> Vec<Point3<f64>> {
        let c = [[0.0, 0.0], [0.9, 0.0], [0.9, 0.5], [0.0, 0.5], [0.0, 0.0]];
        let n = [9, 5, 9, 5];
        let mut out = Vec::new();
        for e in 0..4 {
            for i in 0..n[e] {
                let f = i as f64 / n[e] as f64;
                let x = c[e][0] + f * (c[e + 1][0] - c[e][0]);
                let y = c[e][1] + f * (c[e + 1][1] - c[e][1]);
                out.push(Point3::new(x, y, 0.05 * (3.0 * x).sin()));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::tests_support::ring;
    use super::*;

    #[test]
    fn recovers_the_ring_of_a_shuffled_towel() {
        let r = ring();
        let shuffle: Vec<usize> = (0..28).map(|i| (i * 11 + 5) % 28).collect();
        let pts: Vec<Point3<f64>> = shuffle.iter().map(|&i| r[i]).collect();
        let layout = towel_edges(&pts).unwrap();
        assert_eq!(layout.corners, [0, 9, 14, 23]);
        let ring_of: Vec<usize> = layout.order.iter().map(|&l| shuffle[l]).collect();
        assert_eq!(ring_of, (0..28).collect::<Vec<_>>());
        assert_eq!(layout.edge(3), vec![23, 24, 25, 26, 27, 0]);
    }

    #[test]
    fn hanging_towel_in_a_vertical_plane() {
        // Rotate the towel so it hangs in the xz plane (long side along x, short along -z).
        let pts: Vec<Point3<f64>> = ring()
            .iter()
            .map(|p| Point3::new(p.x, p.z, 1.2 - p.y))
            .collect();
        let layout = towel_edges(&pts).unwrap();
        assert_eq!(layout.corners, [0, 9, 14, 23]);
        // Corner 0 is at minimum x and minimum z (both in-plane axes point to +x, +z).
        let c0 = pts[layout.order[0]];
        assert!(c0.x.abs() < 1e-12 && (c0.z - 0.7).abs() < 1e-12);
    }

    #[test]
    fn collinear_points_are_rejected() {
        let pts: Vec<Point3<f64>> = (0..10).map(|i| Point3::new(i as f64, 0.0, 0.0)).collect();
        assert!(towel_edges(&pts).is_err());
    }
}
