//! Labelling of unlabelled marker frames and removal of false positives (ghost points).
//!
//! The towel paper's method (section IV): frame 0 shows all `K` markers, which fixes the labels;
//! every later point is matched to the nearest marker of the previous frame, and a point
//! farther than `ε` from every marker is a false positive. Here the matching is a proper
//! assignment (no two points to one marker, solved exactly on the groups whose gates overlap),
//! a marker seen in the previous frame is predicted at constant velocity, and a marker missing
//! for `a` frames keeps its label: it is matched, after the others, against its last position
//! and against that position moved as its nearest neighbours moved since then (whichever is
//! nearer), with a gate that grows with `a`.

use nalgebra::Point3;

use super::assignment::min_cost_assignment;
use crate::error::{Error, Result};
use crate::registration::kabsch;

/// Options of [`track_markers`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingOptions {
    /// `ε`: the largest distance (metres) a marker may move between two successive frames.
    pub max_jump: f64,
    /// Growth of the gate per frame of gap age: a marker last seen `a` frames ago is matched
    /// within `max_jump · (1 + gate_growth · (a − 1))`.
    pub gate_growth: f64,
    /// Upper bound of the gate (metres), however old the gap.
    pub max_gate: f64,
    /// Whether to predict a marker seen in the previous frame at constant velocity (from its
    /// last two frames) rather than at its last position (the paper's choice).
    pub predict_velocity: bool,
}

impl Default for TrackingOptions {
    fn default() -> Self {
        TrackingOptions {
            max_jump: 0.01,
            gate_growth: 0.5,
            max_gate: 0.05,
            predict_velocity: true,
        }
    }
}

/// What [`track_markers`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracking {
    /// Labelled positions `(T, K, 3)`, C order, NaN where a marker was not matched.
    pub points: Vec<f64>,
    /// `(T, K)`: the input slot each labelled sample came from, `-1` where missing.
    pub source: Vec<i64>,
    /// `(T,)`: how many input points of each frame were removed as false positives.
    pub ghosts: Vec<u32>,
}

fn present(p: &[f64]) -> bool {
    p.iter().all(|v| v.is_finite())
}

/// Labels the unordered points `(T, P, 3)` (NaN rows are empty slots) as `k` markers and removes
/// the false positives.
///
/// Labels are the order of the present points of frame 0.
///
/// # Errors
/// Shapes that do not match, `k = 0` or `P < k`, non-positive or non-finite options, and a
/// frame 0 that does not show exactly `k` points.
pub fn track_markers(
    points: &[f64],
    frames: usize,
    slots: usize,
    k: usize,
    options: &TrackingOptions,
) -> Result<Tracking> {
    check_options(options)?;
    if k == 0 {
        return Err(Error::invalid("n_markers", "must be >= 1"));
    }
    if points.len() != frames * slots * 3 {
        return Err(Error::shape(
            "points",
            format!("({frames}, {slots}, 3)"),
            format!("{} values", points.len()),
        ));
    }
    if frames == 0 {
        return Err(Error::invalid("points", "has no frames"));
    }
    if slots < k {
        return Err(Error::invalid(
            "points",
            format!("has {slots} point slots per frame, fewer than n_markers = {k}"),
        ));
    }
    if let Some(i) = points.iter().position(|v| v.is_infinite()) {
        return Err(Error::NonFinite {
            argument: "points".into(),
            index: i,
        });
    }
    let frame0: Vec<usize> = (0..slots)
        .filter(|&s| present(&points[3 * s..3 * s + 3]))
        .collect();
    if frame0.len() != k {
        return Err(Error::invalid(
            "points",
            format!(
                "frame 0 must show all n_markers = {k} markers and nothing else, it shows {} points",
                frame0.len()
            ),
        ));
    }
    let mut out = Tracking {
        points: vec![f64::NAN; frames * k * 3],
        source: vec![-1; frames * k],
        ghosts: vec![0; frames],
    };
    let mut last = vec![[0.0; 3]; k];
    let mut last_frame = vec![0usize; k];
    let mut velocity = vec![[0.0; 3]; k];
    for (m, &s) in frame0.iter().enumerate() {
        last[m].copy_from_slice(&points[3 * s..3 * s + 3]);
        out.points[3 * m..3 * m + 3].copy_from_slice(&last[m]);
        out.source[m] = s as i64;
    }
    let mut matcher = Matcher::new(k);
    let mut taken = vec![false; slots];
    let mut scratch = vec![f64::NAN; slots * 3];
    for t in 1..frames {
        let frame = &points[t * slots * 3..(t + 1) * slots * 3];
        // Pass 1, the paper's step: markers seen in the previous frame, gate ε.
        for m in 0..k {
            let mut pred = last[m];
            if options.predict_velocity {
                for (c, p) in pred.iter_mut().enumerate() {
                    *p += velocity[m][c];
                }
            }
            matcher.predicted[m] = pred;
            matcher.alternative[m] = None;
            matcher.gate[m] = if last_frame[m] + 1 == t {
                options.max_jump
            } else {
                -1.0
            };
        }
        let n_present = matcher.assign(frame, slots);
        let mut found: Vec<Option<usize>> = matcher.point_of.clone();
        // Pass 2: markers back from a gap, predicted from the displacement of their nearest
        // neighbours since they were last seen, with a gate growing with the gap's age.
        if (0..k).any(|m| last_frame[m] + 1 < t) {
            taken.iter_mut().for_each(|x| *x = false);
            for s in found.iter().flatten() {
                taken[*s] = true;
            }
            for s in 0..slots {
                let src = if taken[s] {
                    [f64::NAN; 3]
                } else {
                    [frame[3 * s], frame[3 * s + 1], frame[3 * s + 2]]
                };
                scratch[3 * s..3 * s + 3].copy_from_slice(&src);
            }
            for m in 0..k {
                if last_frame[m] + 1 == t {
                    matcher.gate[m] = -1.0;
                    continue;
                }
                let age = (t - last_frame[m]) as f64;
                matcher.gate[m] = (options.max_jump * (1.0 + options.gate_growth * (age - 1.0)))
                    .min(options.max_gate.max(options.max_jump));
                matcher.alternative[m] = Some(last[m]);
                matcher.predicted[m] =
                    neighbour_prediction(&out.points, k, m, last_frame[m], &last[m], &found, frame);
            }
            matcher.assign(&scratch, slots);
            for (f, p) in found.iter_mut().zip(&matcher.point_of) {
                if f.is_none() {
                    *f = *p;
                }
            }
        }
        let mut matched = 0u32;
        for m in 0..k {
            if let Some(s) = found[m] {
                let p = [frame[3 * s], frame[3 * s + 1], frame[3 * s + 2]];
                if last_frame[m] + 1 == t {
                    velocity[m] = [p[0] - last[m][0], p[1] - last[m][1], p[2] - last[m][2]];
                } else {
                    velocity[m] = [0.0; 3];
                }
                last[m] = p;
                last_frame[m] = t;
                let o = (t * k + m) * 3;
                out.points[o..o + 3].copy_from_slice(&p);
                out.source[t * k + m] = s as i64;
                matched += 1;
            }
        }
        out.ghosts[t] = n_present - matched;
    }
    Ok(out)
}

