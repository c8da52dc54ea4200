//! The cloth simulator: a mass-spring sheet with air drag, table and obstacle contact with
//! friction, self-collision, grasps and markers, stepped by XPBD (production), projective
//! dynamics, implicit Euler with conjugate gradients, or symplectic Euler (reference).
//!
//! Grouped by role: the [`model`] (mesh, springs, attachments, air, grasps, markers), the
//! [`integrators`] and their solvers, [`collision`] (table, obstacles, self-collision), and a
//! [`simulation`] run that ties them together. The arrows point one way: `simulation` uses the
//! other three, `integrators` and `collision` use at most `model`, and `model` uses none.

pub mod collision;
pub mod integrators;
pub mod model;
mod simd;
pub mod simulation;
#[cfg(test)]
mod test_rng;

pub use collision::contact::Table;
pub use collision::obstacles::{Obstacle, Shape};
pub use integrators::{Integrator, ProjectiveDynamicsSettings, State, XpbdSettings};
pub use model::aero::Air;
pub use model::grasp::Grasp;
pub use model::markers::Marker;
pub use model::mesh::{grid, Mesh, Plane};
pub use model::springs::{grid_springs, mesh_springs, Material, Spring, SpringKind};
pub use simulation::{simulate, simulate_many, Cloth, Job, Options, Scene, SimOutput, Stats};
