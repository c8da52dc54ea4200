//! The benchmark towel of `benches/sim_bench.py` run from Rust, for profiling the simulator
//! without Python: `cargo run --release --example towel_profile -- N SUBSTEPS [DURATION]`.
//! Prints the CPU seconds per simulated second of this thread, the largest structural strain,
//! the deepest point below the ground (negative: above it) and a digest of every recorded
//! position's bits, which changes with any change to the output.

use clothfold_core::cloth::{
    grid, grid_springs, simulate, Air, Cloth, Grasp, Material, Mesh, Options, Plane, Scene, Table,
};

/// CPU time of this thread (s), from the scheduler's own accounting.
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(64);
    let substeps: usize = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(10);
    let duration: f64 = args.get(3).and_then(|a| a.parse().ok()).unwrap_or(5.0);
    let (side, mass, height) = (0.5, 0.05, 0.4);
    let (v, t) = grid(side, side, n, n, [0.0, 0.0, height], Plane::Xy).unwrap();
    let mesh = Mesh::new(&v, &t, mass / (side * side)).unwrap();
    let towel = Material {
        stretch: 4000.0,
        shear: 60.0,
        bending: 3e-5,
        damping_time: 2e-4,
    };
    let springs = grid_springs(&mesh, n, n, &towel).unwrap();
    let corner = |i: usize| Grasp {
        particles: vec![i],
        path: vec![[mesh.rest[i].x, mesh.rest[i].y, mesh.rest[i].z]],
        rows: 1,
        points: 1,
        start: 0.0,
        release: None,
    };
    let grasps = vec![corner(0), corner(n - 1)];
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
            kinetic_friction: 0.5,
            extent: None,
        }),
        air: Some(Air {
            density: 1.2,
            drag: 1.2,
            lift: 0.0,
            velocity: vec![[0.0; 3]],
        }),
        obstacles: Vec::new(),
        self_collision: true,
    };
    let options = Options {
        duration,
        substeps,
        record_positions: true,
        ..Options::default()
    };
    let start = cpu_seconds();
    let out = simulate(&cloth, &scene, &grasps, &options).unwrap();
    let cpu = cpu_seconds() - start;
    let pos = out.positions.unwrap_or_default();
    let depth = -pos
        .chunks_exact(3)
        .map(|p| p[2])
        .fold(f64::INFINITY, f64::min);
    let digest = pos.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, v| {
        (h ^ v.to_bits()).wrapping_mul(0x0100_0000_01b3)
    });
    println!(
        "n={n} substeps={substeps} cpu/s={:.4} strain={:.4} depth={depth:.4} digest={digest:016x}",
        cpu / duration,
        out.stats.max_strain
    );
}
