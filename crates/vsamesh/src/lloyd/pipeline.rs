//! The one-call pipeline, [`partition()`]: build, seed, iterate (or search k for a
//! distortion target), and the [`Partition`] it returns.

use super::{ApproxError, Approximator, PartitionOptions, DEFAULT_K};
use crate::cancel::Cancel;
use crate::mesh::TriMesh;
use crate::metric::MetricKind;
use crate::proxy::Proxy;
use std::time::Instant;

/// A finished partition, in input face order.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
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
    /// Wall-clock seconds spent building the [`Approximator`] before seeding: the face
    /// adjacency (topology), the per-face fitting data and the flood order.
    pub setup_s: f64,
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
    /// Number of proximity links between components the regions could grow across (0 when
    /// the components were not linked, see [`crate::Components`]).
    pub proximity_links: usize,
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
    let t_setup = Instant::now();
    let mut ap = Approximator::new(mesh, &options.model)?;
    let setup_s = t_setup.elapsed().as_secs_f64();
    ap.set_cancel(cancel.clone());
    let mut p = run_pipeline(&mut ap, options, progress)?;
    p.setup_s = setup_s;
    Ok((p, ap))
}

/// The pipeline of [`partition_with_cancel`] on an engine already built (a mesh's, or a point
/// cloud's from [`Approximator::from_elements`]), polling the engine's cancel token: seeding,
/// then the Lloyd iterations ending in the best state met, or the distortion-target search.
pub(crate) fn run_pipeline(
    ap: &mut Approximator,
    options: &PartitionOptions,
    progress: &mut dyn FnMut(Progress),
) -> Result<Partition, ApproxError> {
    ap.set_teleport_every(options.teleport_every);
    ap.set_teleport_max(options.teleport_max);
    ap.set_teleport_flood(options.teleport_flood);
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
    Ok(p)
}
