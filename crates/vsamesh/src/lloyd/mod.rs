//! The Lloyd loop (paper §3): seeding, alternating flooding and fitting, and the interactive
//! proxy operations of §3.5 (insertion, deletion by merging, splitting, teleportation).
//!
//! [`Approximator`] is the stateful engine — build it once per mesh, then `seed`, `run`,
//! `add_proxies`, `merge_best`, `teleport`… in any order; [`partition()`] is the one-call
//! pipeline driven by [`PartitionOptions`].
//!
//! Invariant between calls: every face carries a label `< k`, regions are edge-connected and
//! non-empty, each proxy is the best fit of its region, and the per-region statistics (error,
//! next seed, worst face) are those of the current labels and proxies.
//!
//! Internally faces are stored in Morton order (see [`crate::partition::order`]); every face id
//! and array crossing the public API is in input order.

mod ellipses;
pub use ellipses::ProxyEllipse;
mod operations;
pub use operations::MergeCandidate;
pub mod options;
mod seeding;

pub use options::{
    Assignment, ModelOptions, PartitionOptions, Seeding, UnknownAssignment, UnknownSeeding,
    DEFAULT_ITERATIONS, DEFAULT_K, DEFAULT_REFINE_ITERATIONS, DEFAULT_SEED, DEFAULT_TELEPORT_EVERY,
    DEFAULT_TELEPORT_MAX,
};

use crate::cancel::Cancel;
use crate::geometry::{self, Vec3};
use crate::graph::{self, Elements, Neighbours};
use crate::mesh::topology::{Topology, NO_FACE};
use crate::mesh::{MeshError, TriMesh};
use crate::metric::{self, FaceData, MetricKind, Moments, Plane};
use crate::metric::{L2Face, L2, L21};
use crate::partition::{self, order, FloodQueue, Node, RegionStats, RelaxScratch, UNASSIGNED};
use crate::proxy::Proxy;
use crate::smoothing;
use crate::with_metric;
use rayon::prelude::*;
use std::ops::ControlFlow;
use std::time::Instant;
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
    /// The elements given to [`Approximator::from_elements`] are not usable.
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
    /// The computation was stopped through its [`Cancel`] token; the approximator keeps the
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

/// Lengths are normalised by a power of two (exact: no rounding) when the bounding-box
/// diagonal is outside `[2^-SCALE_BAND, 2^SCALE_BAND]`: the flood records hold `f32`s of areas
/// (L²,¹) and of length⁴ (L²), which under- or overflow on extreme coordinates (measured: a
/// 2^-100-scaled sphere gave 22x the error). Inside the band nothing is scaled, so typical
/// meshes compute exactly what they did before.
const SCALE_BAND: i32 = 20;

/// The exponent `e` such that lengths are computed as `length · 2^e` internally: 0 inside the
/// band, otherwise the one that brings the diagonal into `[1, 2)`.
fn scale_exponent(diagonal: f64) -> i32 {
    if diagonal == 0.0 || (diagonal >= 2f64.powi(-SCALE_BAND) && diagonal <= 2f64.powi(SCALE_BAND))
    {
        0
    } else {
        -(diagonal.log2().floor() as i32)
    }
}

/// The element graph of an engine, internal order.
struct Graph {
    neighbors: Vec<[u32; 3]>,
    extra: Neighbours,
    component: Vec<u32>,
    num_components: usize,
}

/// The internal frame of coordinates: positions relative to the bounding-box center, scaled
/// by a power of two (see [`SCALE_BAND`]).
struct Frame {
    origin: Vec3,
    length_scale: f64,
    error_unit: f64,
}

impl Frame {
    /// The frame of the bounding box `(lo, hi)` for `metric`, or
    /// [`ApproxError::UnrepresentableScale`].
    fn new((lo, hi): (Vec3, Vec3), metric: MetricKind) -> Result<Self, ApproxError> {
        let origin = geometry::scale(geometry::add(lo, hi), 0.5);
        let diagonal = geometry::norm(geometry::sub(hi, lo));
        let exponent = scale_exponent(diagonal);
        let power = match metric {
            MetricKind::L21 => 2,
            MetricKind::L2 => 4,
        };
        let length_scale = 2f64.powi(exponent);
        let error_unit = 2f64.powi(-power * exponent);
        // the distortion of a unit-sized shape must stay representable once converted back
        let representable = diagonal.is_finite()
            && length_scale.is_finite()
            && error_unit.is_normal()
            && (diagonal == 0.0 || (diagonal * length_scale).is_normal());
        if !representable {
            return Err(ApproxError::UnrepresentableScale {
                diagonal,
                metric: metric.name(),
                power,
            });
        }
        Ok(Self {
            origin,
            length_scale,
            error_unit,
        })
    }

    /// An input position in the frame.
    fn local(&self, p: Vec3) -> Vec3 {
        geometry::scale(geometry::sub(p, self.origin), self.length_scale)
    }

    /// The Morton order of `n` elements by their (input) centroids: the permutation
    /// (internal → input), its inverse, and the centroids in the frame, internal order.
    // Built one array at a time, each input-order temporary dropped as soon as its
    // internal-order copy exists: the constructor is the pipeline's peak of memory.
    fn order(
        &self,
        n: usize,
        centroid: impl Fn(usize) -> Vec3 + Sync + Send,
    ) -> (Vec<u32>, Vec<u32>, Vec<Vec3>) {
        let (perm, centroid) = {
            let centroids_in: Vec<Vec3> = (0..n).into_par_iter().map(&centroid).collect();
            let perm = order::morton_order(&centroids_in);
            let centroid: Vec<Vec3> = perm
                .par_iter()
                .map(|&f| self.local(centroids_in[f as usize]))
                .collect();
            (perm, centroid)
        };
        let mut inv = vec![0u32; n];
        for (i, &f) in perm.iter().enumerate() {
            inv[f as usize] = i as u32;
        }
        (perm, inv, centroid)
    }

