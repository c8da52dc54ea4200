//! A whole simulation: frames of substeps, grasps switching on and off, contact, recording.

use std::time::Instant;

use nalgebra::Vector3;
use rayon::prelude::*;

use crate::cloth::aero::{add_air_forces, Air};
use crate::cloth::attachments::{adjacency, straight_is_geodesic, tethers, Tether};
use crate::cloth::contact::{table_contact, Table};
use crate::cloth::grasp::{check_overlaps, Grasp};
use crate::cloth::integrator::{Integrator, State, Substep};
use crate::cloth::markers::{validate as validate_markers, write_markers, Marker};
use crate::cloth::mesh::Mesh;
use crate::cloth::obstacles::{Obstacle, Obstacles};
use crate::cloth::self_collision::SelfCollision;
use crate::cloth::springs::{Spring, SpringKind};
use crate::cloth::{cg, implicit, pd, symplectic, xpbd};
use crate::error::{Error, Result};

/// The cloth: its mesh, its springs and its thickness.
#[derive(Debug, Clone)]
pub struct Cloth {
    /// The mesh at rest, with the particle masses.
    pub mesh: Mesh,
    /// The springs.
    pub springs: Vec<Spring>,
    /// Thickness (m): particles keep half of it from the table and obstacles, and a whole one
    /// from other layers of the cloth.
    pub thickness: f64,
}

/// The world around the cloth.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Gravity (m/s²).
    pub gravity: [f64; 3],
    /// The table, if any.
    pub table: Option<Table>,
    /// The air, if the cloth should feel it.
    pub air: Option<Air>,
    /// Moving or fixed obstacles.
    pub obstacles: Vec<Obstacle>,
    /// Whether layers of the cloth repel each other.
    pub self_collision: bool,
}

/// How to run and what to record.
#[derive(Debug, Clone)]
pub struct Options {
    /// Simulated time (s); frames are at `k / frame_rate` for `k = 0 … ⌊duration · rate⌋`.
    pub duration: f64,
    /// Output frames per second.
    pub frame_rate: f64,
    /// Substeps per output frame.
    pub substeps: usize,
    /// The method.
    pub integrator: Integrator,
    /// Global velocity damping rate (1/s), 0 for none.
    pub velocity_damping: f64,
    /// Whether XPBD adds long-range attachments to held particles.
    pub long_range_attachments: bool,
    /// Local–global iterations per substep of projective dynamics (ignored by the others).
    pub iterations: usize,
    /// Tolerance and iteration cap of the conjugate gradients of implicit Euler (ignored by the
    /// others).
    pub cg: cg::Settings,
    /// Speed (m/s) beyond which the simulation is declared exploded.
    pub max_speed: f64,
    /// Markers to record every frame.
    pub markers: Vec<Marker>,
    /// Record every particle's position every frame.
    pub record_positions: bool,
    /// Record every particle's velocity every frame.
    pub record_velocities: bool,
    /// Initial positions (flat, 3 N); the rest positions when `None`.
    pub initial_positions: Option<Vec<f64>>,
    /// Initial velocities (flat, 3 N); zero when `None`.
    pub initial_velocities: Option<Vec<f64>>,
}

/// Figures about a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stats {
    /// Substeps taken in all.
    pub substeps: usize,
    /// Largest structural-spring strain `|d| / L − 1` seen at any output frame.
    pub max_strain: f64,
    /// Particles touching the table or an obstacle at the last frame.
    pub contacts: usize,
    /// Particle–triangle self-contacts at the last frame.
    pub self_contacts: usize,
    /// Conjugate-gradient iterations in all (implicit Euler; 0 for the other methods).
    pub cg_iterations: usize,
    /// Wall-clock time of the run (s); the only output that differs between identical runs.
    pub wall_time: f64,
}

/// What a run produces; arrays are flat, C order.
#[derive(Debug, Clone)]
pub struct SimOutput {
    /// Number of output frames `T`.
    pub frames: usize,
    /// `(T,)` frame times from 0.
    pub times: Vec<f64>,
    /// `(T, K, 3)` marker positions.
    pub markers: Vec<f64>,
    /// `(T, N, 3)` particle positions, if recorded.
    pub positions: Option<Vec<f64>>,
    /// `(T, N, 3)` particle velocities, if recorded.
    pub velocities: Option<Vec<f64>>,
    /// The state after the last frame.
    pub final_state: State,
    /// Figures about the run.
    pub stats: Stats,
}

/// One independent simulation for [`simulate_many`].
#[derive(Debug, Clone)]
pub struct Job {
    /// The cloth.
    pub cloth: Cloth,
    /// The scene.
    pub scene: Scene,
    /// The grasps.
    pub grasps: Vec<Grasp>,
    /// The options.
    pub options: Options,
}

