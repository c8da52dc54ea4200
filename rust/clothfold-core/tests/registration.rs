//! Property tests of the registration API: rigid transforms recovered, the reward's invariances.

use clothfold_core::registration::{
    icp, kabsch, min_error, rewards, ring_permutations, ErrorMethod, IcpOptions, Restarts, Rigid,
};
use nalgebra::{Point3, Rotation3, Vector3};
use proptest::prelude::*;

fn rigid(rx: f64, ry: f64, rz: f64, t: [f64; 3]) -> Rigid {
    Rigid {
        rotation: *Rotation3::from_euler_angles(rx, ry, rz).matrix(),
        translation: Vector3::from(t),
    }
}

/// 28 markers of a 0.9 × 0.5 m towel folded at `fold` of its height by `angle`.
fn folded_towel(fold: f64, angle: f64) -> Vec<Point3<f64>> {
    let corners = [(0.0, 0.0), (0.9, 0.0), (0.9, 0.5), (0.0, 0.5), (0.0, 0.0)];
    let per = [9usize, 5, 9, 5];
    let y0 = fold * 0.5;
    let mut out = Vec::new();
    for e in 0..4 {
        for k in 0..per[e] {
            let f = k as f64 / per[e] as f64;
            let (a, b) = (corners[e], corners[e + 1]);
            let (x, y) = (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1));
            out.push(if y > y0 {
                Point3::new(x, y0 + (y - y0) * angle.cos(), (y - y0) * angle.sin())
            } else {
                Point3::new(x, y, 0.0)
            });
        }
    }
    out
}

fn angle() -> impl Strategy<Value = f64> {
    -std::f64::consts::PI..std::f64::consts::PI
}

fn shift() -> impl Strategy<Value = [f64; 3]> {
    [-5.0..5.0f64, -5.0..5.0f64, -5.0..5.0f64]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn kabsch_recovers_any_rigid_transform(
        points in prop::collection::vec([-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64], 4..40),
        rx in angle(), ry in angle(), rz in angle(), t in shift(),
    ) {
        let src: Vec<Point3<f64>> = points.iter().map(|p| Point3::from(*p)).collect();
        let truth = rigid(rx, ry, rz, t);
        let dst: Vec<_> = src.iter().map(|p| truth.apply(p)).collect();
        // Skip clouds too flat or too clustered to fix a rotation well.
        let spread = src.iter().map(|p| (p - src[0]).norm()).fold(0.0, f64::max);
        prop_assume!(spread > 0.1);
        let fit = kabsch(&src, &dst, None).unwrap();
        for (s, d) in src.iter().zip(&dst) {
            prop_assert!((fit.apply(s) - d).norm() < 1e-9);
        }
        prop_assert!((fit.rotation.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn reward_is_invariant_to_rigid_motion(
        fold in 0.25..0.4f64, lift in 0.5..2.0f64, wobble in 0.0..0.004f64,
        rx in angle(), ry in angle(), rz in angle(), t in shift(),
    ) {
        // The current frame is a perturbed copy of the second training frame, so the best match
        // is a single, well-defined minimum that ICP reaches from its principal-axes starts.
        let training: Vec<Point3<f64>> = [folded_towel(0.45, 1.8), folded_towel(fold, lift)].concat();
        let current: Vec<Point3<f64>> = folded_towel(fold, lift)
            .iter()
            .enumerate()
            .map(|(i, p)| p + Vector3::new((i as f64).sin(), (2.0 * i as f64).cos(), (3.0 * i as f64).sin()) * wobble)
            .collect();
        let motion = rigid(rx, ry, rz, t);
        let moved: Vec<_> = current.iter().map(|p| motion.apply(p)).collect();
        for method in [
            ErrorMethod::Icp(IcpOptions { restarts: Restarts::Auto, ..Default::default() }),
            ErrorMethod::Labelled(ring_permutations(28, &[0, 9, 14, 23])),
        ] {
            let a = min_error(&training, 2, 28, &current, &method).unwrap();
            let b = min_error(&training, 2, 28, &moved, &method).unwrap();
            prop_assert!((a.error - b.error).abs() < 1e-5, "{} vs {}", a.error, b.error);
            prop_assert!(a.reward() > 0.0 && a.reward() <= 1.0);
        }
    }

    #[test]
    fn identical_frame_scores_one(fold in 0.2..0.5f64, lift in 0.3..2.5f64) {
        let frame = folded_towel(fold, lift);
        let m = min_error(&frame, 1, 28, &frame, &ErrorMethod::Icp(IcpOptions::default())).unwrap();
        prop_assert!(m.error < 1e-12);
        prop_assert!((m.reward() - 1.0).abs() < 1e-9);
    }
}

#[test]
fn icp_from_small_perturbations_is_exact() {
    let towel = folded_towel(0.35, 1.2);
    for k in 0..50 {
        let f = k as f64 / 50.0;
        let truth = rigid(
            0.04 * f,
            -0.03 * f,
            0.05 - 0.1 * f,
            [0.01 * f, -0.01, 0.005],
        );
        let dst: Vec<_> = towel.iter().map(|p| truth.apply(p)).collect();
        let opts = IcpOptions {
            restarts: Restarts::Count(1),
            tolerance: 0.0,
            max_iterations: 200,
            ..Default::default()
        };
        let r = icp(&towel, &dst, &opts).unwrap();
        assert!(r.mean_error < 1e-9, "{k}: {}", r.mean_error);
        assert!((r.transform.rotation - truth.rotation).norm() < 1e-8);
    }
}

#[test]
fn batch_is_bit_identical_to_single_calls() {
    let training: Vec<Point3<f64>> = (0..10)
        .flat_map(|i| folded_towel(0.25 + 0.02 * i as f64, 0.6 + 0.15 * i as f64))
        .collect();
    let currents: Vec<Point3<f64>> = (0..7)
        .flat_map(|i| {
            let m = rigid(0.3 * i as f64, 0.1, -0.2, [0.1, 0.0, 0.2 * i as f64]);
            folded_towel(0.3 + 0.01 * i as f64, 1.1)
                .into_iter()
                .map(move |p| m.apply(&p))
        })
        .collect();
    let method = ErrorMethod::Icp(IcpOptions::default());
    let batch = rewards(&training, 10, 28, &currents, &method).unwrap();
    for (c, b) in currents.chunks_exact(28).zip(&batch) {
        let single = min_error(&training, 10, 28, c, &method).unwrap();
        assert_eq!(single.error.to_bits(), b.error.to_bits());
        assert_eq!(single.index, b.index);
    }
}