    /// Vertices renumbered by first use in internal element order, so that an element's
    /// corners sit near those of its Morton neighbours: positions in the frame, and the
    /// corners of each element, internal order.
    fn renumber(
        &self,
        input: &[Vec3],
        corners: &[[u32; 3]],
        perm: &[u32],
    ) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut new_id = vec![u32::MAX; input.len()];
        let mut positions = Vec::with_capacity(input.len());
        let triangles: Vec<[u32; 3]> = perm
            .iter()
            .map(|&f| {
                corners[f as usize].map(|v| {
                    let id = &mut new_id[v as usize];
                    if *id == u32::MAX {
                        *id = positions.len() as u32;
                        positions.push(self.local(input[v as usize]));
                    }
                    *id
                })
            })
            .collect();
        positions.shrink_to_fit();
        (positions, triangles)
    }
}

/// A finished partition, in input face order.
#[derive(Debug, Clone, PartialEq)]
pub struct Partition {
    /// `#F` region labels in `0..k`.
    pub labels: Vec<u32>,
    /// `k` proxies; `proxies[l]` belongs to the faces labelled `l`.
    pub proxies: Vec<Proxy>,
    /// Total distortion `Σ E(R_i, P_i)`.
    pub error: f64,
    /// Distortion right after seeding (before the first Lloyd iteration).
    pub seeding_error: f64,
    /// Distortion after each Lloyd iteration since seeding.
    pub history: Vec<f64>,
    /// The metric used.
    pub metric: MetricKind,
    /// `Some(k)` when the requested k was raised to the number of components.
    pub k_raised_from: Option<usize>,
    /// Wall-clock seconds spent seeding.
    pub seeding_s: f64,
    /// Wall-clock seconds spent in Lloyd iterations after seeding.
    pub iterations_s: f64,
    /// The absolute distortion the error-target search aimed at (`max_error`, or
    /// `max_relative_error` times the one-proxy-per-component error, whichever is smaller);
    /// `None` without a target.
    pub target_error: Option<f64>,
    /// Whether the distortion reached `target_error`: `Some(false)` when the bound `k` (or a
    /// partition that no insertion can refine) stopped the search first; `None` without a
    /// target.
    pub target_met: Option<bool>,
}

impl Partition {
    /// Number of proxies.
    pub fn k(&self) -> usize {
        self.proxies.len()
    }

    /// The warning both front ends print when a distortion target was not met, `None`
    /// otherwise.
    pub fn target_warning(&self) -> Option<String> {
        match (self.target_met, self.target_error) {
            (Some(false), Some(target)) => {
                let ratio = if target > 0.0 {
                    format!(" ({:.1}x the target)", self.error / target)
                } else {
                    String::new()
                };
                Some(format!(
                    "the distortion target {target:.6e} was not met: the search stopped at \
                     k = {} with error {:.6e}{ratio}; raise the bound k (or leave it unset)",
                    self.k(),
                    self.error,
                ))
            }
            _ => None,
        }
    }
}

/// The flood records, by metric.
#[derive(Debug, Clone)]
enum Nodes {
    L21(Vec<Node<[f32; 4]>>),
    L2(Vec<Node<L2Face>>),
}

/// The stateful VSA engine for one mesh.
#[derive(Debug, Clone)]
pub struct Approximator {
    metric: MetricKind,
    data: FaceData,
    /// Unweighted face areas, internal order, when weights make them differ from
    /// `data.area` (`None` otherwise: no second copy); read through [`Self::raw_area`].
    raw_area: Option<Vec<f64>>,
    /// `#F` neighbour triples (internal ids, [`NO_FACE`] across barriers).
    neighbors: Vec<[u32; 3]>,
    /// Extra neighbours beyond the edge ones (internal ids; empty for a plain mesh): the
    /// flood, the relaxation, merges and components walk them too.
    extra: Neighbours,
    /// Whether the elements are a mesh's triangles (`false`: built by
    /// [`Approximator::from_elements`], which meshing does not apply to).
    triangles: bool,
    /// The flood's per-face records (rebuilt when weights or normals change).
    nodes: Nodes,
    component: Vec<u32>,
    num_components: usize,
    /// Internal position → input face index.
    perm: Vec<u32>,
    /// Input face index → internal position.
    inv: Vec<u32>,
    labels: Vec<u32>,
    planes: Vec<Plane>,
    moments: Vec<Moments>,
    stats: Vec<RegionStats>,
    seeding_error: f64,
    history: Vec<f64>,
    queue: FloodQueue,
    teleport_every: usize,
    teleport_max: usize,
    assignment: Assignment,
    relax: RelaxScratch,
    /// Whether boundary steps have left the statistics (and the moments' rounding) behind
    /// the labels; [`Approximator::settle`] catches up.
    stale: bool,
    /// Whether the labels come from an iteration (set by a flood step, cleared by every other
    /// change of the partition): boundary relaxation starts from a flooded partition.
    flooded: bool,
    /// While `stale`: each region's distortion as its moments give it.
    fit_errors: Vec<f64>,
    /// Polled between steps of the long operations (see [`crate::cancel`]).
    cancel: Cancel,
    /// Internal length = input length × `length_scale` (a power of two, see
    /// [`SCALE_BAND`]); every distortion, area and position crossing the public API is
    /// converted back.
    length_scale: f64,
    /// Public distortion = internal distortion × `error_unit` (`length_scale^-p`, p = 2 for
    /// L²,¹ and 4 for L²).
    error_unit: f64,
}

