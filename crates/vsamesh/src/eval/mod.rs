//! Evaluation: how close two surfaces are (Hausdorff, mean and RMS distances by Metro's
//! vertex + edge + face sampling and exact point–triangle distances), and the distortion of a
//! labelled mesh.
//!
//! * [`hausdorff`] — symmetric and one-sided surface distances between two meshes
//!   ([`DistanceOptions`] → [`DistanceReport`]).
//! * [`distortion`] — the L² or L²,¹ distortion of a partition given as face labels
//!   ([`DistortionReport`]); [`parse_labels`] reads a labels file.
//! * [`sampling`] — deterministic surface samples: area-uniform on faces, evenly spaced on
//!   edges.
//! * `bound` — a certified upper bound on a one-sided Hausdorff distance (branch and bound).
//! * [`bvh`] — a bounding-volume hierarchy for closest-point queries.
//! * [`distance`] — exact closest points on triangles and segments.

mod bound;
pub mod bvh;
pub mod distance;
mod distortion;
pub(crate) mod hausdorff;
pub mod sampling;

pub use bvh::{Bvh, Closest};
pub use distortion::{distortion, parse_labels, DistortionReport, RegionDistortion};
pub use hausdorff::{
    hausdorff, one_sided, DistanceOptions, DistanceReport, OneSided, SampleKind, Sampling,
    UnknownSampling, DEFAULT_SAMPLES, UPPER_BOUND_TOLERANCE,
};
pub use sampling::{sample_edges, sample_surface, EdgeSamples, Samples};

use thiserror::Error;

/// Why an evaluation cannot be carried out.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EvalError {
    /// A surface to sample has no area (every face degenerate), or an area that overflows.
    #[error("mesh {mesh} has no finite positive surface area ({area}): it cannot be sampled")]
    ZeroArea {
        /// Which mesh: `"A"`, `"B"`, or `"input"` for a single mesh.
        mesh: &'static str,
        /// Its total area (0, or infinite for coordinates near the `f64` range).
        area: f64,
    },
    /// A surface whose edges are to be sampled has no finite positive total edge length
    /// (possible only for coordinates near the `f64` range: a surface with area has edges).
    #[error("mesh {mesh} has no finite positive total edge length ({length}): its edges cannot be sampled")]
    NoEdgeLength {
        /// Which mesh: `"A"`, `"B"`, or `"input"` for a single mesh.
        mesh: &'static str,
        /// Its total edge length.
        length: f64,
    },
    /// The labels do not have one entry per face.
    #[error("expected {expected} labels (one per face), got {got}")]
    LabelCount {
        /// Number of faces.
        expected: usize,
        /// Number of labels given.
        got: usize,
    },
    /// A labels file holds something other than a non-negative 32-bit integer.
    #[error("line {line} of the labels: {token:?} is not a label (a non-negative 32-bit integer)")]
    BadLabel {
        /// 1-based line number.
        line: usize,
        /// The offending token (at most 40 characters).
        token: String,
    },
    /// An option is out of its range.
    #[error("{name} = {value} is invalid: expected {expected}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What is expected.
        expected: &'static str,
    },
}

impl EvalError {
    /// Names the mesh a [`EvalError::ZeroArea`] or [`EvalError::NoEdgeLength`] is about.
    fn on_mesh(self, name: &'static str) -> Self {
        match self {
            EvalError::ZeroArea { area, .. } => EvalError::ZeroArea { mesh: name, area },
            EvalError::NoEdgeLength { length, .. } => {
                EvalError::NoEdgeLength { mesh: name, length }
            }
            other => other,
        }
    }
}
