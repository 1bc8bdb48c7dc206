//! Why an approximation request fails: [`ApproxError`].

use crate::mesh::MeshError;
use thiserror::Error;

/// Why an approximation request cannot be carried out.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ApproxError {
    /// The mesh is not usable as is.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// `k = 0` was requested.
    #[error("k must be at least 1")]
    ZeroK,
    /// More proxies than faces were requested.
    #[error("k = {k} exceeds the number of faces ({faces})")]
    KExceedsFaces {
        /// Requested k.
        k: usize,
        /// Number of faces.
        faces: usize,
    },
    /// Fewer proxies than connected components were requested.
    #[error(
        "k = {k} is below the number of connected components ({components}): every component \
         needs its own proxy (use k >= {components}, or --raise-k / raise_k to raise k)"
    )]
    KBelowComponents {
        /// Requested k.
        k: usize,
        /// Number of components.
        components: usize,
    },
    /// The weights array does not have one entry per face.
    #[error("expected {expected} weights (one per face), got {got}")]
    WeightsLength {
        /// Number of faces.
        expected: usize,
        /// Number of weights given.
        got: usize,
    },
    /// A weight is negative or not finite.
    #[error("weight of face {face} is {value}; weights must be finite and >= 0")]
    InvalidWeight {
        /// Face index (input order).
        face: usize,
        /// The offending value.
        value: f64,
    },
    /// A numeric option is out of its range.
    #[error("{name} = {value} is invalid: expected {expected}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What is expected.
        expected: &'static str,
    },
    /// A proxy index is out of range.
    #[error("no proxy {index}: there are {count}")]
    NoSuchProxy {
        /// The index given.
        index: usize,
        /// Number of proxies.
        count: usize,
    },
    /// A face index is out of range.
    #[error("no face {index}: there are {count}")]
    NoSuchFace {
        /// The index given.
        index: usize,
        /// Number of faces.
        count: usize,
    },
    /// Explicit seeds leave a component without a proxy, or repeat a face.
    #[error("invalid seeds: {0}")]
    InvalidSeeds(String),
    /// The two regions to merge do not touch, so their union would not be connected.
    #[error("regions {0} and {1} are not adjacent")]
    NotAdjacent(usize, usize),
    /// The region cannot be split (it has a single face).
    #[error("region {0} has a single face and cannot be split")]
    CannotSplit(usize),
    /// The elements given to [`crate::Approximator::from_elements`] are not usable.
    #[error("invalid elements: {0}")]
    InvalidElements(String),
    /// Meshing was asked of an approximator built from elements that are not a triangle mesh.
    #[error(
        "meshing needs a triangle mesh: this approximator was built from elements (e.g. the \
         points of a point cloud), which have no surface to mesh"
    )]
    NotAMesh,
    /// An operation needs a partition but `seed` has not been called.
    #[error("no partition yet: call seed first")]
    NotSeeded,
    /// The computation was stopped through its [`crate::Cancel`] token; the approximator keeps the
    /// state of the last completed step.
    #[error("cancelled")]
    Cancelled,
    /// The mesh's size makes its distortion unrepresentable in `f64` (the L² distortion grows
    /// as length⁴, L²,¹ as length²), or its bounding box is not finite.
    #[error(
        "the mesh's bounding-box diagonal is {diagonal:e}: its {metric} distortion (in units of \
         length^{power}) is out of the range of 64-bit floats; rescale the mesh"
    )]
    UnrepresentableScale {
        /// The bounding-box diagonal.
        diagonal: f64,
        /// The metric's name.
        metric: &'static str,
        /// The power of length the distortion scales with.
        power: i32,
    },
}