impl Approximator {
    /// Prepares the per-face data of `mesh` (areas, normals, centroids, adjacency, Morton
    /// order, weights, optional normal smoothing). O(F log F).
    ///
    /// Fails on faces that repeat a vertex ([`MeshError::RepeatedIndex`]; the load-time repair
    /// removes them) and on invalid weights.
    pub fn new(mesh: &TriMesh, options: &ModelOptions) -> Result<Self, ApproxError> {
        let nf = mesh.num_faces();
        for (face, t) in mesh.triangles().iter().enumerate() {
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                return Err(MeshError::RepeatedIndex { face, indices: *t }.into());
            }
        }
        if let Some(w) = &options.weights {
            validate_weights(w, nf)?;
        }
        let frame = Frame::new(mesh.bounding_box(), options.metric)?;
        let (perm, inv, centroid) = frame.order(nf, |f| {
            let [a, b, c] = mesh.corners(f);
            geometry::scale(geometry::add(geometry::add(a, b), c), 1.0 / 3.0)
        });
        let (positions, triangles) = frame.renumber(mesh.positions(), mesh.triangles(), &perm);

        // the adjacency of the renumbered faces is that of the input, renumbered (it depends
        // on which faces share which edges only); built in internal order it is built with
        // the locality of that order, and its components come numbered by their first face
        // in internal order
        let Topology {
            neighbors,
            component,
            num_components,
            ..
        } = Topology::from_triangles(&triangles, positions.len());

