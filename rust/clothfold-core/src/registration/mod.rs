//! Rigid registration of point clouds and the towel paper's reward (Algorithm 1).

mod candidates;
mod icp;
mod kabsch;
mod kdtree;
mod nearest;
mod qcp;
mod reward;
mod rigid;

pub use candidates::{
    principal_axes_starts, ring_permutations, so3_grid, starts_between, PrincipalFrame,
};
pub use icp::{icp, IcpOptions, IcpResult, Restarts};
pub use kabsch::{kabsch, kabsch_unchecked};
pub use kdtree::KdTree;
pub use nearest::{NearestNeighbours, Soa};
pub use reward::{
    min_error, reward_from_error_m, rewards, ErrorMethod, MatchResult, ERROR_SCALE_MM,
};
pub use rigid::Rigid;
