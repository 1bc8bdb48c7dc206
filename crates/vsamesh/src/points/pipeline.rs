//! The one-call point-cloud pipeline: prepare, build the engine over point elements, run the
//! Lloyd pipeline of [`crate::lloyd`], and measure each proxy's points.

use super::{
    proxy_statistics, PointCloud, PointError, PointOptions, PointPartition, PointProxy,
    PreparedCloud,
};
use crate::cancel::Cancel;
use crate::graph::Elements;
use crate::lloyd::{ApproxError, Approximator, ModelOptions, Progress, DEFAULT_K};
use crate::metric::Plane;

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
    let p = crate::lloyd::run_pipeline(&mut ap, o, progress)?;

    // back to input order
    let labels: Vec<u32> = prep.map.iter().map(|&d| p.labels[d as usize]).collect();
    let planes: Vec<Plane> = p.proxies.iter().map(crate::proxy::Proxy::plane).collect();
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
