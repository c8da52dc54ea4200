//! The holds of a run: which grasps are active at each substep, the particles they hold, where
//! those particles are taken, and the inverse masses that follow.

use nalgebra::Vector3;

use crate::cloth::model::grasp::Grasp;

/// The grasps' state during a run.
pub struct Holds<'a> {
    grasps: &'a [Grasp],
    mass: &'a [f64],
    /// Per grasp of one path point, each held particle's offset from the point at activation.
    offsets: Vec<Vec<Vector3<f64>>>,
    active: Vec<bool>,
    /// Inverse masses, 0 for a held particle.
    inv_mass: Vec<f64>,
    /// Held particles and where they are at the end of the current substep.
    targets: Vec<(usize, Vector3<f64>)>,
    /// The held particles, in the grasps' order.
    anchors: Vec<usize>,
}

impl<'a> Holds<'a> {
    /// Nothing held yet, for particles of masses `mass`.
    pub fn new(grasps: &'a [Grasp], mass: &'a [f64]) -> Holds<'a> {
        Holds {
            grasps,
            mass,
            offsets: grasps
                .iter()
                .map(|g| vec![Vector3::zeros(); g.particles.len()])
                .collect(),
            active: vec![false; grasps.len()],
            inv_mass: mass.iter().map(|m| 1.0 / m).collect(),
            targets: Vec::new(),
            anchors: Vec::new(),
        }
    }

    /// Switches the grasps on and off for the substep from `t0` to `t1` (s) at `frame_rate`,
    /// the particles at `x`: a grasp of one path point keeps its particles' offsets from the
    /// point at `t0`. Returns whether the held set changed (then the inverse masses and anchors
    /// are updated).
    pub fn switch(&mut self, t0: f64, t1: f64, frame_rate: f64, x: &[Vector3<f64>]) -> bool {
        let mut changed = false;
        for (k, g) in self.grasps.iter().enumerate() {
            let now = g.active(t1);
            if now != self.active[k] {
                changed = true;
                self.active[k] = now;
                if now && g.points == 1 {
                    let anchor = g.point(0, t0 * frame_rate);
                    for (slot, &p) in self.offsets[k].iter_mut().zip(&g.particles) {
                        *slot = x[p] - anchor;
                    }
                }
            }
        }
        if changed {
            for (i, w) in self.inv_mass.iter_mut().enumerate() {
                *w = 1.0 / self.mass[i];
            }
            self.anchors.clear();
            for (k, g) in self.grasps.iter().enumerate() {
                if self.active[k] {
                    for &p in &g.particles {
                        self.inv_mass[p] = 0.0;
                        self.anchors.push(p);
                    }
                }
            }
        }
        changed
    }

    /// Places the held particles' targets at time `t1` (s) at `frame_rate`.
    pub fn place(&mut self, t1: f64, frame_rate: f64) {
        self.targets.clear();
        for (k, g) in self.grasps.iter().enumerate() {
            if self.active[k] {
                for (m, &p) in g.particles.iter().enumerate() {
                    let target = if g.points == 1 {
                        g.point(0, t1 * frame_rate) + self.offsets[k][m]
                    } else {
                        g.point(m, t1 * frame_rate)
                    };
                    self.targets.push((p, target));
                }
            }
        }
    }

    /// Inverse masses, 0 for a held particle.
    pub fn inv_mass(&self) -> &[f64] {
        &self.inv_mass
    }

    /// Held particles and their targets at the end of the current substep.
    pub fn targets(&self) -> &[(usize, Vector3<f64>)] {
        &self.targets
    }

    /// The held particles, in the grasps' order.
    pub fn anchors(&self) -> &[usize] {
        &self.anchors
    }
}
