//! A deviation target: the meshing refined until the output's symmetric Hausdorff distance to
//! the input, measured, is at most a given fraction of the bounding-box diagonal.
//!
//! [`extract_mesh_within`] first meshes with the default chords ([`ChordCriterion::Balanced`]:
//! no deviation refinement; on piecewise-planar parts often exact, with the fewest vertices)
//! and keeps that output as a candidate if the measure finds it within the target. Then it
//! runs [`extract_mesh`](super::extract_mesh) under
//! [`ChordCriterion::Deviation`] at a working threshold below the target (the refinement's
//! local measure and the quarter-tolerance allowance of flips and polygons leave a margin),
//! measures the output against the input as [`crate::eval::hausdorff`] does (vertex, edge and
//! area samples both ways), and, while the measure exceeds the target (or the output is
//! invalid), meshes again at a threshold scaled down by the overshoot (by a fifth to a half);
//! while it is well within
//! (below [`SLACK`] of the target), at a larger threshold (fewer vertices), bisecting between
//! the thresholds known to be within and over — at most [`MAX_ATTEMPTS`] times (besides the
//! default chords' attempt), and no further
//! once a larger threshold cannot help (the output has no anchor the threshold chose, or
//! [`MAX_IDLE`] increases in a row gave no fewer vertices), nor once a smaller one does not
//! (an attempt over the target measured no lower than the one before it, [`STALLED`]). The
//! result is the valid output within the target with the fewest vertices (else the attempt
//! closest to the target, valid ones first), with whether the target was met and what was
//! measured. The measure is of the triangulation; the polygons are flat
//! to within a quarter of the working threshold, so any triangulation of them is within the
//! same bound.
//!
//! The measure is the maximum alone ([`one_sided_max`]: a sample no farther than the maximum
//! so far stops at the first triangle within it), on samples in Morton order, exact above
//! [`SEARCH_FLOOR`] of the target (below, the search's decision is the same whatever the
//! value); the input's BVH and samples are built once and shared by every attempt (with the
//! deviation refinement, and by the pipeline across candidate `k`s).

use super::{
    extract_mesh_sharing, ChordCriterion, Meshing, MeshingError, MeshingOptions, POST_GAP,
};
use crate::eval::hausdorff::{one_sided_max, SurfaceSamples};
use crate::eval::{Bvh, DistanceOptions};
use crate::mesh::TriMesh;
use crate::proxy::Proxy;
use std::sync::OnceLock;

/// Most deviation-criterion meshing attempts of [`extract_mesh_within`] (after its one attempt
/// with the default chords).
pub const MAX_ATTEMPTS: usize = 6;

/// The first working threshold, as a fraction of the target.
const FIRST_THRESHOLD: f64 = 0.75;

/// A result within the target and above this fraction of it is kept; below it, a larger
/// threshold is tried (fewer vertices).
const SLACK: f64 = 0.85;

/// Below this fraction of the target the search's measures stop being exact (see
/// [`TargetInput::mesh_within`]): 0.97 / 1.5 would do, a little less keeps a margin.
const SEARCH_FLOOR: f64 = 0.6;

/// A deviation attempt over the target whose measure is at least this fraction of the last
/// one over (at a larger threshold) ends the search.
const STALLED: f64 = 0.98;

/// Threshold increases in a row that gave no fewer vertices, after which the search stops.
const MAX_IDLE: usize = 2;

/// Surface samples per mesh of the measure (vertices are always sampled too).
pub const TARGET_SAMPLES: usize = 200_000;

/// The result of [`extract_mesh_within`].
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct TargetMeshing {
    /// The output kept: within the target with the fewest vertices, else the closest to it
    /// ([`TargetMeshing::better_than`]).
    pub meshing: Meshing,
    /// Its measured symmetric Hausdorff distance to the input over the bounding-box diagonal.
    pub hausdorff_relative: f64,
    /// Whether `hausdorff_relative` is within the target.
    pub target_met: bool,
    /// The working threshold of the output kept (fraction of the diagonal); 0 when the output
    /// kept is the default chords' ([`TargetMeshing::chord`]), which no threshold refined.
    pub threshold: f64,
    /// The chord criterion of the output kept: [`ChordCriterion::Balanced`] (the default
    /// chords were within the target with the fewest vertices) or
    /// [`ChordCriterion::Deviation`].
    pub chord: ChordCriterion,
    /// Meshing attempts made.
    pub attempts: usize,
}

