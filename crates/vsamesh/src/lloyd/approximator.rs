//! The [`Approximator`]: the per-face data of one mesh in internal (Morton) order, its
//! current partition and proxies, construction, weights and accessors.

use super::{ApproxError, Assignment, Components, ModelOptions, Partition, TeleportFlood};
use crate::cancel::Cancel;
use crate::flood::{self, order, FloodQueue, Node, RegionStats, RelaxScratch, UNASSIGNED};
use crate::geometry::{self, Vec3};
use crate::graph::{self, Elements, Neighbours};
use crate::mesh::topology::NO_FACE;
use crate::mesh::{MeshError, TriMesh};
use crate::metric::{FaceData, MetricKind, Moments, Plane};
use crate::metric::{L2Face, L2, L21};
use crate::proxy::Proxy;
use crate::smoothing;
use rayon::prelude::*;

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
/// Elements in internal (Morton) order, as both constructors prepare them.
struct Ordered {
    /// Internal position → input element.
    perm: Vec<u32>,
    /// Input element → internal position.
    inv: Vec<u32>,
    /// Centroids in the frame.
    centroid: Vec<Vec3>,
    /// Positions in the frame, renumbered by first use.
    positions: Vec<Vec3>,
    /// Corners of each element, renumbered.
    triangles: Vec<[u32; 3]>,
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

