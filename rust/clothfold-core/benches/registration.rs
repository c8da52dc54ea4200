//! Registration benchmarks: one 28-marker ICP, the 80-frame reward, large clouds.
//!
//! Single-threaded figures need `RAYON_NUM_THREADS=1` only for the batch bench; the others run
//! on the calling thread.

use clothfold_core::registration::synthetic::{random_final, Lcg};
use clothfold_core::registration::{
    icp, min_error, ring_permutations, ErrorMethod, IcpOptions, Restarts, Rigid,
};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::{Point3, Rotation3, Vector3};
use std::hint::black_box;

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
        rotation: *Rotation3::from_scaled_axis(axis * max_angle * rng.uniform()).matrix(),
        translation: Vector3::new(rng.uniform(), rng.uniform(), rng.uniform()) * 0.2,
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
            let t = folded_towel(0.3 + 0.2 * rng.uniform(), 0.8 + 1.2 * rng.uniform());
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

/// The reward on towels from 1:1 to 2:1: `Restarts::All` (every frame from all 24 axis orders,
/// what the default did whenever two principal variances were close) against the default.
fn bench_reward_square(c: &mut Criterion) {
    let mut group = c.benchmark_group("reward_80_square");
    for (name, aspects) in [
        ("1to1", (1.0, 1.0001)),
        ("1to1.4", (1.0, 1.4)),
        ("1.4to2", (1.4, 2.0)),
    ] {
        let mut rng = Lcg(7);
        let training: Vec<Point3<f64>> = (0..80)
            .flat_map(|_| random_final(&mut rng, aspects))
            .collect();
        let current = random_final(&mut rng, aspects);
        for (label, restarts) in [("all", Restarts::All), ("auto", Restarts::Auto)] {
            let method = ErrorMethod::Icp(IcpOptions {
                restarts,
                ..Default::default()
            });
            group.bench_function(format!("{name}_{label}"), |b| {
                b.iter(|| {
                    min_error(black_box(&training), 80, 28, black_box(&current), &method).unwrap()
                })
            });
        }
    }
    group.finish();
}

fn bench_large(c: &mut Criterion) {
    let mut group = c.benchmark_group("icp_large");
    group.sample_size(10);
    for n in [10_000usize, 100_000] {
        let mut rng = Lcg(3);
        let cloud: Vec<Point3<f64>> = (0..n)
            .map(|_| {
                Point3::new(
                    rng.uniform(),
                    0.6 * rng.uniform(),
                    0.1 * (6.0 * rng.uniform()).sin(),
                )
            })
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

criterion_group!(
    benches,
    bench_icp,
    bench_reward,
    bench_reward_square,
    bench_large
);
criterion_main!(benches);
