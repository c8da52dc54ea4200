use super::*;
use crate::cloth::test_rng;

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

/// The projection without shared triangle work: each pair on its own, its triangle's planes
/// computed afresh from the current positions.
fn project_uncached(
    thickness: f64,
    pairs: &[(u32, u32)],
    triangles: &[[usize; 3]],
    inv_mass: &[f64],
    p: &mut [Vector3<f64>],
    x_prev: &[Vector3<f64>],
) -> usize {
    let mut planes = PlaneCache::default();
    let mut contacts = 0;
    for pair in pairs {
        planes.start(p.len(), triangles, &[pair.1], x_prev);
        contacts += project_pairs(
            thickness,
            &[*pair],
            triangles,
            &mut planes,
            inv_mass,
            p,
            x_prev,
        );
    }
    contacts
}

#[test]
fn the_projection_with_shared_triangle_work_gives_the_plain_projections_bits() {
    use crate::cloth::model::mesh::{grid, Mesh, Plane as SheetPlane};
    let mut uniform = test_rng::uniform(0x5851_f42d_4c95_7f2d);
    let (nx, ny, thickness) = (12, 9, 0.01);
    let (v, t) = grid(0.2, 0.15, nx, ny, [0.0; 3], SheetPlane::Xy).unwrap();
    let mesh = Mesh::new(&v, &t, 0.2).unwrap();
    let edges: Vec<(usize, usize)> = mesh.edges().iter().map(|(e, _)| (e[0], e[1])).collect();
    let mut contacts = 0;
    for _ in 0..20 {
        // Folded in two along x = 0, the top layer less than a thickness above the bottom
        // one, crumpled a little, some particles crossed through.
        let x_prev: Vec<Vector3<f64>> = mesh
            .rest
            .iter()
            .map(|r| {
                let top = r.x > 0.0;
                let z = if top { 0.004 } else { 0.0 };
                Vector3::new(-r.x.abs(), r.y, z)
                    + Vector3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5) * 0.002
            })
            .collect();
        let p0: Vec<Vector3<f64>> = x_prev
            .iter()
            .map(|x| x + Vector3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5) * 0.006)
            .collect();
        let mut inv: Vec<f64> = mesh.mass.iter().map(|m| 1.0 / m).collect();
        inv[0] = 0.0;
        let mut sc = SelfCollision::new(mesh.len(), &edges, thickness);
        sc.find_pairs(
            &x_prev,
            &vec![Vector3::zeros(); mesh.len()],
            &mesh.triangles,
            1.0 / 120.0,
            0.01,
        );
        assert!(sc.candidates() > 100);
        let (mut a, mut b) = (p0.clone(), p0);
        for _ in 0..3 {
            let ca = sc.project(&mesh.triangles, &inv, &mut a, &x_prev);
            let cb = project_uncached(
                thickness,
                sc.pairs(),
                &mesh.triangles,
                &inv,
                &mut b,
                &x_prev,
            );
            assert_eq!(ca, cb);
            contacts += ca;
        }
        let bits = |x: &[Vector3<f64>]| -> Vec<u64> {
            x.iter()
                .flat_map(|p| p.iter().map(|c| c.to_bits()))
                .collect()
        };
        assert_eq!(bits(&a), bits(&b));
    }
    assert!(contacts > 100, "the layers must touch: {contacts} contacts");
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