/// Where marker `m`, last seen at frame `seen` at `at`, should be now: `at` moved by the best
/// rigid motion (Kabsch) of its (up to) six nearest markers that were present then and are
/// matched now, or by their mean displacement when fewer than three; `at` itself when none.
fn neighbour_prediction(
    tracked: &[f64],
    k: usize,
    m: usize,
    seen: usize,
    at: &[f64; 3],
    found: &[Option<usize>],
    frame: &[f64],
) -> [f64; 3] {
    let then = &tracked[seen * k * 3..(seen + 1) * k * 3];
    let mut near: Vec<(f64, usize, usize)> = (0..k)
        .filter(|&j| j != m && then[3 * j].is_finite())
        .filter_map(|j| found[j].map(|s| (j, s)))
        .map(|(j, s)| {
            let d2 = (0..3)
                .map(|c| (then[3 * j + c] - at[c]).powi(2))
                .sum::<f64>();
            (d2, j, s)
        })
        .collect();
    if near.is_empty() {
        return *at;
    }
    let take = near.len().min(6);
    near.select_nth_unstable_by(take - 1, |a, b| a.0.total_cmp(&b.0));
    let near = &near[..take];
    let old: Vec<Point3<f64>> = near
        .iter()
        .map(|&(_, j, _)| Point3::new(then[3 * j], then[3 * j + 1], then[3 * j + 2]))
        .collect();
    let new: Vec<Point3<f64>> = near
        .iter()
        .map(|&(_, _, s)| Point3::new(frame[3 * s], frame[3 * s + 1], frame[3 * s + 2]))
        .collect();
    let p = Point3::new(at[0], at[1], at[2]);
    if take >= 3 {
        if let Ok(fit) = kabsch(&old, &new, None) {
            let q = fit.apply(&p);
            return [q.x, q.y, q.z];
        }
    }
    let mut shift = [0.0; 3];
    for (o, n) in old.iter().zip(&new) {
        for c in 0..3 {
            shift[c] += (n[c] - o[c]) / take as f64;
        }
    }
    [at[0] + shift[0], at[1] + shift[1], at[2] + shift[2]]
}

fn check_options(o: &TrackingOptions) -> Result<()> {
    for (name, v) in [
        ("max_jump", o.max_jump),
        ("max_gate", o.max_gate),
        ("gate_growth", o.gate_growth),
    ] {
        if !v.is_finite() {
            return Err(Error::invalid(name, format!("must be finite, got {v}")));
        }
    }
    if o.max_jump <= 0.0 {
        return Err(Error::invalid(
            "max_jump",
            format!("must be > 0, got {}", o.max_jump),
        ));
    }
    if o.gate_growth < 0.0 {
        return Err(Error::invalid(
            "gate_growth",
            format!("must be >= 0, got {}", o.gate_growth),
        ));
    }
    if o.max_gate <= 0.0 {
        return Err(Error::invalid(
            "max_gate",
            format!("must be > 0, got {}", o.max_gate),
        ));
    }
    Ok(())
}