fn validate(cloth: &Cloth, scene: &Scene, grasps: &[Grasp], o: &Options) -> Result<()> {
    let n = cloth.mesh.len();
    if !(o.duration.is_finite() && o.duration >= 0.0) {
        return Err(Error::invalid(
            "duration",
            format!("must be finite and >= 0, got {}", o.duration),
        ));
    }
    if !(o.frame_rate.is_finite() && o.frame_rate > 0.0) {
        return Err(Error::invalid(
            "frame_rate",
            format!("must be positive and finite, got {}", o.frame_rate),
        ));
    }
    if o.duration * o.frame_rate > 1e7 {
        return Err(Error::invalid("duration", "more than 10 million frames"));
    }
    if o.substeps == 0 || o.substeps > 100_000 {
        return Err(Error::invalid(
            "substeps",
            format!("must be in 1..=100000, got {}", o.substeps),
        ));
    }
    if o.iterations == 0 || o.iterations > 10_000 {
        return Err(Error::invalid(
            "iterations",
            format!("must be in 1..=10000, got {}", o.iterations),
        ));
    }
    o.cg.validate()?;
    if !(o.velocity_damping.is_finite()
        && o.velocity_damping >= 0.0
        && o.velocity_damping * o.frame_rate.recip() / (o.substeps as f64) < 1.0)
    {
        return Err(Error::invalid(
            "velocity_damping",
            format!(
                "must be finite, >= 0 and below the step rate, got {}",
                o.velocity_damping
            ),
        ));
    }
    if !(o.max_speed.is_finite() && o.max_speed > 0.0) {
        return Err(Error::invalid(
            "max_speed",
            format!("must be positive and finite, got {}", o.max_speed),
        ));
    }
    if !(cloth.thickness.is_finite() && cloth.thickness >= 0.0) {
        return Err(Error::invalid(
            "thickness",
            format!("must be finite and >= 0, got {}", cloth.thickness),
        ));
    }
    if scene.self_collision && cloth.thickness == 0.0 {
        return Err(Error::invalid(
            "thickness",
            "self-collision needs a positive thickness",
        ));
    }
    crate::validate::finite("gravity", &scene.gravity)?;
    if let Some(t) = &scene.table {
        t.validate()?;
    }
    if let Some(a) = &scene.air {
        a.validate()?;
    }
    for s in &cloth.springs {
        if s.i >= n
            || s.j >= n
            || !(s.stiffness.is_finite()
                && s.stiffness > 0.0
                && s.damping.is_finite()
                && s.damping >= 0.0
                && s.rest.is_finite())
        {
            return Err(Error::invalid("springs", format!("invalid spring {s:?}")));
        }
    }
    for (k, g) in grasps.iter().enumerate() {
        g.validate(n, k)?;
    }
    check_overlaps(grasps)?;
    validate_markers(&o.markers, cloth.mesh.triangles.len())?;
    for (name, v) in [
        ("positions", &o.initial_positions),
        ("velocities", &o.initial_velocities),
    ] {
        if let Some(v) = v {
            if v.len() != 3 * n {
                return Err(Error::shape(
                    name,
                    format!("({n}, 3)"),
                    format!("{} values", v.len()),
                ));
            }
            crate::validate::finite(name, v)?;
        }
    }
    Ok(())
}

fn unflatten(flat: &[f64]) -> Vec<Vector3<f64>> {
    flat.chunks_exact(3)
        .map(|c| Vector3::new(c[0], c[1], c[2]))
        .collect()
}

fn push_points(x: &[Vector3<f64>], out: &mut Vec<f64>) {
    for p in x {
        out.extend_from_slice(&[p.x, p.y, p.z]);
    }
}

/// Largest strain of the structural springs at positions `x`.
pub fn max_structural_strain(springs: &[Spring], x: &[Vector3<f64>]) -> f64 {
    springs
        .iter()
        .filter(|s| s.kind == SpringKind::Structural)
        .map(|s| (x[s.i] - x[s.j]).norm() / s.rest - 1.0)
        .fold(0.0, f64::max)
}

