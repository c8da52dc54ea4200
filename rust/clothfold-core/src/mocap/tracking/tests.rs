use super::*;

fn frame(pts: &[[f64; 3]], slots: usize) -> Vec<f64> {
    let mut f = vec![f64::NAN; slots * 3];
    for (i, p) in pts.iter().enumerate() {
        f[3 * i..3 * i + 3].copy_from_slice(p);
    }
    f
}

#[test]
fn removes_far_point_and_keeps_labels_when_shuffled() {
    let a = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.2, 0.0, 0.0]];
    let mut data = frame(&a, 4);
    // Frame 1: shuffled, moved by 2 mm, plus a ghost 5 cm away from everything.
    let b = [
        [0.202, 0.0, 0.0],
        [0.15, 0.05, 0.0],
        [0.002, 0.0, 0.0],
        [0.102, 0.0, 0.0],
    ];
    data.extend(frame(&b, 4));
    let t = track_markers(&data, 2, 4, 3, &TrackingOptions::default()).unwrap();
    assert_eq!(t.ghosts, vec![0, 1]);
    assert_eq!(&t.source[3..], &[2, 3, 0]);
    assert!((t.points[3 * 3] - 0.002).abs() < 1e-15);
}

#[test]
fn two_points_never_go_to_one_marker() {
    // Marker 1 is missing in frame 1; both points lie within marker 0's gate.
    let a = [[0.0, 0.0, 0.0], [0.012, 0.0, 0.0]];
    let mut data = frame(&a, 2);
    data.extend(frame(&[[0.004, 0.0, 0.0], [0.0, 0.0, 0.0]], 2));
    let t = track_markers(&data, 2, 2, 2, &TrackingOptions::default()).unwrap();
    assert_eq!(&t.source[2..], &[1, 0]);
    assert_eq!(t.ghosts[1], 0);
}

#[test]
fn label_survives_a_gap_with_growing_gate() {
    let opts = TrackingOptions {
        predict_velocity: false,
        ..TrackingOptions::default()
    };
    // One marker, absent in frames 1..=4, back 2.5 cm away: outside ε but inside the gate
    // of a 5-frame-old gap (1 cm · (1 + 0.5 · 4) = 3 cm).
    let mut data = frame(&[[0.0, 0.0, 0.0]], 1);
    for _ in 0..4 {
        data.extend(frame(&[], 1));
    }
    data.extend(frame(&[[0.025, 0.0, 0.0]], 1));
    let t = track_markers(&data, 6, 1, 1, &opts).unwrap();
    assert_eq!(t.source[5], 0);
    assert_eq!(t.ghosts[5], 0);
}

proptest::proptest! {
    #[test]
    fn shuffled_frames_with_far_ghosts_keep_their_labels(
        k in 1usize..10,
        frames in 2usize..30,
        seed in 0u64..u64::MAX,
    ) {
        // Markers on a line 10 cm apart, drifting 2 mm per frame; each frame shuffled
        // with one ghost 1 m away. Every marker must keep its frame-0 label.
        let mut state = seed | 1;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let slots = k + 1;
        let mut data = Vec::new();
        let mut truth_of_slot = Vec::new();
        for t in 0..frames {
            let mut order: Vec<usize> = (0..slots).collect();
            if t > 0 {
                for i in (1..slots).rev() {
                    order.swap(i, (next() % (i as u64 + 1)) as usize);
                }
            }
            for &s in &order {
                if s < k {
                    data.extend_from_slice(&[0.1 * s as f64 + 0.002 * t as f64, 0.0, 0.0]);
                } else if t > 0 {
                    data.extend_from_slice(&[0.0, 1.0, 0.0]);
                } else {
                    data.extend_from_slice(&[f64::NAN; 3]);
                }
                truth_of_slot.push(s);
            }
        }
        let r = track_markers(&data, frames, slots, k, &TrackingOptions::default()).unwrap();
        let label_truth: Vec<usize> = (0..k).map(|m| truth_of_slot[r.source[m] as usize]).collect();
        for t in 1..frames {
            proptest::prop_assert_eq!(r.ghosts[t], 1);
            for (m, truth) in label_truth.iter().enumerate() {
                let s = r.source[t * k + m];
                proptest::prop_assert!(s >= 0);
                proptest::prop_assert_eq!(truth_of_slot[t * slots + s as usize], *truth);
            }
        }
    }
}

#[test]
fn marker_back_from_a_gap_where_its_neighbours_moved_away() {
    // Regression (found on a simulated towel capture): marker 0 stays put through a
    // 10-frame gap while its three neighbours slide 8 cm; the neighbours' motion predicts
    // it 8 cm off, beyond the gate, but its last position is right.
    let mut data = Vec::new();
    for t in 0..12 {
        let shift = 0.008 * t as f64;
        let m0 = if t == 0 || t == 11 {
            [0.0, 0.0, 0.0]
        } else {
            [f64::NAN; 3]
        };
        data.extend_from_slice(&m0);
        for p in [[0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.1, 0.1, 0.05]] {
            data.extend_from_slice(&[p[0] + shift, p[1], p[2]]);
        }
    }
    let t = track_markers(&data, 12, 4, 4, &TrackingOptions::default()).unwrap();
    assert_eq!(t.source[11 * 4], 0);
    assert_eq!(t.ghosts[11], 0);
}

#[test]
fn frame_zero_must_show_all_markers() {
    let data = frame(&[[0.0, 0.0, 0.0]], 3);
    let err = track_markers(&data, 1, 3, 2, &TrackingOptions::default()).unwrap_err();
    assert_eq!(err.argument(), "points");
    assert!(err.to_string().contains("frame 0"));
}

#[test]
fn bad_options_are_named() {
    let data = frame(&[[0.0, 0.0, 0.0]], 1);
    let o = TrackingOptions {
        max_jump: 0.0,
        ..TrackingOptions::default()
    };
    assert_eq!(
        track_markers(&data, 1, 1, 1, &o).unwrap_err().argument(),
        "max_jump"
    );
}