    /// The elements with `corners` over `input` positions in internal order: Morton order of
    /// their centroids ([`Frame::order`]), then vertices renumbered ([`Frame::renumber`]).
    fn ordered(&self, input: &[Vec3], corners: &[[u32; 3]]) -> Ordered {
        let (perm, inv, centroid) = self.order(corners.len(), |f| {
            let [a, b, c] = corners[f].map(|v| input[v as usize]);
            geometry::scale(geometry::add(geometry::add(a, b), c), 1.0 / 3.0)
        });
        let (positions, triangles) = self.renumber(input, corners, &perm);
        Ordered {
            perm,
            inv,
            centroid,
            positions,
            triangles,
        }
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

/// The flood records, by metric.
#[derive(Debug, Clone)]
pub(super) enum Nodes {
    L21(Vec<Node<[f32; 4]>>),
    L2(Vec<Node<L2Face>>),
}

/// The stateful VSA engine for one mesh.
#[derive(Debug, Clone)]
pub struct Approximator {
    pub(super) metric: MetricKind,
    pub(super) data: FaceData,
    /// Unweighted face areas, internal order, when weights make them differ from
    /// `data.area` (`None` otherwise: no second copy); read through [`Self::raw_area`].
    pub(super) raw_area: Option<Vec<f64>>,
    /// `#F` neighbour triples (internal ids, [`NO_FACE`] across barriers).
    pub(super) neighbors: Vec<[u32; 3]>,
    /// Extra neighbours beyond the edge ones (internal ids; empty for a plain mesh): the
    /// flood, the relaxation, merges and components walk them too.
    pub(super) extra: Neighbours,
    /// Whether the elements are a mesh's triangles (`false`: built by
    /// [`Approximator::from_elements`], which meshing does not apply to).
    pub(super) triangles: bool,
    /// Whether regions may cross components (see [`Components`]).
    pub(super) components: Components,
    /// Whether [`Approximator::link_components`] ran.
    pub(super) components_linked: bool,
    /// The flood's per-face records (rebuilt when weights or normals change).
    pub(super) nodes: Nodes,
    pub(super) component: Vec<u32>,
    pub(super) num_components: usize,
    /// Internal position → input face index.
    pub(super) perm: Vec<u32>,
    /// Input face index → internal position.
    pub(super) inv: Vec<u32>,
    pub(super) labels: Vec<u32>,
    pub(super) planes: Vec<Plane>,
    pub(super) moments: Vec<Moments>,
    pub(super) stats: Vec<RegionStats>,
    pub(super) seeding_error: f64,
    pub(super) history: Vec<f64>,
    pub(super) queue: FloodQueue,
    pub(super) teleport_every: usize,
    pub(super) teleport_max: usize,
    pub(super) teleport_flood: TeleportFlood,
    pub(super) assignment: Assignment,
    pub(super) relax: RelaxScratch,
    /// Whether boundary steps have left the statistics (and the moments' rounding) behind
    /// the labels; [`Approximator::settle`] catches up.
    pub(super) stale: bool,
    /// Whether the labels come from an iteration (set by a flood step, cleared by every other
    /// change of the partition): boundary relaxation starts from a flooded partition.
    pub(super) flooded: bool,
    /// While `stale`: each region's distortion as its moments give it.
    pub(super) fit_errors: Vec<f64>,
    /// The labels before the last flood step (a second buffer, swapped with `labels`), to
    /// tell whether that step changed them.
    pub(super) prev_labels: Vec<u32>,
    /// Set when the last flood step was a fixed point: it gave back the labels (then in
    /// `prev_labels`), planes and seeds it started from (see `Approximator::flood_step`).
    /// Cleared when the flood's records or neighbours change.
    pub(super) fixed_point: Option<super::iterate::FixedPoint>,
    /// What the last refit left, for the next one to keep the regions that did not change;
    /// `None` before the first refit and after the face data change (weights).
    pub(super) fitted: Option<Box<super::iterate::Fitted>>,
    /// Polled between steps of the long operations (see [`crate::cancel`]).
    pub(super) cancel: Cancel,
    /// Internal length = input length × `length_scale` (a power of two, see
    /// [`SCALE_BAND`]); every distortion, area and position crossing the public API is
    /// converted back.
    pub(super) length_scale: f64,
    /// Public distortion = internal distortion × `error_unit` (`length_scale^-p`, p = 2 for
    /// L²,¹ and 4 for L²).
    pub(super) error_unit: f64,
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
        let ordered = frame.ordered(mesh.positions(), mesh.triangles());
        let (perm, inv) = (&ordered.perm, &ordered.inv);

        // the adjacency of the renumbered faces is that of the input (the mesh's cached
        // connectivity, shared with the meshing) with faces renumbered; its components come
        // numbered by their first face in internal order
        // (renumbered in input order, which reads `inv` near each face for coherent meshes,
        // then gathered: one random read per face)
        let by_input = mesh.connectivity().face_neighbors(NO_FACE);
        let by_input: Vec<[u32; 3]> = by_input
            .par_iter()
            .map(|n| {
                n.map(|g| {
                    if g == NO_FACE {
                        NO_FACE
                    } else {
                        inv[g as usize]
                    }
                })
            })
            .collect();
        let neighbors: Vec<[u32; 3]> = perm.par_iter().map(|&f| by_input[f as usize]).collect();
        drop(by_input);
        let (component, num_components) = graph::components(&neighbors, &Neighbours::none());

        let (area, raw_normal): (Vec<f64>, Vec<Vec3>) = ordered
            .triangles
            .par_iter()
            .map(|t| {
                let c = t.map(|v| ordered.positions[v as usize]);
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
        let graph = Graph {
            neighbors,
            extra: Neighbours::none(),
            component,
            num_components,
        };
        Ok(Self::assemble(
            options, &frame, ordered, area, normal, graph, true,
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
        let ordered = frame.ordered(positions_in, &elements.corners);
        let perm = &ordered.perm;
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
        let extra = elements.neighbours.renumbered(&ordered.inv);
        let (component, num_components) = graph::components(&neighbors, &extra);
        let graph = Graph {
            neighbors,
            extra,
            component,
            num_components,
        };
        Ok(Self::assemble(
            options, &frame, ordered, area, normal, graph, false,
        ))
    }

    /// The engine over prepared elements (internal order): `area` and `normal` per element,
    /// `triangles` whether they are a mesh's faces.
    fn assemble(
        options: &ModelOptions,
        frame: &Frame,
        ordered: Ordered,
        area: Vec<f64>,
        normal: Vec<Vec3>,
        graph: Graph,
        triangles: bool,
    ) -> Self {
        let Ordered {
            perm,
            inv,
            centroid,
            positions,
            triangles: corners,
        } = ordered;
        let data = FaceData {
            origin: frame.origin,
            area,
            normal,
            centroid,
            positions,
            triangles: corners,
        };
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
            components: options.components,
            components_linked: false,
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
            teleport_flood: TeleportFlood::Full,
            assignment: Assignment::Flood,
            relax: RelaxScratch::default(),
            stale: false,
            flooded: false,
            fit_errors: Vec::new(),
            prev_labels: Vec::new(),
            fixed_point: None,
            fitted: None,
            cancel: Cancel::default(),
            length_scale: frame.length_scale,
            error_unit: frame.error_unit,
        };
        ap.apply_weights(options.weights.as_deref());
        ap.rebuild_nodes();
        if ap.components == Components::Proximity {
            ap.link_components();
        }
        ap
    }

    /// Links the connected components by proximity adjacency ([`crate::proximity`]): nearby
    /// faces of different components become neighbours, and the closest faces of components
    /// still apart are bridged, until the elements are one component of the extended graph
    /// (then [`Approximator::num_components`] is 1 and any k ≥ 1 can be seeded). Nothing
    /// happens with one component, or when already linked. The current partition stays valid
    /// (its regions are still connected). Called by [`crate::Components::Proximity`] at
    /// construction and, with [`crate::Components::Auto`], by seeding when k is below the
    /// number of components.
    pub fn link_components(&mut self) {
        if self.num_components < 2 || self.components_linked {
            return;
        }
        let size: Vec<f64> = (0..self.data.len())
            .into_par_iter()
            .map(|f| {
                let [a, b, c] = self.data.corners(f);
                [(a, b), (b, c), (c, a)]
                    .iter()
                    .map(|&(p, q)| geometry::norm(geometry::sub(p, q)))
                    .fold(0.0, f64::max)
            })
            .collect();
        let pairs = crate::proximity::proximity_pairs(
            &self.data.centroid,
            &size,
            &self.component,
            self.num_components,
        );
        let links =
            Neighbours::from_pairs(self.data.len(), pairs.into_iter().chain(self.extra.pairs()))
                .unwrap_or_default();
        self.extra = links;
        (self.component, self.num_components) = graph::components(&self.neighbors, &self.extra);
        self.components_linked = true;
        self.relax.forget();
        self.fixed_point = None;
    }

    /// With [`Components::Auto`], links the components when `k` is below their number (and
    /// at least 1).
    pub(super) fn link_components_for(&mut self, k: usize) {
        if self.components == Components::Auto && k >= 1 && k < self.num_components {
            self.link_components();
        }
    }

    /// The extra neighbour pairs the regions grow across beyond mesh edges (proximity links,
    /// or the graph given to [`Approximator::from_elements`]), as `(a, b)` input element ids,
    /// `a < b`, sorted.
    pub fn extra_neighbours(&self) -> Vec<(usize, usize)> {
        let mut pairs: Vec<(usize, usize)> = self
            .extra
            .pairs()
            .map(|(a, b)| {
                let (a, b) = (
                    self.perm[a as usize] as usize,
                    self.perm[b as usize] as usize,
                );
                (a.min(b), a.max(b))
            })
            .collect();
        pairs.sort_unstable();
        pairs
    }

    /// Whether the components were linked by proximity ([`Approximator::link_components`]).
    pub fn components_linked(&self) -> bool {
        self.components_linked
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

    pub(super) fn rebuild_nodes(&mut self) {
        self.fixed_point = None;
        self.nodes = match self.metric {
            MetricKind::L21 => Nodes::L21(flood::build_nodes::<L21>(&self.data, &self.neighbors)),
            MetricKind::L2 => Nodes::L2(flood::build_nodes::<L2>(&self.data, &self.neighbors)),
        };
    }

    /// Floods with the current planes: `labels` has [`UNASSIGNED`] on the faces to flood.
    pub(super) fn flood_labels(&mut self, seeds: &[(u32, u32)]) {
        let (planes, labels, queue) = (&self.planes, &mut self.labels, &mut self.queue);
        match &mut self.nodes {
            Nodes::L21(n) => flood::flood::<L21>(n, &self.extra, planes, seeds, labels, queue),
            Nodes::L2(n) => flood::flood::<L2>(n, &self.extra, planes, seeds, labels, queue),
        }
        debug_assert!(self.labels.iter().all(|&l| l != UNASSIGNED));
    }

    pub(super) fn apply_weights(&mut self, weights: Option<&[f64]>) {
        // the areas change: no refit is to be reused
        self.fitted = None;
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
    pub(super) fn raw_area(&self) -> &[f64] {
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

    /// Sets how a teleportation re-partitions the mesh (see [`TeleportFlood`]); default
    /// [`TeleportFlood::Full`].
    pub fn set_teleport_flood(&mut self, flood: TeleportFlood) {
        self.teleport_flood = flood;
    }

    /// Sets the cancellation token polled between the steps of the long operations (the
    /// `run` methods, seeding, the error-target search of [`crate::partition_with_cancel`]): once it
    /// is set they stop at the next step boundary, leave the approximator in the state of the
    /// last completed step and return [`ApproxError::Cancelled`]. A clone of the approximator
    /// shares the token.
    pub fn set_cancel(&mut self, cancel: Cancel) {
        self.cancel = cancel;
    }

    /// [`ApproxError::Cancelled`] once the token of [`Approximator::set_cancel`] is set.
    pub(super) fn check_cancel(&self) -> Result<(), ApproxError> {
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

    pub(super) fn labels_len(&self) -> usize {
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
    pub(super) fn internal_error(&self) -> f64 {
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
            setup_s: 0.0,
            seeding_s: 0.0,
            iterations_s: 0.0,
            target_error: None,
            target_met: None,
            proximity_links: if self.components_linked {
                self.extra.num_edges()
            } else {
                0
            },
        }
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
