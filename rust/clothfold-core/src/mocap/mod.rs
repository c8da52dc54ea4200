//! Motion-capture cleaning: labelling and ghost removal, the towel's edges, and gap filling by
//! the paper's edge reconstruction, temporal polynomials and principal components.

mod assignment;
mod clean;
mod edges;
mod fill_method;
mod gap_fill;
mod occlusion;
mod pca_fill;
mod polyfit;
mod spline_fill;
mod tracking;

pub use assignment::min_cost_assignment;
pub use clean::{clean, CleanOptions, Cleaned, Layout};
pub use edges::{check_corners, towel_edges, EdgeLayout};
pub use fill_method::{gaps, initial_methods, present_mask, FillMethod};
pub use gap_fill::{fill_edges, fit_edge, rebuild_edge, EdgeFillCounts, EdgeFit};
pub use occlusion::visible_cameras;
pub use pca_fill::{fill_pca, PcaOptions};
pub use polyfit::{polyder, polyfit, polyval};
pub use spline_fill::{check_labelled, check_times, fill_spline, SplineOptions};
pub use tracking::{track_markers, Tracking, TrackingOptions};
