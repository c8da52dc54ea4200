//! Registration benchmarks: one 28-marker ICP, the 80-frame reward, large clouds.
//!
//! Single-threaded figures need `RAYON_NUM_THREADS=1` only for the batch bench; the others run
//! on the calling thread.

use clothfold_core::registration::{
    icp, min_error, ring_permutations, ErrorMethod, IcpOptions, Restarts, Rigid,
};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::{Point3, Rotation3, Vector3};
use std::hint::black_box;

/// Deterministic uniform numbers in [0, 1).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.next().max(1e-300), self.next());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// 28 markers of a 0.9 × 0.5 m towel folded up at `fold` of its height by `angle`.
fn folded_towel(fold: f64, angle: f64) -> Vec<Point3<f64>> {
    let corners = [(0.0, 0.0), (0.9, 0.0), (0.9, 0.5), (0.0, 0.5), (0.0, 0.0)];
    let per = [9usize, 5, 9, 5];
    let y0 = fold * 0.5;
    (0..4)
        .flat_map(|e| {
            (0..per[e]).map(move |k| {
                let f = k as f64 / per[e] as f64;
                let (a, b) = (corners[e], corners[e + 1]);
                let (x, y) = (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1));
                if y > y0 {
                    Point3::new(x, y0 + (y - y0) * angle.cos(), (y - y0) * angle.sin())
                } else {
                    Point3::new(x, y, 0.0)
                }
            })
        })
        .collect()
}

fn noisy_moved(cloud: &[Point3<f64>], rng: &mut Lcg, max_angle: f64) -> Vec<Point3<f64>> {
    let axis = Vector3::new(rng.normal(), rng.normal(), rng.normal()).normalize();
    let motion = Rigid {
        rotation: *Rotation3::from_scaled_axis(axis * max_angle * rng.next()).matrix(),
        translation: Vector3::new(rng.next(), rng.next(), rng.next()) * 0.2,
    };
    cloud
        .iter()
        .map(|p| motion.apply(p) + Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 1e-3)
        .collect()
}

fn bench_icp(c: &mut Criterion) {
    let mut rng = Lcg(1);
    let towel = folded_towel(0.35, 1.4);
    let moved = noisy_moved(&towel, &mut rng, 0.5);
    let mut group = c.benchmark_group("icp_28");
    for (name, restarts) in [("one_start", Restarts::Count(1)), ("auto", Restarts::Auto)] {
        let opts = IcpOptions {
            restarts,
            ..Default::default()
        };
        group.bench_function(name, |b| {
            b.iter(|| icp(black_box(&towel), black_box(&moved), &opts).unwrap())
        });
    }
    group.finish();
}

fn bench_reward(c: &mut Criterion) {
    let mut rng = Lcg(2);
    let training: Vec<Point3<f64>> = (0..80)
        .flat_map(|_| {
            let t = folded_towel(0.3 + 0.2 * rng.next(), 0.8 + 1.2 * rng.next());
            noisy_moved(&t, &mut rng, 0.5)
        })
        .collect();
    let current = noisy_moved(&folded_towel(0.4, 1.2), &mut rng, 0.5);
    let mut group = c.benchmark_group("reward_80");
    let methods = [
        (
            "icp_one_start",
            ErrorMethod::Icp(IcpOptions {
                restarts: Restarts::Count(1),
                ..Default::default()
            }),
        ),
        ("icp_auto", ErrorMethod::Icp(IcpOptions::default())),
        (
            "labelled_4",
            ErrorMethod::Labelled(ring_permutations(28, &[0, 9, 14, 23])),
        ),
    ];
    for (name, method) in &methods {
        group.bench_function(*name, |b| {
            b.iter(|| min_error(black_box(&training), 80, 28, black_box(&current), method).unwrap())
        });
    }
    group.finish();
}

fn bench_large(c: &mut Criterion) {
    let mut group = c.benchmark_group("icp_large");
    group.sample_size(10);
    for n in [10_000usize, 100_000] {
        let mut rng = Lcg(3);
        let cloud: Vec<Point3<f64>> = (0..n)
            .map(|_| Point3::new(rng.next(), 0.6 * rng.next(), 0.1 * (6.0 * rng.next()).sin()))
            .collect();
        let moved = noisy_moved(&cloud, &mut rng, 0.05);
        let opts = IcpOptions {
            restarts: Restarts::Count(1),
            tolerance: 0.0,
            max_iterations: 50,
            ..Default::default()
        };
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| icp(black_box(&cloud), black_box(&moved), &opts).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bench_icp, bench_reward, bench_large);
criterion_main!(benches);