        let (area, raw_normal): (Vec<f64>, Vec<Vec3>) = triangles
            .par_iter()
            .map(|t| {
                let c = t.map(|v| positions[v as usize]);
                let av = geometry::triangle_area_vector(c[0], c[1], c[2]);
                let a = geometry::norm(av);
                let n = if a > 0.0 {
                    geometry::normalize(av).unwrap_or([0.0; 3])
                } else {
                    [0.0; 3]
                };
                (a, n)
            })
            .unzip();
        // smoothing shapes the L2,1 normal field only (§3.5); L2 reads positions, and its seed
        // planes and normal orientation use the true face normals
        let normal = match (&options.smoothing, options.metric) {
            (Some(s), MetricKind::L21) => {
                smoothing::smooth_normals(&raw_normal, &area, &neighbors, s)
            }
            _ => raw_normal,
        };
        let data = FaceData {
            origin: frame.origin,
            area,
            normal,
            centroid,
            positions,
            triangles,
        };
        let graph = Graph {
            neighbors,
            extra: Neighbours::none(),
            component,
            num_components,
        };
        Ok(Self::assemble(
            options, data, graph, perm, inv, &frame, true,
        ))
    }

    /// Prepares the engine for arbitrary elements — triangles, or points of a point cloud —
    /// with their own neighbour graph: the constructor for inputs that are not a [`TriMesh`].
    ///
    /// Every element has an area weight, a unit normal and three corners (see [`Elements`]:
    /// a point element's three corners are the same point, which makes its L² moments those
    /// of a point mass, `a·p` and `a·p pᵀ`, and its L² error `a·d²` for the distance `d` of
    /// the point to the proxy); its neighbours are `elements.neighbours` only (no edge
    /// adjacency is derived from shared corners). L²,¹ uses `area · normal`. The options'
    /// weights multiply the areas; normal smoothing does not apply (it walks mesh edges) and
    /// is refused. Regions are connected in the neighbour graph; k must be at least its
    /// number of components ([`Approximator::num_components`]). The partition is used as
    /// for a mesh (seed, run, merge, teleport…), but meshing does not apply
    /// ([`Approximator::check_meshable`] fails).
    ///
    /// Fails with [`ApproxError::InvalidElements`] on inconsistent lengths, out-of-range
    /// corners or neighbours, non-finite positions, normals that are not finite and non-zero,
    /// areas that are not finite and ≥ 0, or no elements.
    pub fn from_elements(elements: &Elements, options: &ModelOptions) -> Result<Self, ApproxError> {
        let n = elements.corners.len();
        elements.validate().map_err(ApproxError::InvalidElements)?;
        if options.smoothing.is_some() {
            return Err(ApproxError::InvalidElements(
                "normal smoothing walks mesh edges and does not apply to elements".into(),
            ));
        }
        if let Some(w) = &options.weights {
            validate_weights(w, n)?;
        }
        let positions_in = &elements.positions;
        let corner = |f: usize| elements.corners[f].map(|v| positions_in[v as usize]);
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for f in 0..n {
            for p in corner(f) {
                for d in 0..3 {
                    lo[d] = lo[d].min(p[d]);
                    hi[d] = hi[d].max(p[d]);
                }
            }
        }
        let frame = Frame::new((lo, hi), options.metric)?;
        let (perm, inv, centroid) = frame.order(n, |f| {
            let [a, b, c] = corner(f);
            geometry::scale(geometry::add(geometry::add(a, b), c), 1.0 / 3.0)
        });
        let (positions, triangles) = frame.renumber(positions_in, &elements.corners, &perm);
        let area2 = frame.length_scale * frame.length_scale;
        let area = perm
            .iter()
            .map(|&f| elements.area[f as usize] * area2)
            .collect();
        let normal = perm
            .iter()
            .map(|&f| geometry::normalize(elements.normal[f as usize]).unwrap_or([0.0; 3]))
            .collect();
        let neighbors = vec![[NO_FACE; 3]; n];
        let extra = elements.neighbours.renumbered(&inv);
        let (component, num_components) = graph::components(&neighbors, &extra);
        let data = FaceData {
            origin: frame.origin,
            area,
            normal,
            centroid,
            positions,
            triangles,
        };
        let graph = Graph {
            neighbors,
            extra,
            component,
            num_components,
        };
        Ok(Self::assemble(
            options, data, graph, perm, inv, &frame, false,
        ))
    }

    /// The engine over prepared elements (internal order).
    fn assemble(
        options: &ModelOptions,
        data: FaceData,
        graph: Graph,
        perm: Vec<u32>,
        inv: Vec<u32>,
        frame: &Frame,
        triangles: bool,
    ) -> Self {
        let Graph {
            neighbors,
            extra,
            component,
            num_components,
        } = graph;
        let mut ap = Self {
            metric: options.metric,
            data,
            raw_area: None,
            neighbors,
            extra,
            triangles,
            nodes: Nodes::L21(Vec::new()),
            component,
            num_components,
            perm,
            inv,
            labels: Vec::new(),
            planes: Vec::new(),
            moments: Vec::new(),
            stats: Vec::new(),
            seeding_error: 0.0,
            history: Vec::new(),
            queue: FloodQueue::new(),
            teleport_every: 0,
            teleport_max: 1,
            assignment: Assignment::Flood,
            relax: RelaxScratch::default(),
            stale: false,
            flooded: false,
            fit_errors: Vec::new(),
            cancel: Cancel::default(),
            length_scale: frame.length_scale,
            error_unit: frame.error_unit,
        };
        ap.apply_weights(options.weights.as_deref());
        ap.rebuild_nodes();
        ap
    }

    /// `Ok` when the elements are a mesh's triangles, so that the partition can be meshed;
    /// [`ApproxError::NotAMesh`] for an approximator built by
    /// [`Approximator::from_elements`].
    pub fn check_meshable(&self) -> Result<(), ApproxError> {
        if self.triangles {
            Ok(())
        } else {
            Err(ApproxError::NotAMesh)
        }
    }

    /// Number of extra neighbour pairs the engine walks beyond the mesh edges (0 for a plain
    /// mesh).
    pub fn num_extra_neighbours(&self) -> usize {
        self.extra.num_edges()
    }

    fn rebuild_nodes(&mut self) {
        self.nodes = match self.metric {
            MetricKind::L21 => {
                Nodes::L21(partition::build_nodes::<L21>(&self.data, &self.neighbors))
            }
            MetricKind::L2 => Nodes::L2(partition::build_nodes::<L2>(&self.data, &self.neighbors)),
        };
    }

    /// Floods with the current planes: `labels` has [`UNASSIGNED`] on the faces to flood.
    fn flood_labels(&mut self, seeds: &[(u32, u32)]) {
        let (planes, labels, queue) = (&self.planes, &mut self.labels, &mut self.queue);
        match &mut self.nodes {
            Nodes::L21(n) => partition::flood::<L21>(n, &self.extra, planes, seeds, labels, queue),
            Nodes::L2(n) => partition::flood::<L2>(n, &self.extra, planes, seeds, labels, queue),
        }
        debug_assert!(self.labels.iter().all(|&l| l != UNASSIGNED));
    }

    fn apply_weights(&mut self, weights: Option<&[f64]>) {
        match weights {
            Some(w) => {
                let raw = self
                    .raw_area
                    .take()
                    .unwrap_or_else(|| std::mem::take(&mut self.data.area));
                self.data.area = self
                    .perm
                    .iter()
                    .zip(&raw)
                    .map(|(&f, &a)| a * w[f as usize])
                    .collect();
                self.raw_area = Some(raw);
            }
            None => {
                if let Some(raw) = self.raw_area.take() {
                    self.data.area = raw;
                }
            }
        }
    }

    /// Unweighted face areas, internal order.
    fn raw_area(&self) -> &[f64] {
        self.raw_area.as_deref().unwrap_or(&self.data.area)
    }

    /// Replaces the per-face weights (`#F`, input order, finite, ≥ 0; `None` = all 1). The
    /// current partition is kept; its proxies and statistics are refitted.
    pub fn set_weights(&mut self, weights: Option<&[f64]>) -> Result<(), ApproxError> {
        if let Some(w) = weights {
            validate_weights(w, self.num_faces())?;
        }
        self.apply_weights(weights);
        self.rebuild_nodes();
        if self.is_seeded() {
            self.refit();
        }
        Ok(())
    }

    /// Sets how often the `run` methods teleport: after every `n` iterations (0 = never, the
    /// default).
    pub fn set_teleport_every(&mut self, n: usize) {
        self.teleport_every = n;
    }

    /// Sets how many proxies one teleportation step may move (see
    /// [`Approximator::teleport_batch`]); default 1, the paper's single teleportation; at
    /// least 1.
    pub fn set_teleport_max(&mut self, n: usize) {
        self.teleport_max = n.max(1);
    }

    /// Sets the cancellation token polled between the steps of the long operations (the
    /// `run` methods, seeding, the error-target search of [`partition_with_cancel`]): once it
    /// is set they stop at the next step boundary, leave the approximator in the state of the
    /// last completed step and return [`ApproxError::Cancelled`]. A clone of the approximator
    /// shares the token.
    pub fn set_cancel(&mut self, cancel: Cancel) {
        self.cancel = cancel;
    }

    /// [`ApproxError::Cancelled`] once the token of [`Approximator::set_cancel`] is set.
    fn check_cancel(&self) -> Result<(), ApproxError> {
        if self.cancel.is_cancelled() {
            Err(ApproxError::Cancelled)
        } else {
            Ok(())
        }
    }

    /// Sets how the Lloyd iterations reassign faces (default [`Assignment::Flood`]).
    pub fn set_assignment(&mut self, assignment: Assignment) {
        self.assignment = assignment;
    }

    /// How the Lloyd iterations reassign faces.
    pub fn assignment(&self) -> Assignment {
        self.assignment
    }

    /// The metric.
    pub fn metric(&self) -> MetricKind {
        self.metric
    }

    /// Number of faces.
    pub fn num_faces(&self) -> usize {
        self.labels_len()
    }

    fn labels_len(&self) -> usize {
        self.perm.len()
    }

    /// Number of connected components (the smallest possible k).
    pub fn num_components(&self) -> usize {
        self.num_components
    }

    /// Current number of proxies (0 before seeding).
    pub fn num_proxies(&self) -> usize {
        self.planes.len()
    }

    /// Whether a partition exists.
    pub fn is_seeded(&self) -> bool {
        !self.planes.is_empty()
    }

    /// Current total distortion.
    pub fn error(&self) -> f64 {
        self.internal_error() * self.error_unit
    }

    /// Current total distortion in internal units (see [`SCALE_BAND`]).
    fn internal_error(&self) -> f64 {
        self.stats.iter().map(|s| s.error).sum()
    }

    /// Distortion after each Lloyd iteration since the last seeding.
    pub fn history(&self) -> Vec<f64> {
        self.history.iter().map(|e| e * self.error_unit).collect()
    }

    /// Distortion right after the last seeding.
    pub fn seeding_error(&self) -> f64 {
        self.seeding_error * self.error_unit
    }

    /// An internal distortion (a merge cost, a region's error) in public units.
    pub(super) fn public_error(&self, e: f64) -> f64 {
        e * self.error_unit
    }

    /// Current labels, `#F` in input face order.
    pub fn labels(&self) -> Vec<u32> {
        let mut out = vec![0u32; self.labels.len()];
        for (i, &l) in self.labels.iter().enumerate() {
            out[self.perm[i] as usize] = l;
        }
        out
    }

    /// Current proxies, in label order.
    pub fn proxies(&self) -> Vec<Proxy> {
        let mut area = vec![0.0; self.planes.len()];
        for (i, &l) in self.labels.iter().enumerate() {
            area[l as usize] += self.raw_area()[i];
        }
        self.planes
            .iter()
            .zip(&self.stats)
            .zip(area)
            .map(|((p, s), area)| Proxy {
                center: geometry::add(
                    geometry::scale(p.point, 1.0 / self.length_scale),
                    self.data.origin,
                ),
                normal: p.normal,
                area: area / (self.length_scale * self.length_scale),
                error: s.error * self.error_unit,
                faces: s.faces as usize,
            })
            .collect()
    }

    /// The face normals the metric sees (smoothed if smoothing is on), `#F` in input order.
    pub fn face_normals(&self) -> Vec<Vec3> {
        let mut out = vec![[0.0; 3]; self.labels_len()];
        for (i, &n) in self.data.normal.iter().enumerate() {
            out[self.perm[i] as usize] = n;
        }
        out
    }

    /// Snapshot of the current state as a [`Partition`] (timings zero).
    pub fn partition(&self) -> Partition {
        Partition {
            labels: self.labels(),
            proxies: self.proxies(),
            error: self.error(),
            seeding_error: self.seeding_error(),
            history: self.history(),
            metric: self.metric,
            k_raised_from: None,
            seeding_s: 0.0,
            iterations_s: 0.0,
            target_error: None,
            target_met: None,
        }
    }

    /// One Lloyd iteration: with [`Assignment::Flood`], re-seed each region at its face of
    /// least error, flood with the current proxies, refit; with [`Assignment::Boundary`],
    /// relax the region boundaries against the current proxies, refit. Returns the new total
    /// distortion.
    pub fn iterate(&mut self) -> Result<f64, ApproxError> {
        if !self.is_seeded() {
            return Err(ApproxError::NotSeeded);
        }
        self.step();
        self.settle();
        Ok(self.error())
    }

    /// One iteration (see [`Approximator::iterate`]); its distortion goes into the history.
    /// With [`Assignment::Boundary`] the proxies are refitted from incrementally updated
    /// moments and the per-region statistics are left stale (the distortion is the one the
    /// moments give), until [`Approximator::settle`].
    fn step(&mut self) -> f64 {
        let e = if self.next_step_floods() {
            let e = self.flood_step();
            // a boundary iteration after this one relaxes the flooded partition
            self.flooded = self.assignment == Assignment::Boundary;
            e
        } else {
            self.relax_step()
        };
        self.history.push(e);
        e
    }

    /// A boundary iteration: relax, then refit the regions that changed; returns the
    /// distortion the moments give.
    fn relax_step(&mut self) -> f64 {
        let Self {
            data,
            neighbors,
            extra,
            labels,
            planes,
            moments,
            relax,
            metric,
            fit_errors,
            stale,
            ..
        } = self;
        with_metric!(*metric, M => partition::relax::<M>(
            data, neighbors, extra, labels, moments, relax
        ));
        let metric = *metric;
        // refit the regions that changed (all of them on the first boundary step
        // since the last full refit, which also fills the error of every region)
        let changed: Vec<usize> = if *stale {
            relax.changed().iter().map(|&l| l as usize).collect()
        } else {
            fit_errors.clear();
            fit_errors.resize(planes.len(), 0.0);
            (0..planes.len()).collect()
        };
        let fit = |&l: &usize| metric::fit(metric, &moments[l], &planes[l]);
        let fits: Vec<metric::Fit> = if fits_serially(metric, changed.len()) {
            changed.iter().map(fit).collect()
        } else {
            changed.par_iter().map(fit).collect()
        };
        for (&l, fit) in changed.iter().zip(&fits) {
            planes[l] = fit.plane;
            fit_errors[l] = fit.error;
        }
        *stale = true;
        fit_errors.iter().sum()
    }

    /// Whether the next [`Approximator::step`] floods: always with [`Assignment::Flood`], and
    /// with [`Assignment::Boundary`] when the partition does not come from an iteration.
    fn next_step_floods(&self) -> bool {
        self.assignment == Assignment::Flood || !self.flooded
    }

    /// The paper's iteration: re-seed each region at its face of least error, flood, refit.
    fn flood_step(&mut self) -> f64 {
        let seeds: Vec<(u32, u32)> = self
            .stats
            .iter()
            .enumerate()
            .map(|(l, s)| (s.best_face, l as u32))
            .collect();
        self.reflood(&seeds);
        self.refit();
        self.internal_error()
    }

    /// Makes moments, proxies and statistics exact again after boundary steps (a full refit);
    /// the last history entry becomes the exact distortion.
    fn settle(&mut self) {
        if self.stale {
            self.stale = false;
            // the labels do not change: the relaxation's memo stays valid
            let (flooded, relax) = (self.flooded, std::mem::take(&mut self.relax));
            self.refit();
            (self.flooded, self.relax) = (flooded, relax);
            let e = self.internal_error();
            if let Some(last) = self.history.last_mut() {
                *last = e;
            }
        }
    }

    /// Runs `n` Lloyd iterations (with teleportation attempts if enabled) and returns the
    /// final distortion.
    pub fn run(&mut self, n: usize) -> Result<f64, ApproxError> {
        self.lloyd(n, None, false, &mut |_, _, _| ControlFlow::Continue(()))
    }

    /// Runs Lloyd iterations until one lowers the distortion by less than the fraction
    /// `tolerance` of its previous value (or the distortion is zero), at most
    /// `max_iterations`. Returns the final distortion.
    pub fn run_to_convergence(
        &mut self,
        tolerance: f64,
        max_iterations: usize,
    ) -> Result<f64, ApproxError> {
        check_nonneg("tolerance", tolerance)?;
        self.lloyd(max_iterations, Some(tolerance), false, &mut |_, _, _| {
            ControlFlow::Continue(())
        })
    }

    /// Like [`Approximator::run`] / [`Approximator::run_to_convergence`], but ends in the
    /// state of least distortion met on the way (Lloyd steps with flooding are not guaranteed
    /// to descend, notably with L² on curved surfaces; boundary steps are). `tolerance = None`
    /// runs all `max_iterations`.
    /// `on_iteration(i, error)` is called after each iteration `i` (from 1).
    pub fn run_keep_best(
        &mut self,
        max_iterations: usize,
        tolerance: Option<f64>,
        on_iteration: &mut dyn FnMut(usize, f64),
    ) -> Result<f64, ApproxError> {
        self.run_keep_best_observed(max_iterations, tolerance, &mut |_, i, e| {
            on_iteration(i, e);
            ControlFlow::Continue(())
        })
    }

    /// [`Approximator::run_keep_best`] for an interactive session: `observe(engine, i, error)`
    /// sees the engine after each iteration `i` (from 1): its labels, error and history are
    /// current (with [`Assignment::Boundary`] the per-region statistics of the proxies may lag
    /// until the run ends). Returning [`ControlFlow::Break`] stops the run there, still ending in
    /// the state of least distortion met.
    pub fn run_keep_best_observed(
        &mut self,
        max_iterations: usize,
        tolerance: Option<f64>,
        observe: &mut dyn FnMut(&Self, usize, f64) -> ControlFlow<()>,
    ) -> Result<f64, ApproxError> {
        if let Some(t) = tolerance {
            check_nonneg("tolerance", t)?;
        }
        self.lloyd(max_iterations, tolerance, true, observe)
    }

    /// The general form of the `run` methods: at most `max_iterations` iterations (stopping
    /// early as [`Approximator::run_to_convergence`] does when `tolerance` is set), ending in
    /// the state of least distortion met with `keep_best` (as [`Approximator::run_keep_best`]);
    /// `on_iteration(i, error)` is called after each iteration `i` (from 1).
    pub fn run_observed(
        &mut self,
        max_iterations: usize,
        tolerance: Option<f64>,
        keep_best: bool,
        on_iteration: &mut dyn FnMut(usize, f64),
    ) -> Result<f64, ApproxError> {
        if let Some(t) = tolerance {
            check_nonneg("tolerance", t)?;
        }
        self.lloyd(max_iterations, tolerance, keep_best, &mut |_, i, e| {
            on_iteration(i, e);
            ControlFlow::Continue(())
        })
    }

    /// The loop of the `run` methods: at most `max_iterations` iterations, a teleportation
    /// attempt after every `teleport_every` (but the last), stopping early when an iteration
    /// lowers the distortion by less than the fraction `tolerance`; with `keep_best`, ending
    /// in the state of least distortion met.
    fn lloyd(
        &mut self,
        max_iterations: usize,
        tolerance: Option<f64>,
        keep_best: bool,
        on_iteration: &mut dyn FnMut(&Self, usize, f64) -> ControlFlow<()>,
    ) -> Result<f64, ApproxError> {
        // Only floods and teleportations can raise the distortion (boundary steps never do):
        // the state before each of them is a candidate for the best, and so is the last.
        let mut best = None;
        let mut best_error = f64::INFINITY;
        let mut remember = |ap: &Self, current: f64| {
            if keep_best && current < best_error {
                best = Some(ap.snapshot());
                best_error = current;
            }
        };
        let mut current = self.current_error()?;
        let mut prev = current;
        let mut cancelled = false;
        for i in 0..max_iterations {
            if self.cancel.is_cancelled() {
                cancelled = true;
                break;
            }
            if self.next_step_floods() {
                remember(self, current);
            }
            let e = self.step();
            current = e;
            if on_iteration(self, i + 1, e * self.error_unit).is_break() {
                break;
            }
            if self.teleport_every > 0
                && (i + 1) % self.teleport_every == 0
                && i + 1 < max_iterations
            {
                remember(self, current);
                self.settle();
                self.teleport_batch(self.teleport_max)?;
                current = self.internal_error();
            }
            if let Some(t) = tolerance {
                if prev <= 0.0 || (prev - e) / prev < t {
                    break;
                }
            }
            prev = e;
        }
        self.settle();
        if let Some(best) = best {
            if self.internal_error() > best_error {
                self.restore(best);
            }
        }
        if cancelled {
            return Err(ApproxError::Cancelled);
        }
        Ok(self.error())
    }

    /// The current labels and proxies (internal order), to return to with `restore`.
    fn snapshot(&self) -> (Vec<u32>, Vec<Plane>) {
        (self.labels.clone(), self.planes.clone())
    }

    /// Returns to a snapshot taken by `snapshot` (the history is kept).
    fn restore(&mut self, snap: (Vec<u32>, Vec<Plane>)) {
        (self.labels, self.planes) = snap;
        self.refit();
    }

    /// The internal distortion, once seeded.
    fn current_error(&self) -> Result<f64, ApproxError> {
        if self.is_seeded() {
            Ok(self.internal_error())
        } else {
            Err(ApproxError::NotSeeded)
        }
    }

    /// Floods from `seeds` (internal face, label) with the current planes, over all faces.
    fn reflood(&mut self, seeds: &[(u32, u32)]) {
        self.labels.clear();
        self.labels.resize(self.perm.len(), UNASSIGNED);
        self.flood_labels(seeds);
    }

    /// Refits every proxy to its region and recomputes the region statistics.
    fn refit(&mut self) {
        self.forget_iteration();
        self.refit_regions(None);
    }

    /// The labels changed by something else than an iteration: the next boundary iteration
    /// floods first, and evaluates every boundary face.
    fn forget_iteration(&mut self) {
        self.flooded = false;
        self.relax.forget();
    }

    /// [`Self::refit`] for the regions `dirty` flags (all with `None`); the others must have
    /// kept their faces and their fitted plane since the last refit, so that their moments,
    /// plane and statistics are already those a full refit would give them (a fit from the
    /// same moments returns the plane it starts from).
    fn refit_regions(&mut self, dirty: Option<&[bool]>) {
        let k = self.planes.len();
        let (data, labels, metric) = (&self.data, &self.labels, self.metric);
        let moments =
            with_metric!(metric, M => partition::region_moments::<M>(data, labels, k, dirty));
        self.moments = match dirty {
            None => moments,
            Some(dirty) => (moments.into_iter().enumerate())
                .map(|(l, m)| if dirty[l] { m } else { self.moments[l] })
                .collect(),
        };
        let fit = |(l, (m, old)): (usize, (&Moments, &mut Plane))| {
            if dirty.is_none_or(|d| d[l]) {
                *old = metric::fit(metric, m, old).plane;
            }
        };
        if !fits_serially(metric, k) {
            self.moments
                .par_iter()
                .zip(self.planes.par_iter_mut())
                .enumerate()
                .for_each(fit);
        } else {
            self.moments
                .iter()
                .zip(self.planes.iter_mut())
                .enumerate()
                .for_each(fit);
        }
        self.update_stats(dirty);
    }

    /// Recomputes the statistics of the regions `dirty` flags (all with `None`) against the
    /// current planes (no refit).
    fn update_stats(&mut self, dirty: Option<&[bool]>) {
        let (data, labels, planes) = (&self.data, &self.labels, &self.planes);
        let stats = with_metric!(self.metric, M => partition::region_stats::<M>(data, labels, planes, dirty));
        self.stats = match dirty {
            None => stats,
            Some(dirty) => (stats.into_iter().enumerate())
                .map(|(l, s)| if dirty[l] { s } else { self.stats[l] })
                .collect(),
        };
    }

    /// The plane of internal face `f` (seed proxy).
    fn face_plane(&self, f: usize) -> Plane {
        self.data.face_plane(f, [0.0, 0.0, 1.0])
    }

    fn check_k(&self, k: usize) -> Result<(), ApproxError> {
        if k == 0 {
            return Err(ApproxError::ZeroK);
        }
        if k > self.num_faces() {
            return Err(ApproxError::KExceedsFaces {
                k,
                faces: self.num_faces(),
            });
        }
        if k < self.num_components {
            return Err(ApproxError::KBelowComponents {
                k,
                components: self.num_components,
            });
        }
        Ok(())
    }
}