impl TargetMeshing {
    /// Whether this output is the better one to keep: within the target and with fewer
    /// vertices than `other`, or within where `other` is not, or, both over the target, valid
    /// where `other` is not or as valid and closer to the input.
    pub fn better_than(&self, other: &TargetMeshing) -> bool {
        match (self.target_met, other.target_met) {
            (true, true) => self.meshing.validation.vertices < other.meshing.validation.vertices,
            (true, false) => true,
            (false, true) => false,
            (false, false) => {
                (!self.meshing.validation.ok, self.hausdorff_relative)
                    < (!other.meshing.validation.ok, other.hausdorff_relative)
            }
        }
    }
}

/// One meshing attempt of a deviation target, as it is reported.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Attempt {
    /// The number of the attempt (from 1).
    pub attempt: usize,
    /// Its working threshold (fraction of the diagonal); 0 for the default chords' attempt.
    pub threshold: f64,
    /// Its chord criterion: the default ([`ChordCriterion::Balanced`], the first attempt) or
    /// [`ChordCriterion::Deviation`] at `threshold`.
    pub chord: ChordCriterion,
    /// Its output vertices.
    pub vertices: usize,
    /// Its measured symmetric Hausdorff distance over the diagonal, or, with `below`, a bound
    /// above it (the search does not measure below 0.6 of the target exactly).
    pub hausdorff_relative: f64,
    /// Whether `hausdorff_relative` is a bound.
    pub below: bool,
    /// Whether the output is valid and within the target.
    pub within: bool,
    /// Whether the output is valid (an invalid one is never within).
    pub valid: bool,
}

/// Meshes the partition (`labels`, `proxies`) of `mesh` so that the output is within
/// `max_deviation` (fraction of the bounding-box diagonal, > 0) of the input, measured both
/// ways; `options` gives every other meshing option (its chord criterion is replaced: the
/// default chords first, then the deviation criterion). Deterministic. Cost: one
/// [`extract_mesh`](super::extract_mesh) and one Hausdorff measure per attempt.
pub fn extract_mesh_within(
    mesh: &TriMesh,
    labels: &[u32],
    proxies: &[Proxy],
    options: &MeshingOptions,
    max_deviation: f64,
) -> Result<TargetMeshing, MeshingError> {
    TargetInput::new(mesh).mesh_within(labels, proxies, options, max_deviation, None, &mut |_| {})
}

/// What the attempts of deviation targets on one input share: its BVH (also the deviation
/// refinement's) and its samples, each built on first use.
pub(crate) struct TargetInput<'a> {
    mesh: &'a TriMesh,
    bvh: OnceLock<Bvh>,
    samples: Option<SurfaceSamples>,
}

impl<'a> TargetInput<'a> {
    /// The shared state of `mesh`, nothing built yet.
    pub(crate) fn new(mesh: &'a TriMesh) -> Self {
        Self {
            mesh,
            bvh: OnceLock::new(),
            samples: None,
        }
    }

