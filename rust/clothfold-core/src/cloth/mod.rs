//! The cloth simulator: a mass-spring sheet with air drag, table and obstacle contact with
//! friction, self-collision, grasps and markers, stepped by XPBD (production), projective
//! dynamics, implicit Euler with conjugate gradients, or symplectic Euler (reference).

pub mod aero;
pub mod attachments;
pub mod cg;
pub mod contact;
pub mod envelope;
pub mod grasp;
pub mod implicit;
pub mod integrator;
pub mod markers;
pub mod mesh;
pub mod obstacles;
pub mod pd;
pub mod self_collision;
mod simd;
pub mod simulate;
pub mod springs;
pub mod symplectic;
#[cfg(test)]
mod test_rng;
pub mod triangle_tree;
pub mod xpbd;

pub use aero::Air;
pub use contact::Table;
pub use grasp::Grasp;
pub use integrator::{Integrator, State};
pub use markers::Marker;
pub use mesh::{grid, Mesh, Plane};
pub use obstacles::{Obstacle, Shape};
pub use simulate::{simulate, simulate_many, Cloth, Job, Options, Scene, SimOutput, Stats};
pub use springs::{grid_springs, mesh_springs, Material, Spring, SpringKind};
