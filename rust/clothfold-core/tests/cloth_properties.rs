//! Randomized properties of the cloth simulator's building blocks.

use clothfold_core::cloth::collision::contact::{friction_correction, table_contact};
use clothfold_core::cloth::{
    grid, grid_springs, simulate, Cloth, Grasp, Material, Mesh, Options, Plane, Scene, SpringKind,
    Table,
};
use nalgebra::Vector3;
use proptest::prelude::*;

const TOWEL: Material = Material {
    stretch: 4000.0,
    shear: 60.0,
    bending: 3e-5,
    damping_time: 2e-4,
};

fn options(duration: f64) -> Options {
    Options {
        duration,
        substeps: 4,
        record_positions: true,
        ..Options::default()
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn grid_mass_and_rest_lengths(nx in 2usize..20, ny in 2usize..20, w in 0.05f64..2.0, h in 0.05f64..2.0, rho in 0.05f64..1.0) {
        let (v, t) = grid(w, h, nx, ny, [0.1, -0.2, 0.3], Plane::Xy).unwrap();
        let mesh = Mesh::new(&v, &t, rho).unwrap();
        let total: f64 = mesh.mass.iter().sum();
        prop_assert!((total - rho * w * h).abs() <= 1e-12 * total.max(1.0));
        let springs = grid_springs(&mesh, nx, ny, &TOWEL).unwrap();
        let (dx, dy) = (w / (nx - 1) as f64, h / (ny - 1) as f64);
        for s in springs.iter().filter(|s| s.kind == SpringKind::Structural) {
            prop_assert!((s.rest - dx).abs() < 1e-12 || (s.rest - dy).abs() < 1e-12);
        }
    }

    #[test]
    fn friction_never_adds_slip(sx in -1.0f64..1.0, sy in -1.0f64..1.0, depth in 0.0f64..0.1, mu_k in 0.0f64..1.0, extra in 0.0f64..1.0) {
        let slip = Vector3::new(sx, sy, 0.0);
        let after = slip + friction_correction(slip, depth, mu_k + extra, mu_k);
        prop_assert!(after.norm() <= slip.norm() + 1e-15);
        prop_assert!(after.dot(&slip) >= -1e-15, "friction never reverses the slip");
    }

    #[test]
    fn table_keeps_particles_above_its_top(x in -1.0f64..1.0, y in -1.0f64..1.0, z in -0.5f64..0.5, r in 0.0f64..0.01) {
        let table = Table { top: 0.0, static_friction: 0.5, kinetic_friction: 0.4, extent: None };
        let prev = Vector3::new(0.0, 0.0, 0.1);
        let mut p = Vector3::new(x, y, z);
        table_contact(&table, r, &mut p, &prev);
        prop_assert!(p.z >= r - 1e-15);
    }
}

#[test]
fn random_scenes_are_deterministic_and_stay_above_the_table() {
    let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..5 {
        let n = 4 + (next() * 8.0) as usize;
        let (v, t) = grid(
            0.3 + next() * 0.3,
            0.3,
            n,
            n,
            [0.0, 0.0, 0.2 + next() * 0.2],
            Plane::Xy,
        )
        .unwrap();
        let mesh = Mesh::new(&v, &t, 0.27).unwrap();
        let springs = grid_springs(&mesh, n, n, &TOWEL).unwrap();
        let corner = [v[0], v[1], v[2]];
        let cloth = Cloth {
            mesh,
            springs,
            thickness: 0.004,
        };
        let scene = Scene {
            gravity: [0.0, 0.0, -9.81],
            table: Some(Table {
                top: 0.0,
                static_friction: 0.5,
                kinetic_friction: 0.4,
                extent: None,
            }),
            air: None,
            obstacles: Vec::new(),
            self_collision: true,
        };
        let grasp = Grasp {
            particles: vec![0],
            path: vec![corner],
            rows: 1,
            points: 1,
            start: 0.0,
            release: Some(0.3 + next()),
        };
        let a = simulate(&cloth, &scene, std::slice::from_ref(&grasp), &options(1.5)).unwrap();
        let b = simulate(&cloth, &scene, &[grasp], &options(1.5)).unwrap();
        assert_eq!(a.positions, b.positions);
        let lowest = a
            .positions
            .unwrap()
            .chunks_exact(3)
            .map(|p| p[2])
            .fold(f64::INFINITY, f64::min);
        assert!(lowest >= 0.002 - 1e-12, "{lowest}");
    }
}