/// Runs one simulation.
///
/// Each output frame of `1 / frame_rate` is split into `substeps` equal steps. A step samples
/// the grasp paths, obstacle poses and air at its end time, lets the method advance the
/// particles, and the contact stage keeps them out of the table and obstacles (and each other).
/// A non-finite state or a speed above `max_speed` stops the run with [`Error::Simulation`]
/// naming the frame.
pub fn simulate(cloth: &Cloth, scene: &Scene, grasps: &[Grasp], o: &Options) -> Result<SimOutput> {
    validate(cloth, scene, grasps, o)?;
    let clock = Instant::now();
    let mesh = &cloth.mesh;
    let n = mesh.len();
    let frames = (o.duration * o.frame_rate + 1e-9).floor() as usize + 1;
    let h = 1.0 / (o.frame_rate * o.substeps as f64);
    let gravity = Vector3::from(scene.gravity);
    let radius = 0.5 * cloth.thickness;
    let mut state = State {
        x: o.initial_positions
            .as_deref()
            .map(unflatten)
            .unwrap_or_else(|| mesh.rest.clone()),
        v: o.initial_velocities
            .as_deref()
            .map(unflatten)
            .unwrap_or_else(|| vec![Vector3::zeros(); n]),
    };
    let mut obstacles = Obstacles::new(&scene.obstacles)?;
    let edges: Vec<(usize, usize, f64)> = mesh
        .edges()
        .iter()
        .map(|(e, _)| (e[0], e[1], (mesh.rest[e[0]] - mesh.rest[e[1]]).norm()))
        .collect();
    let adj = adjacency(n, &edges);
    let straight = straight_is_geodesic(&mesh.rest, &mesh.triangles, mesh.area());
    let mut self_collision = scene.self_collision.then(|| {
        let pairs: Vec<(usize, usize)> = edges.iter().map(|&(i, j, _)| (i, j)).collect();
        SelfCollision::new(n, &pairs, cloth.thickness)
    });
    let mut constraints = xpbd::Constraints::new(&cloth.springs, h);
    let mut scratch = xpbd::Scratch::new(n);
    let mut external = vec![Vector3::zeros(); n];
    let mut inv_mass: Vec<f64> = mesh.mass.iter().map(|m| 1.0 / m).collect();
    constraints.set_inverse_masses(&inv_mass);
    let mut projective = match o.integrator {
        Integrator::ProjectiveDynamics => Some(pd::Solver::new(
            &cloth.springs,
            &mesh.mass,
            h,
            o.iterations,
        )?),
        _ => None,
    };
    let mut backward = (o.integrator == Integrator::Implicit)
        .then(|| implicit::Solver::new(&cloth.springs, &mesh.mass, o.cg));
    let mut offsets: Vec<Vec<Vector3<f64>>> = grasps
        .iter()
        .map(|g| vec![Vector3::zeros(); g.particles.len()])
        .collect();
    let mut active = vec![false; grasps.len()];
    let mut targets: Vec<(usize, Vector3<f64>)> = Vec::new();
    let mut tether_list: Vec<Tether> = Vec::new();

    let mut times = Vec::with_capacity(frames);
    let mut markers = Vec::with_capacity(frames * o.markers.len() * 3);
    let mut positions = o
        .record_positions
        .then(|| Vec::with_capacity(frames * n * 3));
    let mut velocities = o
        .record_velocities
        .then(|| Vec::with_capacity(frames * n * 3));
    let mut max_strain: f64 = 0.0;
    let mut contacts = 0;
    let mut self_contacts = 0;

    let record = |state: &State,
                  frame: usize,
                  markers: &mut Vec<f64>,
                  positions: &mut Option<Vec<f64>>,
                  velocities: &mut Option<Vec<f64>>|
     -> Result<f64> {
        for (i, (x, v)) in state.x.iter().zip(&state.v).enumerate() {
            if !(x.iter().all(|c| c.is_finite()) && v.iter().all(|c| c.is_finite())) {
                return Err(Error::Simulation {
                    frame,
                    reason: format!("particle {i} has a non-finite state"),
                });
            }
            let speed = v.norm();
            if speed > o.max_speed {
                return Err(Error::Simulation {
                    frame,
                    reason: format!(
                        "particle {i} exploded: speed {speed:.3e} m/s exceeds max_speed {}",
                        o.max_speed
                    ),
                });
            }
        }
        write_markers(&o.markers, &mesh.triangles, &state.x, markers);
        if let Some(p) = positions {
            push_points(&state.x, p);
        }
        if let Some(v) = velocities {
            push_points(&state.v, v);
        }
        Ok(max_structural_strain(&cloth.springs, &state.x))
    };

    times.push(0.0);
    max_strain = max_strain.max(record(
        &state,
        0,
        &mut markers,
        &mut positions,
        &mut velocities,
    )?);
    for frame in 1..frames {
        let s0 = (frame - 1) as f64;
        if !obstacles.is_empty() || self_collision.is_some() {
            let dt = 1.0 / o.frame_rate;
            let slack = 0.5 * gravity.norm() * dt * dt + 1e-3;
            if !obstacles.is_empty() {
                let vmax = state.v.iter().map(|v| v.norm()).fold(0.0, f64::max);
                obstacles.find_candidates(
                    &state.x,
                    s0,
                    s0 + 1.0,
                    1.5 * vmax * dt + slack + cloth.thickness,
                );
            }
            if let Some(sc) = &mut self_collision {
                sc.find_pairs(&state.x, &state.v, &mesh.triangles, dt, slack);
            }
        }
        for sub in 0..o.substeps {
            let t0 = ((frame - 1) * o.substeps + sub) as f64 * h;
            let t1 = t0 + h;
            let s1 = s0 + (sub + 1) as f64 / o.substeps as f64;
            let mut changed = false;
            for (k, g) in grasps.iter().enumerate() {
                let now = g.active(t1);
                if now != active[k] {
                    changed = true;
                    active[k] = now;
                    if now && g.points == 1 {
                        let anchor = g.point(0, t0 * o.frame_rate);
                        for (slot, &p) in offsets[k].iter_mut().zip(&g.particles) {
                            *slot = state.x[p] - anchor;
                        }
                    }
                }
            }
            if changed {
                for (i, w) in inv_mass.iter_mut().enumerate() {
                    *w = 1.0 / mesh.mass[i];
                }
                let mut anchors = Vec::new();
                for (k, g) in grasps.iter().enumerate() {
                    if active[k] {
                        for &p in &g.particles {
                            inv_mass[p] = 0.0;
                            anchors.push(p);
                        }
                    }
                }
                constraints.set_inverse_masses(&inv_mass);
                if let Some(solver) = &mut projective {
                    solver.set_inverse_masses(&inv_mass)?;
                }
                tether_list = if o.long_range_attachments && o.integrator == Integrator::Xpbd {
                    tethers(&adj, &mesh.rest, &anchors, straight)
                } else {
                    Vec::new()
                };
            }
            targets.clear();
            for (k, g) in grasps.iter().enumerate() {
                if active[k] {
                    for (m, &p) in g.particles.iter().enumerate() {
                        let target = if g.points == 1 {
                            g.point(0, t1 * o.frame_rate) + offsets[k][m]
                        } else {
                            g.point(m, t1 * o.frame_rate)
                        };
                        targets.push((p, target));
                    }
                }
            }
            if let (0, Some(air)) = (sub, &scene.air) {
                external.iter_mut().for_each(|f| *f = Vector3::zeros());
                add_air_forces(
                    air,
                    air.velocity_at(t0, o.frame_rate),
                    &mesh.triangles,
                    &state.x,
                    &state.v,
                    &mut external,
                );
            }
            obstacles.move_to(s1);
            let last = sub + 1 == o.substeps;
            let (mut c_count, mut s_count) = (0, 0);
            let table = scene.table;
            let w = &inv_mass;
            let mut collide = |p: &mut [Vector3<f64>], x_prev: &[Vector3<f64>]| {
                if let Some(sc) = &mut self_collision {
                    s_count = sc.project(&mesh.triangles, w, p, x_prev);
                }
                c_count = obstacles.project(radius, w, p, x_prev);
                if let Some(t) = &table {
                    for i in 0..p.len() {
                        if w[i] > 0.0 && table_contact(t, radius, &mut p[i], &x_prev[i]) {
                            c_count += 1;
                        }
                    }
                }
            };
            let step = Substep {
                h,
                gravity,
                external: &external,
                inv_mass: &inv_mass,
                targets: &targets,
                velocity_damping: o.velocity_damping,
            };
            match o.integrator {
                Integrator::Xpbd => xpbd::step(
                    &constraints,
                    &tether_list,
                    &step,
                    &mut state,
                    &mut scratch,
                    &mut collide,
                ),
                Integrator::SymplecticEuler => symplectic::step(
                    &cloth.springs,
                    &mesh.mass,
                    &step,
                    &mut state,
                    &mut scratch,
                    &mut collide,
                ),
                Integrator::ProjectiveDynamics => {
                    if let Some(solver) = &mut projective {
                        pd::step(solver, &step, &mut state, &mut scratch, &mut collide);
                    }
                }
                Integrator::Implicit => {
                    if let Some(solver) = &mut backward {
                        implicit::step(solver, &step, &mut state, &mut scratch, &mut collide);
                    }
                }
            }
            if last {
                contacts = c_count;
                self_contacts = s_count;
            }
        }
        times.push(frame as f64 / o.frame_rate);
        max_strain = max_strain.max(record(
            &state,
            frame,
            &mut markers,
            &mut positions,
            &mut velocities,
        )?);
    }
    Ok(SimOutput {
        frames,
        times,
        markers,
        positions,
        velocities,
        final_state: state,
        stats: Stats {
            substeps: (frames - 1) * o.substeps,
            max_strain,
            contacts,
            self_contacts,
            cg_iterations: backward.as_ref().map_or(0, |s| s.iterations()),
            wall_time: clock.elapsed().as_secs_f64(),
        },
    })
}

/// Runs independent simulations in parallel (rayon); each result is bit-identical to running
/// that job alone with [`simulate`].
pub fn simulate_many(jobs: &[Job]) -> Vec<Result<SimOutput>> {
    jobs.par_iter()
        .map(|j| simulate(&j.cloth, &j.scene, &j.grasps, &j.options))
        .collect()
}