/// Per-frame matching state, reused across frames to avoid allocation.
struct Matcher {
    predicted: Vec<[f64; 3]>,
    /// A second prediction per marker (its last position, for markers back from a gap); the
    /// distance of a point is to the nearer of the two.
    alternative: Vec<Option<[f64; 3]>>,
    gate: Vec<f64>,
    point_of: Vec<Option<usize>>,
    /// Candidate (point slot, distance) pairs within each marker's gate.
    marker_candidates: Vec<Vec<(usize, f64)>>,
    /// How many markers have each slot as a candidate.
    point_degree: Vec<u32>,
    point_markers: Vec<Vec<usize>>,
}

impl Matcher {
    fn new(k: usize) -> Self {
        Matcher {
            predicted: vec![[0.0; 3]; k],
            alternative: vec![None; k],
            gate: vec![0.0; k],
            point_of: vec![None; k],
            marker_candidates: vec![Vec::new(); k],
            point_degree: Vec::new(),
            point_markers: Vec::new(),
        }
    }

    /// Fills `point_of`; returns the number of present points in the frame.
    fn assign(&mut self, frame: &[f64], slots: usize) -> u32 {
        let k = self.predicted.len();
        self.point_degree.clear();
        self.point_degree.resize(slots, 0);
        for c in &mut self.marker_candidates {
            c.clear();
        }
        let mut n_present = 0u32;
        for s in 0..slots {
            let p = &frame[3 * s..3 * s + 3];
            if !present(p) {
                continue;
            }
            n_present += 1;
            for m in 0..k {
                let dist2 = |q: &[f64; 3]| {
                    (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)
                };
                let mut d2 = dist2(&self.predicted[m]);
                if let Some(a) = &self.alternative[m] {
                    d2 = d2.min(dist2(a));
                }
                if self.gate[m] >= 0.0 && d2 <= self.gate[m] * self.gate[m] {
                    self.marker_candidates[m].push((s, d2.sqrt()));
                    self.point_degree[s] += 1;
                }
            }
        }
        let mut conflicted = false;
        for m in 0..k {
            let c = &self.marker_candidates[m];
            self.point_of[m] = match c.as_slice() {
                [] => None,
                [(s, _)] if self.point_degree[*s] == 1 => Some(*s),
                _ => {
                    conflicted = true;
                    None
                }
            };
        }
        if conflicted {
            self.resolve_conflicts(slots);
        }
        n_present
    }

    /// Solves the groups of markers and points linked by overlapping gates exactly.
    fn resolve_conflicts(&mut self, slots: usize) {
        let k = self.predicted.len();
        if self.point_markers.len() < slots {
            self.point_markers.resize(slots, Vec::new());
        }
        for pm in &mut self.point_markers {
            pm.clear();
        }
        for m in 0..k {
            for &(s, _) in &self.marker_candidates[m] {
                self.point_markers[s].push(m);
            }
        }
        let mut marker_seen = vec![false; k];
        let mut point_seen = vec![false; slots];
        for start in 0..k {
            let simple = self.point_of[start].is_some() || self.marker_candidates[start].is_empty();
            if marker_seen[start] || simple {
                continue;
            }
            let (mut ms, mut ps) = (vec![start], Vec::new());
            marker_seen[start] = true;
            let mut i = 0;
            while i < ms.len() {
                let m = ms[i];
                for &(s, _) in &self.marker_candidates[m] {
                    if !point_seen[s] {
                        point_seen[s] = true;
                        ps.push(s);
                        for &m2 in &self.point_markers[s] {
                            if !marker_seen[m2] {
                                marker_seen[m2] = true;
                                ms.push(m2);
                            }
                        }
                    }
                }
                i += 1;
            }
            self.solve_group(&ms, &ps);
        }
    }

    /// Square problem: rows = markers then one dummy row per point; columns = points then one
    /// "unmatched" column per marker. Leaving marker `m` unmatched costs its gate, so any pair
    /// inside the gate is preferred to leaving both unmatched.
    fn solve_group(&mut self, ms: &[usize], ps: &[usize]) {
        let (nm, np) = (ms.len(), ps.len());
        let n = nm + np;
        let big = 1e6 * self.gate.iter().fold(1.0f64, |a, &g| a.max(g));
        let mut cost = vec![big; n * n];
        for (i, &m) in ms.iter().enumerate() {
            for &(s, d) in &self.marker_candidates[m] {
                if let Some(j) = ps.iter().position(|&p| p == s) {
                    cost[i * n + j] = d;
                }
            }
            cost[i * n + np + i] = self.gate[m];
        }
        for i in nm..n {
            for j in 0..n {
                cost[i * n + j] = 0.0;
            }
        }
        let a = min_cost_assignment(&cost, n);
        for (i, &m) in ms.iter().enumerate() {
            self.point_of[m] = (a[i] < np).then(|| ps[a[i]]);
        }
    }
}

#[cfg(test)]
mod tests;
