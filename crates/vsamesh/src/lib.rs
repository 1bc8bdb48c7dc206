//! # vsamesh — Variational Shape Approximation
//!
//! An implementation of *Variational Shape Approximation* (D. Cohen-Steiner, P. Alliez,
//! M. Desbrun, SIGGRAPH 2004): partition a triangle mesh into `k` connected regions, each with a
//! best-fitting planar proxy, by Lloyd iterations of distortion-minimizing flooding and proxy
//! fitting, under the L² or L²,¹ metric; then build a concise polygonal mesh from the proxies.
//!
//! Modules follow the pipeline:
//! * [`mesh`] — the input surface: validated [`TriMesh`], file IO, topology, repair, stats.
//! * [`metric`] — L²,¹ and L² errors and best fits from additive moments.
//! * `flood` (internal) — distortion-minimizing flooding, boundary relaxation, Morton order.
//! * [`graph`] — the variable-degree element graph: extra neighbours beyond mesh edges.
//! * [`lloyd`] — the stateful [`Approximator`]: seeding, iterations, insert/merge/split/teleport.
//! * [`smoothing`] — normal-field smoothing.
//! * [`meshing`] — anchors, chords, discrete constrained Delaunay triangulation, polygons.
//! * [`points`] — point clouds: files, neighbours, normals, density weights, planar extents.
//! * [`eval`] — Hausdorff and surface distances, distortion of labelled meshes.
//! * [`cancel`] — the [`Cancel`] token that stops long computations between their steps.
//! * [`pipeline`] — the whole run in one call: load → repair → partition → mesh → validate.
//! * [`report`] — the run's report (serialisable with the `serde` feature): what the CLI
//!   prints as JSON and Python returns.
//!
//! ```
//! use vsamesh::{mesh::TriMesh, PartitionOptions};
//! // a unit cube, 12 triangles
//! let p = vec![[0.,0.,0.],[1.,0.,0.],[1.,1.,0.],[0.,1.,0.],[0.,0.,1.],[1.,0.,1.],[1.,1.,1.],[0.,1.,1.]];
//! let t = vec![[0,2,1],[0,3,2],[4,5,6],[4,6,7],[0,1,5],[0,5,4],[1,2,6],[1,6,5],[2,3,7],[2,7,6],[3,0,4],[3,4,7]];
//! let mesh = TriMesh::new(p, t).unwrap();
//! let mut options = PartitionOptions::default();
//! options.k = Some(6);
//! let (result, _engine) = vsamesh::partition(&mesh, &options).unwrap();
//! assert_eq!(result.k(), 6);
//! assert!(result.error < 1e-12);
//! ```

pub mod cancel;
pub mod eval;
pub(crate) mod flood;
pub mod geometry;
pub mod graph;
pub mod lloyd;
pub mod mesh;
pub mod meshing;
pub mod metric;
pub mod pipeline;
pub mod points;
pub mod proximity;
pub mod proxy;
pub mod report;
pub mod shapes;
pub mod smoothing;
mod sort;
mod union_find;

pub use cancel::Cancel;
pub use graph::{Elements, Neighbours};
pub use lloyd::{
    partition, partition_with_cancel, partition_with_progress, ApproxError, Approximator,
    Assignment, Components, MergeCandidate, ModelOptions, Partition, PartitionOptions, Progress,
    ProxyEllipse, Seeding, DEFAULT_ITERATIONS, DEFAULT_K, DEFAULT_REFINE_ITERATIONS, DEFAULT_SEED,
    DEFAULT_TELEPORT_EVERY, DEFAULT_TELEPORT_MAX,
};
pub use mesh::TriMesh;
pub use metric::MetricKind;
pub use proxy::Proxy;
