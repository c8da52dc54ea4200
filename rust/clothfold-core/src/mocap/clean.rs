//! The whole cleaning of one capture: labelling and ghost removal, the towel's edges, then gap
//! filling by the chosen methods in order.

use nalgebra::Point3;

use super::edges::{check_corners, towel_edges};
use super::fill_method::{initial_methods, FillMethod};
use super::gap_fill::fill_edges;
use super::pca_fill::{fill_pca, PcaOptions};
use super::spline_fill::{check_times, fill_spline, SplineOptions};
use super::tracking::{track_markers, TrackingOptions};
use crate::error::{Error, Result};

/// How the capture is laid out: a towel's edge ring or markers with no known structure.
#[derive(Debug, Clone, PartialEq)]
pub enum Layout {
    /// Any capture: markers keep the order of frame 0.
    Free,
    /// A towel: markers are put in ring order; `corners` (ring positions) are found from
    /// frame 0 when `None`.
    Towel {
        /// Ring positions of the four corners, or `None` to detect them.
        corners: Option<[usize; 4]>,
    },
}

/// Options of [`clean`].
#[derive(Debug, Clone, PartialEq)]
pub struct CleanOptions {
    /// Number of true markers `K`.
    pub n_markers: usize,
    /// Labelling and ghost removal.
    pub tracking: TrackingOptions,
    /// Towel or free layout.
    pub layout: Layout,
    /// Fill methods, tried in this order on what is still missing.
    pub methods: Vec<FillMethod>,
    /// Present markers an edge needs for the paper's cubic (≥ 4).
    pub min_edge_points: usize,
    /// How far (ring positions) the edge cubic may extrapolate beyond the present markers.
    pub max_extrapolation: usize,
    /// Temporal polynomial fill.
    pub spline: SplineOptions,
    /// PCA fill.
    pub pca: PcaOptions,
}

impl Default for CleanOptions {
    fn default() -> Self {
        CleanOptions {
            n_markers: 28,
            tracking: TrackingOptions::default(),
            layout: Layout::Towel { corners: None },
            methods: vec![FillMethod::Edge, FillMethod::Spline, FillMethod::Pca],
            min_edge_points: 4,
            max_extrapolation: 1,
            spline: SplineOptions::default(),
            pca: PcaOptions::default(),
        }
    }
}

/// A cleaned capture.
#[derive(Debug, Clone, PartialEq)]
pub struct Cleaned {
    /// Labelled points `(T, K, 3)` (ring order for a towel), NaN only where nothing filled.
    pub points: Vec<f64>,
    /// `(T, K)` [`FillMethod`] codes.
    pub methods: Vec<u8>,
    /// `(T, K)` input slot of each sample, `-1` where it was not observed.
    pub source: Vec<i64>,
    /// `(T,)` false positives removed per frame.
    pub ghosts: Vec<u32>,
    /// `order[r]`: the frame-0 label (order of present points in frame 0) of output marker `r`.
    pub order: Vec<usize>,
    /// The towel's corners (ring positions), `None` for a free layout.
    pub corners: Option<[usize; 4]>,
    /// `(frame, edge)` pairs the paper's edge reconstruction could not rebuild.
    pub edge_failures: usize,
    /// `(frame, edge)` pairs with missing markers, the denominator of the failure rate.
    pub edge_attempts: usize,
}

/// Cleans raw unlabelled points `(T, P, 3)` (NaN = empty slot) recorded at `times (T,)`.
///
/// # Errors
/// Invalid times, shapes or options, a frame 0 without exactly `n_markers` points, or `"edge"`
/// among the methods of a free layout.
pub fn clean(times: &[f64], raw: &[f64], slots: usize, options: &CleanOptions) -> Result<Cleaned> {
    check_times(times)?;
    let frames = times.len();
    let k = options.n_markers;
    if raw.len() != frames * slots * 3 {
        return Err(Error::shape(
            "points",
            format!("({frames}, P, 3) matching times"),
            format!("{} values for P = {slots}", raw.len()),
        ));
    }
    if options.methods.contains(&FillMethod::Edge) && options.layout == Layout::Free {
        return Err(Error::invalid("methods", "'edge' needs the towel layout"));
    }
    let tracked = track_markers(raw, frames, slots, k, &options.tracking)?;
    let (order, corners) = match &options.layout {
        Layout::Free => ((0..k).collect::<Vec<_>>(), None),
        Layout::Towel { corners } => {
            let frame0: Vec<Point3<f64>> = tracked.points[..3 * k]
                .chunks_exact(3)
                .map(|c| Point3::new(c[0], c[1], c[2]))
                .collect();
            let found = towel_edges(&frame0)?;
            let c = match corners {
                Some(c) => check_corners(c, k)?,
                None => found.corners,
            };
            (found.order, Some(c))
        }
    };
    let mut points = vec![0.0; frames * k * 3];
    let mut source = vec![-1i64; frames * k];
    for t in 0..frames {
        for (r, &l) in order.iter().enumerate() {
            let (o, i) = ((t * k + r) * 3, (t * k + l) * 3);
            points[o..o + 3].copy_from_slice(&tracked.points[i..i + 3]);
            source[t * k + r] = tracked.source[t * k + l];
        }
    }
    let mut methods = initial_methods(&points);
    let (mut edge_failures, mut edge_attempts) = (0, 0);
    for method in &options.methods {
        if !methods.contains(&(FillMethod::Missing as u8)) {
            break;
        }
        match method {
            FillMethod::Edge => {
                if let Some(c) = &corners {
                    let counts = fill_edges(
                        &mut points,
                        &mut methods,
                        frames,
                        k,
                        c,
                        options.min_edge_points,
                        options.max_extrapolation,
                    )?;
                    edge_failures = counts.failures;
                    edge_attempts = counts.attempts;
                }
            }
            FillMethod::Spline => {
                fill_spline(times, &mut points, &mut methods, k, &options.spline)?;
            }
            FillMethod::Pca => {
                fill_pca(&mut points, &mut methods, frames, k, &options.pca)?;
            }
            FillMethod::Observed | FillMethod::Missing => {
                return Err(Error::invalid(
                    "methods",
                    format!("{:?} is not a fill method", method.name()),
                ));
            }
        }
    }
    Ok(Cleaned {
        points,
        methods,
        source,
        ghosts: tracked.ghosts,
        order,
        corners,
        edge_failures,
        edge_attempts,
    })
}
