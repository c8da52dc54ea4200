//! Line of sight from markers to cameras through a triangle mesh (the cloth occluding its own
//! markers in a simulated optical capture).

use rayon::prelude::*;

use crate::error::{Error, Result};

/// Distance along `dir` (unit) from `origin` to triangle `(a, b, c)`, if the ray hits it
/// (Möller–Trumbore).
fn ray_triangle(
    origin: [f64; 3],
    dir: [f64; 3],
    a: [f64; 3],
    b: [f64; 3],
    c: [f64; 3],
) -> Option<f64> {
    let sub = |p: [f64; 3], q: [f64; 3]| [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
    let cross = |p: [f64; 3], q: [f64; 3]| {
        [
            p[1] * q[2] - p[2] * q[1],
            p[2] * q[0] - p[0] * q[2],
            p[0] * q[1] - p[1] * q[0],
        ]
    };
    let dot = |p: [f64; 3], q: [f64; 3]| p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
    let (e1, e2) = (sub(b, a), sub(c, a));
    let p = cross(dir, e2);
    let det = dot(e1, p);
    if det.abs() < 1e-14 {
        return None;
    }
    let inv = 1.0 / det;
    let s = sub(origin, a);
    let u = dot(s, p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = cross(s, e1);
    let v = dot(dir, q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    Some(dot(e2, q) * inv)
}

/// For every frame, marker and camera of `cameras (C, 3)`, whether the camera sees the marker: the segment
/// from marker to camera crosses no triangle of that frame's mesh farther than `clearance` from
/// the marker (hits nearer are the cloth the marker sits on). `markers (T, K, 3)`,
/// `vertices (T, N, 3)`, `triangles (F, 3)`; returns a `(T, K, C)` mask. Frames run in parallel.
///
/// # Errors
/// Mismatched lengths, a triangle index out of range, a negative clearance.
#[allow(clippy::too_many_arguments)]
pub fn visible_cameras(
    markers: &[f64],
    frames: usize,
    k: usize,
    cameras: &[f64],
    vertices: &[f64],
    n_vertices: usize,
    triangles: &[usize],
    clearance: f64,
) -> Result<Vec<bool>> {
    if markers.len() != frames * k * 3 {
        return Err(Error::shape(
            "markers",
            format!("({frames}, {k}, 3)"),
            format!("{} values", markers.len()),
        ));
    }
    if vertices.len() != frames * n_vertices * 3 {
        return Err(Error::shape(
            "vertices",
            format!("({frames}, {n_vertices}, 3)"),
            format!("{} values", vertices.len()),
        ));
    }
    if !cameras.len().is_multiple_of(3) || !triangles.len().is_multiple_of(3) {
        return Err(Error::shape(
            "cameras",
            "(C, 3) and triangles (F, 3)",
            "a length not divisible by 3",
        ));
    }
    if let Some(&i) = triangles.iter().find(|&&i| i >= n_vertices) {
        return Err(Error::invalid(
            "triangles",
            format!("vertex index {i} out of range for {n_vertices} vertices"),
        ));
    }
    if clearance.is_nan() || clearance < 0.0 {
        return Err(Error::invalid(
            "clearance",
            format!("must be >= 0, got {clearance}"),
        ));
    }
    let n_cam = cameras.len() / 3;
    let out: Vec<Vec<bool>> = (0..frames)
        .into_par_iter()
        .map(|t| {
            let vx = &vertices[t * n_vertices * 3..(t + 1) * n_vertices * 3];
            let vert = |i: usize| [vx[3 * i], vx[3 * i + 1], vx[3 * i + 2]];
            (0..k)
                .flat_map(|m| {
                    let o = (t * k + m) * 3;
                    let origin = [markers[o], markers[o + 1], markers[o + 2]];
                    (0..n_cam)
                        .map(|c| {
                            let cam = [cameras[3 * c], cameras[3 * c + 1], cameras[3 * c + 2]];
                            let d = [cam[0] - origin[0], cam[1] - origin[1], cam[2] - origin[2]];
                            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                            let dir = [d[0] / len, d[1] / len, d[2] / len];
                            !triangles.chunks_exact(3).any(|f| {
                                ray_triangle(origin, dir, vert(f[0]), vert(f[1]), vert(f[2]))
                                    .is_some_and(|h| h > clearance && h < len)
                            })
                        })
                        .collect::<Vec<bool>>()
                })
                .collect()
        })
        .collect();
    Ok(out.concat())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sheet_between_marker_and_camera_blocks_it() {
        // A unit square at z = 1 (two triangles); cameras above and to the side at z = 0.
        let verts = [0.0, 0.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 1.0, 1.0];
        let tris = [0, 1, 2, 0, 2, 3];
        let cams = [0.5, 0.5, 3.0, 5.0, 0.5, 0.0];
        let marker = [0.5, 0.5, 0.0];
        let n = visible_cameras(&marker, 1, 1, &cams, &verts, 4, &tris, 0.01).unwrap();
        assert_eq!(n, vec![false, true]);
        // A marker on the sheet itself is not hidden by it.
        let on = [0.5, 0.5, 1.0];
        let n = visible_cameras(&on, 1, 1, &cams, &verts, 4, &tris, 0.01).unwrap();
        assert_eq!(n, vec![true, true]);
        assert!(visible_cameras(&on, 1, 1, &cams, &verts, 4, &[0, 1, 9], 0.01).is_err());
    }
}
