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
//! Internally faces are stored in Morton order (see the internal module `flood::order`); every face id
//! and array crossing the public API is in input order.

mod approximator;
mod ellipses;
mod error;
mod iterate;
mod pipeline;
pub use approximator::Approximator;
pub use ellipses::ProxyEllipse;
pub use error::ApproxError;
pub(crate) use pipeline::run_pipeline;
pub use pipeline::{
    partition, partition_with_cancel, partition_with_progress, Partition, Progress,
};
mod operations;
pub use operations::MergeCandidate;
pub mod options;
mod seeding;

pub use options::{
    Assignment, Components, ModelOptions, PartitionOptions, Seeding, TeleportFlood,
    UnknownAssignment, UnknownComponents, UnknownSeeding, UnknownTeleportFlood, DEFAULT_ITERATIONS,
    DEFAULT_K, DEFAULT_REFINE_ITERATIONS, DEFAULT_SEED, DEFAULT_TELEPORT_EVERY,
    DEFAULT_TELEPORT_MAX,
};
