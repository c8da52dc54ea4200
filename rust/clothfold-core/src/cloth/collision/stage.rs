//! The contact stage of a run: the table, the obstacles and self-collision together, searched
//! for candidates once per output frame and projected every substep.

use nalgebra::Vector3;

use crate::cloth::collision::contact::{table_contact, Table};
use crate::cloth::collision::obstacles::{Obstacle, Obstacles};
use crate::cloth::collision::self_collision::SelfCollision;
use crate::error::Result;

/// What the particles collide with, and the counts of the last projection.
pub struct ContactStage {
    obstacles: Obstacles,
    self_collision: Option<SelfCollision>,
    table: Option<Table>,
    /// The cloth's thickness (m): particles keep half of it from the table and obstacles.
    thickness: f64,
}

impl ContactStage {
    /// The stage for `obstacles` and `table`, with self-collision of a cloth of `n` particles
    /// and mesh `edges` when `self_collision` is set.
    pub fn new(
        obstacles: &[Obstacle],
        table: Option<Table>,
        self_collision: bool,
        n: usize,
        edges: &[(usize, usize, f64)],
        thickness: f64,
    ) -> Result<ContactStage> {
        let obstacles = Obstacles::new(obstacles)?;
        let self_collision = self_collision.then(|| {
            let pairs: Vec<(usize, usize)> = edges.iter().map(|&(i, j, _)| (i, j)).collect();
            SelfCollision::new(n, &pairs, thickness)
        });
        Ok(ContactStage {
            obstacles,
            self_collision,
            table,
            thickness,
        })
    }

    /// The candidate search of the output frame from `s0` to `s0 + 1` (in frames, at
    /// `frame_rate`), from positions `x` and velocities `v` at its start under `gravity`.
    pub fn find_candidates(
        &mut self,
        x: &[Vector3<f64>],
        v: &[Vector3<f64>],
        triangles: &[[usize; 3]],
        (s0, frame_rate): (f64, f64),
        gravity: &Vector3<f64>,
    ) {
        if !self.obstacles.is_empty() || self.self_collision.is_some() {
            let dt = 1.0 / frame_rate;
            let slack = 0.5 * gravity.norm() * dt * dt + 1e-3;
            if !self.obstacles.is_empty() {
                let vmax = v.iter().map(|v| v.norm()).fold(0.0, f64::max);
                self.obstacles.find_candidates(
                    x,
                    s0,
                    s0 + 1.0,
                    1.5 * vmax * dt + slack + self.thickness,
                );
            }
            if let Some(sc) = &mut self.self_collision {
                sc.find_pairs(x, v, triangles, dt, slack);
            }
        }
    }

    /// Moves the obstacles to frame time `s`.
    pub fn move_to(&mut self, s: f64) {
        self.obstacles.move_to(s);
    }

    /// Projects the predicted positions `p` (inverse masses `w`, start positions `x_prev`) out
    /// of the other layers, the obstacles and the table; returns the particles touching the
    /// table or an obstacle and the self-contacts.
    pub fn project(
        &mut self,
        triangles: &[[usize; 3]],
        w: &[f64],
        p: &mut [Vector3<f64>],
        x_prev: &[Vector3<f64>],
    ) -> (usize, usize) {
        let radius = 0.5 * self.thickness;
        let mut s_count = 0;
        if let Some(sc) = &mut self.self_collision {
            s_count = sc.project(triangles, w, p, x_prev);
        }
        let mut c_count = self.obstacles.project(radius, w, p, x_prev);
        if let Some(t) = &self.table {
            for i in 0..p.len() {
                if w[i] > 0.0 && table_contact(t, radius, &mut p[i], &x_prev[i]) {
                    c_count += 1;
                }
            }
        }
        (c_count, s_count)
    }
}
