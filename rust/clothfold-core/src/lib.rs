//! Numerics of clothfold: point-cloud registration, motion-capture cleaning, resampling and the
//! mass-spring cloth simulator.
//!
//! This crate never sees Python. Every public function takes plain slices or nalgebra types,
//! validates its input and returns a [`Result`]; the bindings crate `clothfold-py` converts
//! arrays, releases the GIL and maps [`Error`] onto the Python exception tree in one place.
//!
//! Arrays cross the boundary flattened in C order: a cloud of `n` points is a `&[f64]` of
//! length `3 n` (`x0, y0, z0, x1, …`), a stack of `s` clouds of `k` points is `3 s k` values.
#![warn(missing_docs)]

pub mod cloth;
pub mod error;
pub mod mocap;
pub mod registration;
pub mod trajectory;
pub mod validate;

pub use error::{Error, Result};
