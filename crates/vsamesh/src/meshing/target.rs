//! A deviation target: the meshing refined until the output's symmetric Hausdorff distance to
//! the input, measured, is at most a given fraction of the bounding-box diagonal.
//!
//! [`extract_mesh_within`] runs [`extract_mesh`] under [`ChordCriterion::Deviation`] at a
//! working threshold below the target (the refinement's local measure and the quarter-tolerance
//! allowance of flips and polygons leave a margin), measures the output against the input with
//! [`crate::eval::hausdorff`] (vertex, edge and area samples both ways), and, while the measure
//! exceeds the target (or the output is invalid), meshes again at a threshold scaled down by the
//! overshoot; while it is well within (below [`SLACK`] of the target), at a larger threshold
//! (fewer vertices), bisecting between the thresholds known to be within and over — at most
//! [`MAX_ATTEMPTS`] times. The result is the valid output within the target with the fewest
//! vertices (else the last attempt), with whether the target was met and what was measured.
//! The measure is of the triangulation; the polygons are flat to within a quarter of the
//! working threshold, so any triangulation of them is within the same bound.

use super::{extract_mesh, ChordCriterion, Meshing, MeshingError, MeshingOptions};
use crate::eval::{hausdorff, DistanceOptions};
use crate::mesh::TriMesh;
use crate::proxy::Proxy;

/// Most meshing attempts of [`extract_mesh_within`].
pub const MAX_ATTEMPTS: usize = 6;

/// The first working threshold, as a fraction of the target.
const FIRST_THRESHOLD: f64 = 0.75;

/// A result within the target and above this fraction of it is kept; below it, a larger
/// threshold is tried (fewer vertices).
const SLACK: f64 = 0.85;

/// Surface samples per mesh of the measure (vertices are always sampled too).
pub const TARGET_SAMPLES: usize = 200_000;

/// The result of [`extract_mesh_within`].
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct TargetMeshing {
    /// The output of the last attempt.
    pub meshing: Meshing,
    /// Its measured symmetric Hausdorff distance to the input over the bounding-box diagonal.
    pub hausdorff_relative: f64,
    /// Whether `hausdorff_relative` is within the target.
    pub target_met: bool,
    /// The working threshold of the output kept (fraction of the diagonal).
    pub threshold: f64,
    /// Meshing attempts made.
    pub attempts: usize,
}

/// Meshes the partition (`labels`, `proxies`) of `mesh` so that the output is within
/// `max_deviation` (fraction of the bounding-box diagonal, > 0) of the input, measured both
/// ways; `options` gives every other meshing option (its chord criterion is replaced).
/// Deterministic. Cost: one [`extract_mesh`] and one Hausdorff measure per attempt.
pub fn extract_mesh_within(
    mesh: &TriMesh,
    labels: &[u32],
    proxies: &[Proxy],
    options: &MeshingOptions,
    max_deviation: f64,
) -> Result<TargetMeshing, MeshingError> {
    if !(max_deviation.is_finite() && max_deviation > 0.0) {
        return Err(MeshingError::InvalidOption {
            name: "max deviation",
            value: max_deviation,
            expected: "a finite fraction of the diagonal > 0",
        });
    }
    let mut threshold = FIRST_THRESHOLD * max_deviation;
    let mut attempts = 0;
    // the output within the target with the fewest vertices so far, and the last one over it
    let mut best: Option<TargetMeshing> = None;
    let mut last: Option<TargetMeshing> = None;
    // the largest threshold known to overshoot
    let mut over = f64::INFINITY;
    loop {
        attempts += 1;
        let opts = MeshingOptions {
            chord: ChordCriterion::Deviation { threshold },
            ..options.clone()
        };
        let meshing = extract_mesh(mesh, labels, proxies, &opts)?;
        let h = measure(mesh, &meshing)?;
        let target_met = h <= max_deviation && meshing.validation.ok;
        let t = TargetMeshing {
            meshing,
            hausdorff_relative: h,
            target_met,
            threshold,
            attempts,
        };
        let next = if target_met {
            // within: while well within the target, try a larger threshold (fewer vertices),
            // below any that overshot
            let tight = h >= SLACK * max_deviation;
            let v = t.meshing.validation.vertices;
            if best
                .as_ref()
                .is_none_or(|b| v < b.meshing.validation.vertices)
            {
                best = Some(t);
            }
            let mut up = threshold * (0.97 * max_deviation / h.max(f64::MIN_POSITIVE)).min(1.5);
            if up >= over {
                up = 0.5 * (threshold + over);
            }
            (!tight && up > 1.05 * threshold).then_some(up)
        } else {
            // over (or invalid): scale down by the overshoot and by at least a fifth, or halve
            // the way to a threshold that was within
            over = over.min(threshold);
            last = Some(t);
            match &best {
                Some(b) => {
                    let mid = 0.5 * (b.threshold + threshold);
                    (mid > 1.05 * b.threshold).then_some(mid)
                }
                None => Some(threshold * (0.95 * max_deviation / h).min(0.8)),
            }
        };
        match next {
            Some(n) if attempts < MAX_ATTEMPTS && n.is_finite() && n > 0.0 => threshold = n,
            _ => break,
        }
    }
    // the loop makes at least one attempt, so one of the two is set
    let mut out = best.or(last).ok_or_else(|| MeshingError::Internal {
        stage: "deviation target",
        detail: "no meshing attempt".to_string(),
    })?;
    out.attempts = attempts;
    Ok(out)
}

/// The symmetric Hausdorff distance between `mesh` and the triangulation of `meshing`, over
/// the diagonal.
fn measure(mesh: &TriMesh, meshing: &Meshing) -> Result<f64, MeshingError> {
    let out =
        TriMesh::new(meshing.mesh.positions.clone(), meshing.triangles.clone()).map_err(|e| {
            MeshingError::Internal {
                stage: "deviation target",
                detail: e.to_string(),
            }
        })?;
    let options = DistanceOptions {
        samples: TARGET_SAMPLES,
        ..Default::default()
    };
    let r = hausdorff(mesh, &out, &options).map_err(|e| MeshingError::Internal {
        stage: "deviation target",
        detail: e.to_string(),
    })?;
    Ok(r.hausdorff_relative)
}
