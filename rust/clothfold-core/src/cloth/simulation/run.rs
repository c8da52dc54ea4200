//! A whole simulation: frames of substeps, grasps switching on and off, contact, recording.

use std::time::Instant;

use nalgebra::Vector3;
use rayon::prelude::*;

use crate::cloth::collision::stage::ContactStage;
use crate::cloth::integrators::{Scratch, State, Stepper, Substep};
use crate::cloth::model::aero::add_air_forces;
use crate::cloth::model::grasp::Grasp;
use crate::cloth::simulation::holds::Holds;
use crate::cloth::simulation::inputs::{validate, Cloth, Job, Options, Scene};
use crate::cloth::simulation::recording::{Recording, SimOutput, Stats};
use crate::error::Result;

fn unflatten(flat: &[f64]) -> Vec<Vector3<f64>> {
    flat.chunks_exact(3)
        .map(|c| Vector3::new(c[0], c[1], c[2]))
        .collect()
}

/// Runs one simulation.
///
/// Each output frame of `1 / frame_rate` is split into `substeps` equal steps. A step samples
/// the grasp paths, obstacle poses and air at its end time, lets the method advance the
/// particles, and the contact stage keeps them out of the table and obstacles (and each other).
/// A non-finite state or a speed above `max_speed` stops the run with
/// [`crate::Error::Simulation`] naming the frame.
pub fn simulate(cloth: &Cloth, scene: &Scene, grasps: &[Grasp], o: &Options) -> Result<SimOutput> {
    validate(cloth, scene, grasps, o)?;
    let clock = Instant::now();
    let mesh = &cloth.mesh;
    let n = mesh.len();
    let frames = (o.duration * o.frame_rate + 1e-9).floor() as usize + 1;
    let h = 1.0 / (o.frame_rate * o.substeps as f64);
    let gravity = Vector3::from(scene.gravity);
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
    let edges: Vec<(usize, usize, f64)> = mesh
        .edges()
        .iter()
        .map(|(e, _)| (e[0], e[1], (mesh.rest[e[0]] - mesh.rest[e[1]]).norm()))
        .collect();
    let mut contact = ContactStage::new(
        &scene.obstacles,
        scene.table,
        scene.self_collision,
        n,
        &edges,
        cloth.thickness,
    )?;
    let mut stepper = Stepper::new(&o.integrator, mesh, &cloth.springs, &edges, h)?;
    let mut scratch = Scratch::new(n);
    let mut external = vec![Vector3::zeros(); n];
    let mut holds = Holds::new(grasps, &mesh.mass);
    let mut recording = Recording::new(
        frames,
        n,
        &o.markers,
        &mesh.triangles,
        &cloth.springs,
        o.max_speed,
        (o.record_positions, o.record_velocities),
    );
    let (mut contacts, mut self_contacts) = (0, 0);

    recording.record(0, 0.0, &state)?;
    for frame in 1..frames {
        let s0 = (frame - 1) as f64;
        contact.find_candidates(
            &state.x,
            &state.v,
            &mesh.triangles,
            (s0, o.frame_rate),
            &gravity,
        );
        for sub in 0..o.substeps {
            let t0 = ((frame - 1) * o.substeps + sub) as f64 * h;
            let t1 = t0 + h;
            let s1 = s0 + (sub + 1) as f64 / o.substeps as f64;
            if holds.switch(t0, t1, o.frame_rate, &state.x) {
                stepper.hold(holds.inv_mass(), holds.anchors())?;
            }
            holds.place(t1, o.frame_rate);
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
            contact.move_to(s1);
            let w = holds.inv_mass();
            let mut counts = (0, 0);
            let mut collide = |p: &mut [Vector3<f64>], x_prev: &[Vector3<f64>]| {
                counts = contact.project(&mesh.triangles, w, p, x_prev);
            };
            let step = Substep {
                h,
                gravity,
                external: &external,
                inv_mass: w,
                targets: holds.targets(),
                velocity_damping: o.velocity_damping,
            };
            stepper.step(&step, &mut state, &mut scratch, &mut collide);
            if sub + 1 == o.substeps {
                (contacts, self_contacts) = counts;
            }
        }
        recording.record(frame, frame as f64 / o.frame_rate, &state)?;
    }
    Ok(SimOutput {
        frames,
        times: recording.times,
        markers: recording.marker_positions,
        positions: recording.positions,
        velocities: recording.velocities,
        final_state: state,
        stats: Stats {
            substeps: (frames - 1) * o.substeps,
            max_strain: recording.max_strain,
            contacts,
            self_contacts,
            cg_iterations: stepper.cg_iterations(),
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