    /// [`extract_mesh_within`] on this input, each attempt reported to `on`. With `beat` (the
    /// vertex count of an output within the target found otherwise, e.g. at another `k`),
    /// attempts within the target with as many vertices or more count as making no progress.
    pub(crate) fn mesh_within(
        &mut self,
        labels: &[u32],
        proxies: &[Proxy],
        options: &MeshingOptions,
        max_deviation: f64,
        beat: Option<usize>,
        on: &mut dyn FnMut(Attempt),
    ) -> Result<TargetMeshing, MeshingError> {
        if !(max_deviation.is_finite() && max_deviation > 0.0) {
            return Err(MeshingError::InvalidOption {
                name: "max deviation",
                value: max_deviation,
                expected: "a finite fraction of the diagonal > 0",
            });
        }
        // below this the measure need not be exact: it decides nothing (a result within it
        // raises the threshold by the most allowed, 1.5×), so the kept output alone is
        // measured again, exactly, if it fell below
        let floor = SEARCH_FLOOR * max_deviation;
        let mut threshold = FIRST_THRESHOLD * max_deviation;
        let mut attempts = 0;
        // the largest threshold known to overshoot
        let mut over = f64::INFINITY;
        // raising the threshold in a row without fewer vertices
        let mut idle = 0;
        // the measure of the last deviation attempt over the target
        let mut last_over: Option<f64> = None;
        // the default chords: a candidate when within (exact on many CAD parts, where the
        // deviation criterion would stop at its threshold with more vertices); its polygons
        // are at most POST_GAP of the target thick, and its triangulation must leave that
        // margin: any triangulation of its polygons is then within the target too
        attempts += 1;
        let opts = MeshingOptions {
            chord: ChordCriterion::default(),
            post_gap: Some(POST_GAP * max_deviation),
            ..options.clone()
        };
        // the output to keep so far (`TargetMeshing::better_than`): within the target with
        // the fewest vertices, else the closest to it
        let mut kept = self.attempt(
            labels,
            proxies,
            &opts,
            0.0,
            (1.0 - POST_GAP) * max_deviation,
            floor,
            attempts,
            on,
        )?;
        loop {
            attempts += 1;
            let opts = MeshingOptions {
                chord: ChordCriterion::Deviation { threshold },
                ..options.clone()
            };
            let t = self.attempt(
                labels,
                proxies,
                &opts,
                threshold,
                max_deviation,
                floor,
                attempts,
                on,
            )?;
            let (target_met, h) = (t.target_met, t.hausdorff_relative);
            // the anchors the threshold decides: without any, a larger one changes nothing
            let r = &t.meshing.refinement;
            let chosen = r.chord_anchors + r.deviation_anchors;
            let better = t.better_than(&kept);
            let next = if target_met {
                // within: while well within the target, try a larger threshold (fewer
                // vertices), below any that overshot
                let tight = h >= SLACK * max_deviation;
                // (`better`: fewer vertices than any output within so far)
                let v = t.meshing.validation.vertices;
                if better && beat.is_none_or(|b| v < b) {
                    idle = 0;
                } else {
                    idle += 1;
                }
                if better {
                    kept = t;
                }
                let mut up = threshold * (0.97 * max_deviation / h.max(f64::MIN_POSITIVE)).min(1.5);
                if up >= over {
                    up = 0.5 * (threshold + over);
                }
                let stuck = chosen == 0 || idle >= MAX_IDLE;
                (!tight && !stuck && up > 1.05 * threshold).then_some(up)
            } else {
                // over (or invalid): scale down by the overshoot and by at least a fifth, or
                // halve the way to a threshold that was within; not if a smaller threshold
                // than the last one over brought the measure no lower (what keeps the output
                // from the target does not depend on the threshold: a region the refinement
                // could not refine further)
                over = over.min(threshold);
                let stalled = last_over.is_some_and(|l| h >= STALLED * l);
                last_over = Some(h);
                if better {
                    kept = t;
                }
                // (an output over the target is never better than one within)
                if kept.target_met && kept.threshold > 0.0 {
                    let mid = 0.5 * (kept.threshold + threshold);
                    (mid > 1.05 * kept.threshold).then_some(mid)
                } else if stalled {
                    None
                } else {
                    // (at most halved: an overshoot of more than twice the target is not the
                    // threshold's doing alone, and a much smaller one costs many vertices)
                    Some(threshold * (0.95 * max_deviation / h).clamp(0.5, 0.8))
                }
            };
            match next {
                // (the first attempt was the default chords')
                Some(n) if attempts <= MAX_ATTEMPTS && n.is_finite() && n > 0.0 => threshold = n,
                _ => break,
            }
        }
        let mut out = kept;
        if out.hausdorff_relative <= floor {
            out.hausdorff_relative = self.measure(&out.meshing, 0.0)?;
        }
        out.attempts = attempts;
        Ok(out)
    }

    /// One attempt: meshes the partition with `opts`, measures the output (exactly above
    /// `floor`), reports it to `on` as attempt number `attempt` at `threshold` (0 for the
    /// default chords) and returns it, within the target when valid and measured at most
    /// `within`.
    #[allow(clippy::too_many_arguments)]
    fn attempt(
        &mut self,
        labels: &[u32],
        proxies: &[Proxy],
        opts: &MeshingOptions,
        threshold: f64,
        within: f64,
        floor: f64,
        attempt: usize,
        on: &mut dyn FnMut(Attempt),
    ) -> Result<TargetMeshing, MeshingError> {
        let meshing = extract_mesh_sharing(self.mesh, &self.bvh, labels, proxies, opts)?;
        let h = self.measure(&meshing, floor)?;
        let target_met = h <= within && meshing.validation.ok;
        on(Attempt {
            attempt,
            threshold,
            chord: opts.chord,
            vertices: meshing.validation.vertices,
            hausdorff_relative: h,
            below: h <= floor,
            within: target_met,
            valid: meshing.validation.ok,
        });
        Ok(TargetMeshing {
            meshing,
            hausdorff_relative: h,
            target_met,
            threshold,
            chord: opts.chord,
            attempts: attempt,
        })
    }

