//! Trajectories in time: resampling to a rate and to the paper's fixed-length vectors.

mod resample;

pub use resample::{resample, resample_at, to_fixed, Interpolation};
