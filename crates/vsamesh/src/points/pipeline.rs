//! The one-call point-cloud pipeline: prepare, build the engine over point elements, run the
//! Lloyd pipeline of [`crate::lloyd`], and measure each proxy's points.

use super::{
    proxy_statistics, PointCloud, PointError, PointOptions, PointPartition, PointProxy,
    PreparedCloud,
};
use crate::graph::Elements;
use crate::metric::Plane;
use crate::{
    ApproxError, Approximator, Cancel, ModelOptions, Partition, PartitionOptions, Progress,
    DEFAULT_K,
};
use std::time::Instant;

/// Partitions a point cloud into planar proxies (module doc of [`super`]): labels per input
/// point, per-proxy planes with their RMS and extent.
///
/// # Errors
/// [`PointError`]: unusable clouds and options (see [`PreparedCloud::new`]), k above the
/// number of distinct points or below the number of graph components (unless
/// `options.partition.raise_k`), engine errors as [`PointError::Approx`].
pub fn partition_points(
    cloud: &PointCloud,
    options: &PointOptions,
) -> Result<PointPartition, PointError> {
    partition_points_with_cancel(cloud, options, &Cancel::default(), &mut |_| {})
}

/// [`partition_points`] with a cancel token and a progress callback (as
/// [`crate::partition_with_cancel`]).
pub fn partition_points_with_cancel(
    cloud: &PointCloud,
    options: &PointOptions,
    cancel: &Cancel,
    progress: &mut dyn FnMut(Progress),
) -> Result<PointPartition, PointError> {
    options.partition.validate()?;
    if options.partition.model.smoothing.is_some() {
        return Err(PointError::Approx(ApproxError::InvalidOption {
            name: "smoothing",
            value: 1.0,
            expected: "off for point clouds (normal smoothing walks mesh edges)",
        }));
    }
    let prep = PreparedCloud::new(cloud, options)?;
    let n = prep.len();
    let o = &options.partition;
    let requested = if o.has_target() {
        o.k
    } else {
        Some(o.k.unwrap_or(DEFAULT_K))
    };
    if let Some(k) = requested {
        if k > n {
            return Err(PointError::KExceedsPoints { k, points: n });
        }
        if k < prep.components && !o.raise_k {
            return Err(PointError::KBelowComponents {
                k,
                components: prep.components,
                neighbors: prep.neighbors,
            });
        }
    }
    let elements = Elements::points(
        prep.positions.clone(),
        prep.normals.clone(),
        prep.areas.clone(),
        prep.graph.clone(),
    );
    let model = ModelOptions {
        weights: prep.weights.clone(),
        ..o.model.clone()
    };
    let mut ap = Approximator::from_elements(&elements, &model)?;
    drop(elements);
    ap.set_cancel(cancel.clone());
    let p = run(&mut ap, o, cancel, progress)?;

    // back to input order
    let labels: Vec<u32> = prep.map.iter().map(|&d| p.labels[d as usize]).collect();
    let planes: Vec<Plane> = p
        .proxies
        .iter()
        .map(|q| Plane {
            point: q.center,
            normal: q.normal,
        })
        .collect();
    let stats = proxy_statistics(cloud.positions(), &labels, &planes);
    let proxies = p
        .proxies
        .iter()
        .zip(stats)
        .map(
            |(q, (points, rms, max_distance, extent, extent_area))| PointProxy {
                center: q.center,
                normal: q.normal,
                area: q.area,
                error: q.error,
                points,
                rms,
                max_distance,
                extent,
                extent_area,
            },
        )
        .collect();
    Ok(PointPartition {
        labels,
        proxies,
        normals: prep.map.iter().map(|&d| prep.normals[d as usize]).collect(),
        areas: prep.map.iter().map(|&d| prep.areas[d as usize]).collect(),
        error: p.error,
        seeding_error: p.seeding_error,
        history: p.history,
        metric: p.metric,
        k_raised_from: p.k_raised_from,
        target_error: p.target_error,
        target_met: p.target_met,
        duplicates: prep.duplicates(),
        neighbors: prep.neighbors,
        components: prep.components,
        estimated_normals: prep.estimated_normals,
        degenerate_neighborhoods: prep.degenerate_neighborhoods,
        prepare_s: prep.prepare_s,
        seeding_s: p.seeding_s,
        iterations_s: p.iterations_s,
    })
}

/// The Lloyd pipeline of [`crate::partition_with_cancel`] on an engine already built: seeding,
/// then the iterations (ending in the best state met) or the distortion-target search.
fn run(
    ap: &mut Approximator,
    o: &PartitionOptions,
    cancel: &Cancel,
    progress: &mut dyn FnMut(Progress),
) -> Result<Partition, ApproxError> {
    ap.set_teleport_every(o.teleport_every);
    ap.set_teleport_max(o.teleport_max);
    ap.set_assignment(o.assignment);
    let components = ap.num_components();
    let requested = if o.has_target() {
        o.k
    } else {
        Some(o.k.unwrap_or(DEFAULT_K))
    };
    let mut raised = None;
    let bound = match requested {
        Some(k) if k < components && o.raise_k => {
            raised = Some(k);
            components
        }
        Some(k) => k,
        None => ap.num_faces(),
    };
    let k = if o.has_target() {
        components.min(bound).max(1)
    } else {
        bound
    };
    let t0 = Instant::now();
    ap.seed(k, o.seeding, o.seed)?;
    let seeding_s = t0.elapsed().as_secs_f64();
    progress(Progress::Seeded {
        k: ap.num_proxies(),
        error: ap.error(),
    });
    let t1 = Instant::now();
    let (mut target_error, mut target_met) = (None, None);
    if o.has_target() {
        let one_proxy = ap.error();
        let target = [o.max_error, o.max_relative_error.map(|r| r * one_proxy)]
            .into_iter()
            .flatten()
            .fold(f64::INFINITY, f64::min);
        let max_k = bound.min(ap.num_faces());
        ap.run(o.refine_iterations)?;
        while ap.error() > target && ap.num_proxies() < max_k {
            if cancel.is_cancelled() {
                return Err(ApproxError::Cancelled);
            }
            if ap.add_proxies(1)? == 0 {
                break;
            }
            ap.run(o.refine_iterations)?;
            progress(Progress::Inserted {
                k: ap.num_proxies(),
                error: ap.error(),
            });
        }
        target_error = Some(target);
        target_met = Some(ap.error() <= target);
    } else {
        let of = o.iterations;
        ap.run_keep_best(of, o.tolerance, &mut |iteration, error| {
            progress(Progress::Iteration {
                iteration,
                of,
                error,
            })
        })?;
    }
    let mut p = ap.partition();
    p.k_raised_from = raised;
    p.seeding_s = seeding_s;
    p.iterations_s = t1.elapsed().as_secs_f64();
    p.target_error = target_error;
    p.target_met = target_met;
    Ok(p)
}