/// Every pair whose boxes overlap, by brute force, with the 2-ring exclusion computed by
/// breadth-first search over the edges.
fn brute_force(
    x: &[Vector3<f64>],
    v: &[Vector3<f64>],
    tris: &[[usize; 3]],
    edges: &[(usize, usize)],
    thickness: f64,
    dt: f64,
    slack: f64,
) -> Vec<(u32, u32)> {
    let n = x.len();
    let mut adj = vec![Vec::new(); n];
    for &(i, j) in edges {
        adj[i].push(j);
        adj[j].push(i);
    }
    // The boxes of the motion relative to the mean.
    let xc: Vector3<f64> = x.iter().sum::<Vector3<f64>>() / n as f64;
    let vc: Vector3<f64> = v.iter().sum::<Vector3<f64>>() / n as f64;
    let boxes: Vec<(Vector3<f64>, Vector3<f64>)> = (0..n)
        .map(|i| {
            let d = (v[i] - vc) * dt;
            let g = 0.5 * thickness + slack + 0.5 * d.norm();
            let (a, e) = (x[i] - xc, x[i] - xc + d);
            (a.inf(&e).add_scalar(-g), a.sup(&e).add_scalar(g))
        })
        .collect();
    let mut out = Vec::new();
    for q in 0..n {
        let mut dist = vec![usize::MAX; n];
        dist[q] = 0;
        let mut frontier = vec![q];
        for d in 1..=2 {
            let mut next = Vec::new();
            for &a in &frontier {
                for &b in &adj[a] {
                    if dist[b] == usize::MAX {
                        dist[b] = d;
                        next.push(b);
                    }
                }
            }
            frontier = next;
        }
        for (f, t) in tris.iter().enumerate() {
            if t.iter().any(|&k| dist[k] != usize::MAX) {
                continue;
            }
            let l = boxes[t[0]].0.inf(&boxes[t[1]].0).inf(&boxes[t[2]].0);
            let h = boxes[t[0]].1.sup(&boxes[t[1]].1).sup(&boxes[t[2]].1);
            if overlap(&boxes[q].0, &boxes[q].1, &l, &h) {
                out.push((q as u32, f as u32));
            }
        }
    }
    out
}

#[test]
fn the_reused_pair_list_finds_every_pair_a_brute_force_search_finds() {
    use crate::cloth::model::mesh::{grid, Mesh, Plane};
    let mut uniform = test_rng::uniform(0x9e37_79b9_7f4a_7c15);
    let (nx, ny) = (9, 7);
    let (vtx, tri) = grid(0.4, 0.3, nx, ny, [0.0; 3], Plane::Xy).unwrap();
    let mesh = Mesh::new(&vtx, &tri, 0.2).unwrap();
    let edges: Vec<(usize, usize)> = mesh.edges().iter().map(|(e, _)| (e[0], e[1])).collect();
    let (thickness, dt, slack) = (0.01, 1.0 / 120.0, 0.002);
    let (mut total, mut frames, mut reused) = (0, 0, 0);
    for trial in 0..12 {
        // A sheet folded over a random line at a random height, crumpled by noise, so that
        // layers come within reach of each other.
        let (fold, gap) = (0.05 + 0.3 * uniform(), 0.004 + 0.03 * uniform());
        let mut x: Vec<Vector3<f64>> = mesh
            .rest
            .iter()
            .map(|p| {
                let mut q = *p;
                if q.x > fold - 0.2 {
                    q = Vector3::new(2.0 * (fold - 0.2) - q.x, q.y, gap);
                }
                q + Vector3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5) * 0.01
            })
            .collect();
        let mut v: Vec<Vector3<f64>> = (0..x.len())
            .map(|_| Vector3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5) * 0.4)
            .collect();
        let mut sc = SelfCollision::new(x.len(), &edges, thickness);
        sc.margin = [0.0, 0.25, 0.5, 1.0][trial % 4];
        sc.ahead = [0.0, 1.0, 2.5][trial % 3];
        for _ in 0..25 {
            sc.find_pairs(&x, &v, &mesh.triangles, dt, slack);
            let expected = brute_force(&x, &v, &mesh.triangles, &edges, thickness, dt, slack);
            assert_eq!(sc.pairs(), &expected[..], "trial {trial}");
            total += expected.len();
            frames += 1;
            // Small moves (the list is reused) and now and then a large one (searched afresh).
            let scale = if uniform() < 0.2 { 0.03 } else { 0.002 };
            for (p, w) in x.iter_mut().zip(v.iter_mut()) {
                *w += Vector3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5) * 0.2;
                *p += *w * dt
                    + Vector3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5) * scale;
            }
        }
        reused += 25 - sc.searches();
    }
    assert!(total > 1000, "too few pairs to test anything: {total}");
    assert!(
        reused > frames / 4,
        "the list was hardly reused: {reused} of {frames}"
    );
}