/// Whether `n` proxy fits are better run on the calling thread: a fit is too short to pay for
/// a round trip through the thread pool, unless there are many (an L² fit is an
/// eigen-decomposition, an L²,¹ fit a normalization).
fn fits_serially(metric: MetricKind, n: usize) -> bool {
    match metric {
        MetricKind::L21 => n <= 4096,
        MetricKind::L2 => n <= 32,
    }
}

fn validate_weights(w: &[f64], nf: usize) -> Result<(), ApproxError> {
    if w.len() != nf {
        return Err(ApproxError::WeightsLength {
            expected: nf,
            got: w.len(),
        });
    }
    if let Some((face, &value)) = w
        .iter()
        .enumerate()
        .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
    {
        return Err(ApproxError::InvalidWeight { face, value });
    }
    Ok(())
}

fn check_nonneg(name: &'static str, value: f64) -> Result<(), ApproxError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ApproxError::InvalidOption {
            name,
            value,
            expected: "a finite number >= 0",
        })
    }
}

/// Progress of [`partition_with_progress`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Progress {
    /// Seeding is done; `k` proxies.
    Seeded {
        /// Number of proxies.
        k: usize,
        /// Distortion after seeding.
        error: f64,
    },
    /// Lloyd iteration `iteration` (from 1) of at most `of` is done.
    Iteration {
        /// Iteration number, from 1.
        iteration: usize,
        /// Maximum number of iterations.
        of: usize,
        /// Distortion after it.
        error: f64,
    },
    /// During a `max_error` search: a proxy was inserted.
    Inserted {
        /// Number of proxies now.
        k: usize,
        /// Distortion now.
        error: f64,
    },
}

