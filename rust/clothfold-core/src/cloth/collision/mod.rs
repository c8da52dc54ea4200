//! Collision: the table and its friction, obstacles as rapier colliders, self-collision and the
//! triangle tree it searches.

pub mod contact;
pub mod obstacles;
pub mod self_collision;
pub mod stage;
pub mod triangle_planes;
pub mod triangle_tree;
