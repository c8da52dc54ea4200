//! The cloth model: the mesh and its particle masses, the springs, the long-range attachments,
//! the air, the grasps and the markers.

pub mod aero;
pub mod attachments;
pub mod grasp;
pub mod markers;
pub mod mesh;
pub mod springs;