/// One-call pipeline: builds an [`Approximator`], seeds it and runs the Lloyd iterations that
/// `options` ask for, ending in the state of least distortion met (see
/// [`Approximator::run_keep_best`]) — or, with a distortion target, inserts proxies until it
/// is met or the bound `k` is reached. Returns the partition and the engine (for meshing or
/// further edits).
pub fn partition(
    mesh: &TriMesh,
    options: &PartitionOptions,
) -> Result<(Partition, Approximator), ApproxError> {
    partition_with_cancel(mesh, options, &Cancel::default(), &mut |_| {})
}

/// [`partition()`] with a progress callback (called on the calling thread).
pub fn partition_with_progress(
    mesh: &TriMesh,
    options: &PartitionOptions,
    progress: &mut dyn FnMut(Progress),
) -> Result<(Partition, Approximator), ApproxError> {
    partition_with_cancel(mesh, options, &Cancel::default(), progress)
}

/// [`partition_with_progress`] that stops with [`ApproxError::Cancelled`] soon after `cancel`
/// is set (it is polled between iterations, seeding levels and insertions).
pub fn partition_with_cancel(
    mesh: &TriMesh,
    options: &PartitionOptions,
    cancel: &Cancel,
    progress: &mut dyn FnMut(Progress),
) -> Result<(Partition, Approximator), ApproxError> {
    options.validate()?;
    let mut ap = Approximator::new(mesh, &options.model)?;
    ap.set_cancel(cancel.clone());
    ap.set_teleport_every(options.teleport_every);
    ap.set_teleport_max(options.teleport_max);
    ap.set_assignment(options.assignment);
    let components = ap.num_components();
    let requested = if options.has_target() {
        options.k
    } else {
        Some(options.k.unwrap_or(DEFAULT_K))
    };
    let mut raised = None;
    let bound = match requested {
        Some(k) if k < components && options.raise_k => {
            raised = Some(k);
            components
        }
        Some(k) => k,
        None => ap.num_faces(),
    };
    // the search starts at the smallest possible k (a bound below it is refused by `seed`)
    let k = if options.has_target() {
        components.min(bound).max(1)
    } else {
        bound
    };
    let t0 = Instant::now();
    ap.seed(k, options.seeding, options.seed)?;
    let seeding_s = t0.elapsed().as_secs_f64();
    progress(Progress::Seeded {
        k: ap.num_proxies(),
        error: ap.error(),
    });
    let t1 = Instant::now();
    let mut target_error = None;
    let mut target_met = None;
    if options.has_target() {
        // with one proxy per component, seeding's flood and fit give each component its best
        // plane: the reference of the relative target
        let one_proxy = ap.error();
        let target = [
            options.max_error,
            options.max_relative_error.map(|r| r * one_proxy),
        ]
        .into_iter()
        .flatten()
        .fold(f64::INFINITY, f64::min);
        let max_k = bound.min(ap.num_faces());
        ap.run(options.refine_iterations)?;
        while ap.error() > target && ap.num_proxies() < max_k {
            ap.check_cancel()?;
            if ap.add_proxies(1)? == 0 {
                break;
            }
            ap.run(options.refine_iterations)?;
            progress(Progress::Inserted {
                k: ap.num_proxies(),
                error: ap.error(),
            });
        }
        target_error = Some(target);
        target_met = Some(ap.error() <= target);
    } else {
        let of = options.iterations;
        ap.run_keep_best(of, options.tolerance, &mut |iteration, error| {
            progress(Progress::Iteration {
                iteration,
                of,
                error,
            })
        })?;
    }
    let iterations_s = t1.elapsed().as_secs_f64();
    let mut p = ap.partition();
    p.k_raised_from = raised;
    p.seeding_s = seeding_s;
    p.iterations_s = iterations_s;
    p.target_error = target_error;
    p.target_met = target_met;
    Ok((p, ap))
}