    /// The symmetric Hausdorff distance between the input and the triangulation of
    /// `meshing`, over the diagonal, or `floor` if that is larger: what
    /// [`crate::eval::hausdorff`] gives at [`TARGET_SAMPLES`], from the maxima alone.
    fn measure(&mut self, meshing: &Meshing, floor: f64) -> Result<f64, MeshingError> {
        let mesh = self.mesh;
        let out = TriMesh::new(meshing.mesh.positions.clone(), meshing.triangles.clone())
            .map_err(internal)?;
        let (out_bvh, out_samples) = rayon::join(|| Bvh::new(&out), || samples_of(&out));
        let out_samples = out_samples?;
        let samples = match &mut self.samples {
            Some(s) => s,
            empty => empty.insert(samples_of(mesh)?),
        };
        let diagonal = mesh.diagonal();
        let into_output = one_sided_max(samples, &out_bvh, floor * diagonal);
        let bvh = self.bvh.get_or_init(|| Bvh::new(mesh));
        Ok(one_sided_max(&out_samples, bvh, into_output) / diagonal)
    }
}

/// The samples of the measure on `mesh`: vertices, edges and [`TARGET_SAMPLES`] area points,
/// in Morton order.
fn samples_of(mesh: &TriMesh) -> Result<SurfaceSamples, MeshingError> {
    let options = DistanceOptions {
        samples: TARGET_SAMPLES,
        ..Default::default()
    };
    Ok(SurfaceSamples::new(mesh, &options)
        .map_err(internal)?
        .coherent())
}

/// An internal error of the deviation target (a failure the checks before rule out).
fn internal(e: impl std::fmt::Display) -> MeshingError {
    MeshingError::Internal {
        stage: "deviation target",
        detail: e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{shapes, PartitionOptions};

    /// Within the target the fewest vertices win; over it, valid outputs first, then the
    /// closest (a search that misses its target keeps its best attempt, not its last).
    #[test]
    fn outputs_within_win_by_vertices_and_outputs_over_by_distance() {
        let mesh = shapes::torus(2.0, 0.6, 24, 12);
        let options = PartitionOptions {
            k: Some(12),
            ..Default::default()
        };
        let (p, _) = crate::partition(&mesh, &options).unwrap();
        let meshing =
            super::super::extract_mesh(&mesh, &p.labels, &p.proxies, &Default::default()).unwrap();
        assert!(meshing.validation.ok);
        let out = |h: f64, met: bool, valid: bool, vertices: usize| {
            let mut m = meshing.clone();
            m.validation.ok = valid;
            m.validation.vertices = vertices;
            TargetMeshing {
                meshing: m,
                hausdorff_relative: h,
                target_met: met,
                threshold: 0.01,
                chord: ChordCriterion::default(),
                attempts: 1,
            }
        };
        // within: fewer vertices, whatever the distance
        assert!(out(0.009, true, true, 100).better_than(&out(0.001, true, true, 101)));
        assert!(!out(0.001, true, true, 101).better_than(&out(0.009, true, true, 100)));
        // within beats over
        assert!(out(0.009, true, true, 500).better_than(&out(0.011, false, true, 100)));
        assert!(!out(0.011, false, true, 100).better_than(&out(0.009, true, true, 500)));
        // over: closer, whatever the vertices; valid before invalid
        assert!(out(0.02, false, true, 900).better_than(&out(0.03, false, true, 100)));
        assert!(out(0.05, false, true, 100).better_than(&out(0.02, false, false, 100)));
        assert!(!out(0.02, false, false, 100).better_than(&out(0.05, false, true, 100)));
        // a tie is not better
        assert!(!out(0.02, false, true, 100).better_than(&out(0.02, false, true, 100)));
    }
}
