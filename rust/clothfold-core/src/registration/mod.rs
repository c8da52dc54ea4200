//! Rigid registration of point clouds and the towel paper's reward (Algorithm 1).

mod error_bound;
mod icp;
mod kabsch;
mod kdtree;
mod nearest;
mod qcp;
mod reward;
mod rigid;
mod ring_permutations;
mod starts;
pub mod synthetic;

pub use icp::{icp, IcpOptions, IcpResult, Restarts};
pub use kabsch::{kabsch, kabsch_unchecked};
pub use kdtree::KdTree;
pub use nearest::{NearestNeighbours, Soa};
pub use reward::{
    min_error, reward_from_error_m, rewards, ErrorMethod, MatchResult, ERROR_SCALE_MM,
};
pub use rigid::Rigid;
pub use ring_permutations::ring_permutations;
pub use starts::{principal_axes_starts, so3_grid, starts_between, PrincipalFrame};
