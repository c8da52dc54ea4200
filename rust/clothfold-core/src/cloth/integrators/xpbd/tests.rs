use super::*;
use crate::cloth::model::mesh::{grid, Mesh, Plane};
use crate::cloth::model::springs::{grid_springs, Material};
use crate::cloth::test_rng::uniform;

/// A grid sheet of `nx × ny` particles and its springs.
fn sheet(nx: usize, ny: usize) -> (Mesh, Vec<Spring>) {
    let (v, t) = grid(0.3, 0.2, nx, ny, [0.0; 3], Plane::Xz).unwrap();
    let mesh = Mesh::new(&v, &t, 0.2).unwrap();
    let material = Material {
        stretch: 1000.0,
        shear: 10.0,
        bending: 1e-5,
        damping_time: 1e-4,
    };
    let springs = grid_springs(&mesh, nx, ny, &material).unwrap();
    (mesh, springs)
}

/// The sweep as it was before the level schedule: one spring after the other in the
/// mesh's order.
fn sweep_in_mesh_order(
    springs: &[Spring],
    h: f64,
    w: &[f64],
    p: &mut [Vector3<f64>],
    x_prev: &[Vector3<f64>],
) {
    for s in springs {
        let damping = s.damping / (s.stiffness * h);
        let alpha = 1.0 / (s.stiffness * h * h);
        let r = Record {
            i: s.i as u32,
            j: s.j as u32,
            rest: s.rest,
            damping,
            inv_denominator: inverse_denominator(damping, w[s.i] + w[s.j], alpha),
        };
        project_one(&r, w, p, x_prev);
    }
}

fn bits(x: &[Vector3<f64>]) -> Vec<u64> {
    x.iter()
        .flat_map(|p| p.iter().map(|c| c.to_bits()))
        .collect()
}

#[test]
fn a_level_shares_no_particle_and_shared_particles_keep_the_mesh_order() {
    let mut rand = uniform(0x9e37_79b9_7f4a_7c15);
    for trial in 0..50 {
        let particles = 2 + trial % 17;
        let springs: Vec<Spring> = (0..3 * particles)
            .map(|_| {
                let i = (rand() * particles as f64) as usize;
                let j = (i + 1 + (rand() * (particles - 1) as f64) as usize) % particles;
                Spring {
                    i,
                    j,
                    rest: 0.1,
                    stiffness: 1.0,
                    damping: 0.0,
                    kind: crate::cloth::model::springs::SpringKind::Structural,
                }
            })
            .collect();
        let (order, bounds) = schedule(&springs, particles);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..springs.len()).collect::<Vec<_>>());
        assert_eq!(*bounds.last().unwrap(), springs.len());
        for level in bounds.windows(2) {
            let mut seen = std::collections::HashSet::new();
            for &k in &order[level[0]..level[1]] {
                assert!(seen.insert(springs[k].i), "trial {trial}");
                assert!(seen.insert(springs[k].j), "trial {trial}");
            }
        }
        let mut position = vec![0; springs.len()];
        for (at, &k) in order.iter().enumerate() {
            position[k] = at;
        }
        for a in 0..springs.len() {
            for b in a + 1..springs.len() {
                let (sa, sb) = (&springs[a], &springs[b]);
                if [sa.i, sa.j].iter().any(|q| *q == sb.i || *q == sb.j) {
                    assert!(position[a] < position[b], "trial {trial}: {a} {b}");
                }
            }
        }
    }
}

#[test]
fn the_grid_sweeps_in_four_n_plus_one_levels() {
    let (_, springs) = sheet(64, 64);
    let (_, bounds) = schedule(&springs, 64 * 64);
    assert_eq!(bounds.len() - 1, 4 * 64 + 1);
}

#[test]
fn the_level_sweep_gives_the_mesh_order_sweeps_bits() {
    let mut rand = uniform(0x1234_5678_9abc_def1);
    for (nx, ny) in [(9, 7), (2, 2), (17, 3), (32, 32)] {
        let (mesh, springs) = sheet(nx, ny);
        let h = 1e-3;
        let mut c = Constraints::new(&springs, h);
        let mut w: Vec<f64> = mesh.mass.iter().map(|m| 1.0 / m).collect();
        // Two held particles, one spring between held ones, and a spring of zero length.
        w[0] = 0.0;
        w[1] = 0.0;
        c.set_inverse_masses(&w);
        let x_prev = mesh.rest.clone();
        let mut start: Vec<Vector3<f64>> = x_prev
            .iter()
            .map(|p| p + Vector3::new(rand() - 0.5, rand() - 0.5, rand() - 0.5) * 0.02)
            .collect();
        start[nx] = start[0];
        let (mut a, mut b, mut k) = (start.clone(), start.clone(), start);
        for _ in 0..5 {
            sweep_in_mesh_order(&springs, h, &w, &mut a, &x_prev);
            sweep(&c, &w, &mut b, &x_prev);
            sweep_scalar(&c, &w, &mut k, &x_prev);
        }
        assert_eq!(bits(&a), bits(&b), "{nx} x {ny}");
        assert_eq!(bits(&a), bits(&k), "{nx} x {ny}");
    }
}
