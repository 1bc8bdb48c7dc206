//! Meshing (paper §4): turn a partition and its proxies into a concise, valid polygon mesh —
//! anchors, chords, a discrete constrained Delaunay triangulation, edge flips, polygons.
//!
//! [`extract_mesh`] runs the stages in order:
//! * [`surface`](self) — cut the input into an oriented manifold with boundary and group faces
//!   into connected patches of equal label (so messy inputs mesh like clean ones); a patch that
//!   covers a whole closed component (no boundary to build a polygon from) is split in two by a
//!   small L²,¹ clustering of its normals ([`RefineCounts::split_regions`]);
//! * `anchors` — region boundary loops, junction anchors, at least three anchors per loop,
//!   anchor positions (projection onto the incident proxies, with a safeguard);
//! * `chords` — recursive chord subdivision of the boundary arcs (the paper's criterion, alone
//!   or with the partition's flatness as an absolute bound — the default — or plain distance),
//!   and a fix-up so that no two chords join the same anchors;
//! * [`cdt`](self) — discrete constrained Delaunay triangulation by multi-source flooding, and
//!   each triangle's *reference*: the area vector of the input surface it replaces;
//! * `refine` — per-region checks, then local refinement of the regions that fail: anchors
//!   added where the defect is (on the arc that strays from its chord, at the dual vertex of a
//!   bad triangle, between two cells that must not touch), only those regions and their
//!   neighbours re-flooded; the few regions that still fail are triangulated in their plane or
//!   by simplifying their own input faces (`collapse`); then, under
//!   [`ChordCriterion::Deviation`], the deviation refinement: anchors where the
//!   output and the input are farther apart than the threshold, on arcs and inside regions;
//! * `flips` — compactness-improving edge flips inside regions;
//! * `polygons` — quads, then larger convex polygons within an angle bound;
//! * `mod@validate` — the validator (public), run on every result;
//! * `target` — `extract_mesh_within`: the meshing refined until the measured Hausdorff
//!   distance to the input is within a target.
//!
//! Guarantees, checked by [`validate()`] on every output and reported in
//! [`Meshing::validation`]: for a closed, manifold, consistently oriented input the output is
//! closed, manifold and oriented like the input; it has no duplicate faces, no zero-area faces
//! and no flipped faces; every face carries its input proxy id; open inputs keep their boundary
//! loops (a two-edge slit left by a cut non-manifold edge is closed instead) and several
//! components stay several components. Where a region cannot be meshed
//! ([`RefineCounts::failed_regions`]), the report says what is wrong instead of hiding it.
//!
//! **Flipped faces** are defined against the input surface, not against the proxy's normal: a
//! face is flipped when its area vector points against the area vector of the input surface it
//! replaces, `½ ∮ x × dx` along the surface paths of its edges (Stokes; see [`cdt`](self)),
//! reported as [`Meshing::face_normals`]. A region curving by more than 90° (an L² region on a
//! cylinder, an L²,¹ region at k = 200 on a scan) legitimately has faces turned away from its
//! mean normal ([`RefineCounts::faces_against_proxy`] counts them), but no face is ever inverted
//! relative to the part of the surface it stands for. Exceptions, documented where they are
//! made: a region triangulated in its plane is checked against its proxy normal (its chord
//! polygon projects onto that plane as a simple polygon), and the fan of a collapse against the
//! star it replaces.
//!
//! **Topology.** A handle inside one region (a tunnel that enters and leaves the same region;
//! scans are full of tiny ones) is closed over rather than preserved, which would take anchors
//! all around it: the output's genus is the input's minus [`RefineCounts::closed_handles`].
//!
//! Cost: O(F log F) for the first triangulation (parallel over regions), then O(R log R) per
//! refined region of R faces and round; about 1 µs per input face in all on the shared meshes.

/// `Clone` for a struct with named fields, whose `clone_from` clones field by field into the
/// existing value (the derived one clones whole and drops the old value, so no buffer is
/// reused): for the refinement's snapshot before each deviation round. Every field is listed,
/// or `clone` does not compile.
macro_rules! clone_by_field {
    ($ty:ident $(<$lt:lifetime>)? { $($field:ident),* $(,)? }) => {
        impl$(<$lt>)? Clone for $ty$(<$lt>)? {
            fn clone(&self) -> Self {
                Self { $($field: Clone::clone(&self.$field)),* }
            }

            fn clone_from(&mut self, source: &Self) {
                $(Clone::clone_from(&mut self.$field, &source.$field);)*
            }
        }
    };
}

mod anchors;
mod cdt;
mod chords;
mod flips;
mod polygons;
mod refine;
mod split;
mod surface;
mod target;
mod validate;

pub use refine::placement::{Placement, UnknownPlacement};
pub(crate) use target::TargetInput;
pub use target::{extract_mesh_within, Attempt, TargetMeshing, TARGET_SAMPLES};
pub use validate::{validate, ValidationReference, ValidationReport};

use crate::geometry::{self, Vec3};
use crate::mesh::{PolyMesh, TriMesh};
use crate::proxy::Proxy;
use std::collections::{HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::OnceLock;
use std::time::Instant;
use surface::{Surface, NONE};
use thiserror::Error;

/// How boundary arcs are subdivided into chords (paper §4, "Edge Extraction").
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ChordCriterion {
    /// The paper's criterion: split while `d · sin(N_i, N_j) / |ab|` exceeds `threshold`
    /// (`d`: largest distance of an arc vertex to the chord `ab`; `N_i`, `N_j`: the proxy
    /// normals on both sides; `sin = 1` on the mesh boundary). Dimensionless, ≥ 0; smaller is
    /// finer. 0.2 splits a circular arc between perpendicular proxies once it spans more than
    /// about 90° (`tan(θ/4)/2 > 0.2`), and never splits arcs between nearly coplanar proxies.
    Paper {
        /// Threshold, ≥ 0.
        threshold: f64,
    },
    /// The output fitted to the partition's own deviation `ε`, its *flatness*: the largest
    /// distance of an input vertex to its region's proxy plane. The regions' flatness sets how
    /// close to the input the output can come at this k; a part of the output that strays
    /// farther would be its worst part, one that strays much less costs vertices and brings
    /// it no closer. So:
    /// * an arc is split wherever `d · sin(N_i, N_j)` exceeds `ε` (`sin = 1` on the mesh
    ///   boundary, as in the paper's test), and by the paper's test only where `d · sin` also
    ///   exceeds `ε / 4`;
    /// * once the triangulation is valid, an input vertex farther than `ε` from its region's
    ///   triangles becomes an anchor (farthest first, rounds like the deviation criterion's):
    ///   curved regions get interior vertices, and every input vertex ends within `ε` of the
    ///   output (before the compactness flips);
    /// * polygons are at most `ε / 4` thick (so that any triangulation of them is as close to
    ///   the input as the output's).
    ///
    /// Piecewise-planar parts come out exact (each kink of a border or crease gets its vertex,
    /// nothing else), curved ones get vertices where they bend away from their boundary.
    /// `threshold` is the paper test's. The default.
    Balanced {
        /// Threshold of the paper's test, ≥ 0.
        threshold: f64,
    },
    /// Split while `d / diagonal` exceeds `threshold` (`diagonal`: the input's bounding-box
    /// diagonal), whatever the angle between the proxies. Range ≥ 0; e.g. 0.005.
    Distance {
        /// Threshold, ≥ 0, relative to the bounding-box diagonal.
        threshold: f64,
    },
    /// Split arcs, and add anchors inside regions, wherever the output deviates from the
    /// input by more than `threshold · diagonal` in either direction — an input vertex far
    /// from the output triangles around it, or a point of an output triangle (centroid, edge
    /// midpoints) far from the input faces it replaces — measured locally once the
    /// triangulation is valid, until both are within the threshold (`refine` explains the
    /// rounds). Range ≥ 0; e.g. 0.01. Arcs are not split beforehand by any other criterion.
    Deviation {
        /// Largest deviation, ≥ 0, relative to the bounding-box diagonal.
        threshold: f64,
    },
}

impl ChordCriterion {
    /// The threshold, whichever the criterion.
    pub fn threshold(self) -> f64 {
        match self {
            ChordCriterion::Paper { threshold }
            | ChordCriterion::Balanced { threshold }
            | ChordCriterion::Distance { threshold }
            | ChordCriterion::Deviation { threshold } => threshold,
        }
    }
}

impl ChordCriterion {
    /// The criterion's name: `"balanced"`, `"paper"`, `"distance"` or `"deviation"`.
    pub fn name(self) -> &'static str {
        match self {
            ChordCriterion::Paper { .. } => "paper",
            ChordCriterion::Balanced { .. } => "balanced",
            ChordCriterion::Distance { .. } => "distance",
            ChordCriterion::Deviation { .. } => "deviation",
        }
    }

    /// The same criterion with another threshold.
    pub fn with_threshold(self, threshold: f64) -> Self {
        match self {
            ChordCriterion::Paper { .. } => ChordCriterion::Paper { threshold },
            ChordCriterion::Balanced { .. } => ChordCriterion::Balanced { threshold },
            ChordCriterion::Distance { .. } => ChordCriterion::Distance { threshold },
            ChordCriterion::Deviation { .. } => ChordCriterion::Deviation { threshold },
        }
    }
}

/// The error of parsing an unknown chord criterion name.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error(
    "unknown chord criterion {0:?}: expected \"balanced\", \"deviation\", \"paper\" or \"distance\""
)]
pub struct UnknownChordCriterion(pub String);

impl std::str::FromStr for ChordCriterion {
    type Err = UnknownChordCriterion;

    /// A criterion by name (case-insensitive), with its default threshold.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "paper" => Ok(ChordCriterion::Paper {
                threshold: DEFAULT_CHORD_THRESHOLD,
            }),
            "balanced" => Ok(ChordCriterion::Balanced {
                threshold: DEFAULT_CHORD_THRESHOLD,
            }),
            "distance" => Ok(ChordCriterion::Distance {
                threshold: DEFAULT_DISTANCE_THRESHOLD,
            }),
            "deviation" => Ok(ChordCriterion::Deviation {
                threshold: DEFAULT_DEVIATION_THRESHOLD,
            }),
            _ => Err(UnknownChordCriterion(s.to_string())),
        }
    }
}

/// The error of parsing an unknown output kind name.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("unknown output kind {0:?}: expected \"polygons\" or \"triangles\"")]
pub struct UnknownOutputKind(pub String);

impl std::str::FromStr for OutputKind {
    type Err = UnknownOutputKind;

    /// `"polygons"` or `"triangles"` (case-insensitive).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "polygons" => Ok(OutputKind::Polygons),
            "triangles" => Ok(OutputKind::Triangles),
            _ => Err(UnknownOutputKind(s.to_string())),
        }
    }
}

impl Default for ChordCriterion {
    /// [`ChordCriterion::Balanced`]: the paper's test plus the partition's flatness. (The
    /// deviation criterion is not the default: see the README's "Faithful meshing" for its
    /// cost.)
    fn default() -> Self {
        ChordCriterion::Balanced {
            threshold: DEFAULT_CHORD_THRESHOLD,
        }
    }
}

/// Default threshold of [`ChordCriterion::Paper`] and of the paper's test in
/// [`ChordCriterion::Balanced`].
pub const DEFAULT_CHORD_THRESHOLD: f64 = 0.2;

/// Default threshold of [`ChordCriterion::Distance`] (fraction of the bounding-box diagonal).
pub const DEFAULT_DISTANCE_THRESHOLD: f64 = 0.005;

/// Default threshold of [`ChordCriterion::Deviation`] (fraction of the bounding-box diagonal).
pub const DEFAULT_DEVIATION_THRESHOLD: f64 = 0.01;

/// What [`Meshing::mesh`] holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OutputKind {
    /// Convex polygons after both merging passes (the default).
    #[default]
    Polygons,
    /// The triangulation (after edge flips).
    Triangles,
}

/// Options of [`extract_mesh`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MeshingOptions {
    /// Chord subdivision. Default: [`ChordCriterion::Balanced`] with threshold
    /// [`DEFAULT_CHORD_THRESHOLD`] (0.2).
    pub chord: ChordCriterion,
    /// Polygons or triangles. Default polygons.
    pub output: OutputKind,
    /// Largest angle, in degrees, between a merged polygon's normal and the normal of any
    /// triangle it is made of; also the largest angle between the two triangles of a quad.
    /// Default 20 (the paper's). Range `[0, 90)`.
    pub polygon_angle_degrees: f64,
    /// Run the compactness edge-flip pass. Default true.
    pub flip_edges: bool,
    /// Where the output vertices go (`refine::placement`). Default [`Placement::Anchors`].
    pub placement: Placement,
    /// A bound of the deviation target on the thickness of the output polygons, fraction of
    /// the diagonal, besides the chord criterion's own (none: only that).
    pub(crate) post_gap: Option<f64>,
}

impl Default for MeshingOptions {
    fn default() -> Self {
        Self {
            chord: ChordCriterion::default(),
            output: OutputKind::Polygons,
            polygon_angle_degrees: 20.0,
            flip_edges: true,
            placement: Placement::Anchors,
            post_gap: None,
        }
    }
}

impl MeshingOptions {
    /// Checks every value range: the chord threshold (finite, ≥ 0) and the polygon angle
    /// (degrees in [0, 90)).
    ///
    /// # Errors
    /// [`MeshingError::InvalidOption`] naming the first option out of its range.
    pub fn validate(&self) -> Result<(), MeshingError> {
        let t = self.chord.threshold();
        if !(t.is_finite() && t >= 0.0) {
            return Err(MeshingError::InvalidOption {
                name: "chord threshold",
                value: t,
                expected: "a finite number >= 0",
            });
        }
        let a = self.polygon_angle_degrees;
        if !(a.is_finite() && (0.0..90.0).contains(&a)) {
            return Err(MeshingError::InvalidOption {
                name: "polygon angle",
                value: a,
                expected: "degrees in [0, 90)",
            });
        }
        Ok(())
    }
}

/// How often each fallback was needed.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct RefineCounts {
    /// Anchors added so that every loop has at least three.
    pub loop_anchors: usize,
    /// Anchors added by chord subdivision.
    pub chord_anchors: usize,
    /// Anchors added so that no two chords join the same pair of anchors.
    pub fixup_anchors: usize,
    /// Regions whose first discrete triangulation was rejected, by reason: no triangle.
    pub empty: usize,
    /// … a zero-area triangle.
    pub degenerate: usize,
    /// … a triangle facing away from the surface it replaces.
    pub flipped: usize,
    /// … triangles not filling the chord polygon exactly.
    pub boundary: usize,
    /// … an edge used twice in one direction.
    pub edge: usize,
    /// … two triangles over the same anchors.
    pub duplicate: usize,
    /// … wrong topology (Euler characteristic).
    pub topology: usize,
    /// … a pinched fan at an anchor.
    pub vertex: usize,
    /// … an edge or triangle also used by another region.
    pub conflict: usize,
    /// Regions that needed at least one refinement round (`refine`).
    pub refined_regions: usize,
    /// Anchors added on arcs by the refinement.
    pub arc_anchors: usize,
    /// Regions that got interior anchors from the refinement.
    pub steiner_regions: usize,
    /// Interior anchors added by the refinement.
    pub steiner_anchors: usize,
    /// Anchors moved back to their input vertex by the refinement.
    pub pinned_anchors: usize,
    /// Regions finally triangulated in their proxy plane.
    pub planar_regions: usize,
    /// Regions triangulated by simplifying their input faces (edge collapses) where the
    /// flooding construction would not become valid.
    pub collapsed_regions: usize,
    /// Regions meshed face by face as the last resort.
    pub exploded_regions: usize,
    /// Regions that could not be repaired (the validator reports their defects).
    pub failed_regions: usize,
    /// Handles (tunnels entering and leaving one region) closed over by the triangulation:
    /// the output's genus is the input's minus this ([`check`](self) explains why).
    pub closed_handles: usize,
    /// Refinement rounds made after the first triangulation.
    pub rounds: usize,
    /// Regions covering a whole closed component, split in parts before meshing.
    pub split_regions: usize,
    /// Zero-area output triangles (collinear anchors) removed by flipping their longest edge
    /// (or dropped, on the boundary).
    pub flat_flips: usize,
    /// Regions that could not be meshed at all (degenerate chord polygons), merged into a
    /// neighbouring region before the meshing started over.
    pub merged_regions: usize,
    /// Output faces whose normal points against their input proxy's normal (allowed: a region
    /// curving by more than 90° cannot be meshed otherwise; flips are checked against the
    /// surface each face replaces, [`Meshing::face_normals`]).
    pub faces_against_proxy: usize,
    /// Edge flips made.
    pub flips: usize,
    /// Anchors added by the deviation refinement ([`ChordCriterion::Deviation`]; under
    /// [`ChordCriterion::Balanced`], where a region's input strays farther than the
    /// partition's flatness from its triangles).
    pub deviation_anchors: usize,
    /// Rounds of the deviation refinement (those kept).
    pub deviation_rounds: usize,
    /// Deviation rounds undone: after them the refinement could not make every region valid
    /// again, so the output is the valid one from before them (farther than the tolerance
    /// from the input where they would have added anchors).
    pub undone_deviation_rounds: usize,
    /// Output vertices moved from their anchor by [`MeshingOptions::placement`].
    pub placed_vertices: usize,
}

impl RefineCounts {
    fn count_defect(&mut self, d: refine::check::Defect) {
        use refine::check::Defect::*;
        match d {
            Empty => self.empty += 1,
            Degenerate => self.degenerate += 1,
            Flipped => self.flipped += 1,
            Boundary => self.boundary += 1,
            Edge => self.edge += 1,
            Duplicate => self.duplicate += 1,
            Topology => self.topology += 1,
            Vertex => self.vertex += 1,
            Conflict => self.conflict += 1,
        }
    }

    /// Every count by name, [`Self::rejected_regions`] included: the one list the CLI's JSON
    /// and the Python report are made from, so a count added here appears everywhere.
    pub fn named(&self) -> Vec<(&'static str, usize)> {
        vec![
            ("loop_anchors", self.loop_anchors),
            ("chord_anchors", self.chord_anchors),
            ("fixup_anchors", self.fixup_anchors),
            ("rejected_regions", self.rejected_regions()),
            ("empty", self.empty),
            ("degenerate", self.degenerate),
            ("flipped", self.flipped),
            ("boundary", self.boundary),
            ("edge", self.edge),
            ("duplicate", self.duplicate),
            ("topology", self.topology),
            ("vertex", self.vertex),
            ("conflict", self.conflict),
            ("refined_regions", self.refined_regions),
            ("arc_anchors", self.arc_anchors),
            ("steiner_regions", self.steiner_regions),
            ("steiner_anchors", self.steiner_anchors),
            ("pinned_anchors", self.pinned_anchors),
            ("planar_regions", self.planar_regions),
            ("collapsed_regions", self.collapsed_regions),
            ("exploded_regions", self.exploded_regions),
            ("failed_regions", self.failed_regions),
            ("closed_handles", self.closed_handles),
            ("rounds", self.rounds),
            ("split_regions", self.split_regions),
            ("flat_flips", self.flat_flips),
            ("merged_regions", self.merged_regions),
            ("faces_against_proxy", self.faces_against_proxy),
            ("flips", self.flips),
            ("deviation_anchors", self.deviation_anchors),
            ("deviation_rounds", self.deviation_rounds),
            ("undone_deviation_rounds", self.undone_deviation_rounds),
            ("placed_vertices", self.placed_vertices),
        ]
    }

    /// Regions whose discrete triangulation was rejected, all reasons together.
    pub fn rejected_regions(&self) -> usize {
        self.empty
            + self.degenerate
            + self.flipped
            + self.boundary
            + self.edge
            + self.duplicate
            + self.topology
            + self.vertex
            + self.conflict
    }
}

#[cfg(test)]
mod tests {
    use super::{ChordCriterion, OutputKind, RefineCounts};

    #[test]
    fn option_enums_parse_their_names() {
        for c in [
            ChordCriterion::Paper { threshold: 0.2 },
            ChordCriterion::Balanced { threshold: 0.2 },
            ChordCriterion::Distance { threshold: 0.005 },
            ChordCriterion::Deviation { threshold: 0.01 },
        ] {
            let parsed: ChordCriterion = c.name().to_uppercase().parse().unwrap();
            assert_eq!(parsed, c);
            assert_eq!(parsed.with_threshold(0.5).threshold(), 0.5);
        }
        assert!("sagitta".parse::<ChordCriterion>().is_err());
        assert_eq!("Triangles".parse(), Ok(OutputKind::Triangles));
        assert_eq!("polygons".parse(), Ok(OutputKind::Polygons));
        assert!("quads".parse::<OutputKind>().is_err());
    }

    #[test]
    fn named_counts_cover_every_field() {
        let fields = format!("{:?}", RefineCounts::default())
            .matches(": ")
            .count();
        // every field, and the derived rejected_regions
        assert_eq!(RefineCounts::default().named().len(), fields + 1);
    }
}

/// Wall-clock seconds of each stage.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[non_exhaustive]
pub struct MeshingTimings {
    /// Cut surface, loops, anchors, chords, placement.
    pub anchors_s: f64,
    /// Flooding, extraction, checks and refinement.
    pub triangulation_s: f64,
    /// Edge flips and polygon merging.
    pub polygons_s: f64,
    /// Validation.
    pub validation_s: f64,
    /// Everything.
    pub total_s: f64,
}

/// The result of [`extract_mesh`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Meshing {
    /// The output: polygons or triangles (per [`MeshingOptions::output`]), with `face_proxy`.
    pub mesh: PolyMesh,
    /// The triangulation before polygon merging: `#T` triangles over `mesh.positions`.
    pub triangles: Vec<[u32; 3]>,
    /// `#T` proxy ids of `triangles`.
    pub triangle_proxy: Vec<u32>,
    /// The partition the output was built from: `#F` proxy ids in input face order. It is the
    /// given `labels` except where the meshing had to change the partition — faces of a
    /// region it could not mesh join a neighbouring region, and flat slivers are absorbed by
    /// their neighbour ([`Meshing::relabelled_faces`] counts them). Regions split because
    /// they covered a whole closed component keep their proxy id.
    pub labels: Vec<u32>,
    /// Number of faces whose label in [`Meshing::labels`] differs from the given one (0 on
    /// every shared test mesh).
    pub relabelled_faces: usize,
    /// Reference orientation of each face of `mesh` (unit vectors): the direction of the area
    /// vector of the input surface the face replaces ([`cdt`](self) explains how it is
    /// computed). The validator checks flips against it.
    pub face_normals: Vec<Vec3>,
    /// Number of anchors (= output vertices).
    pub anchors: usize,
    /// Largest distance between an anchor and its input vertex (input units).
    pub max_anchor_displacement: f64,
    /// `max_anchor_displacement` divided by the input's bounding-box diagonal.
    pub max_anchor_displacement_relative: f64,
    /// Under [`ChordCriterion::Balanced`], the partition's flatness bound the chords and the
    /// interior vertices were fitted to (the largest distance of an input vertex to its
    /// region's proxy plane, at least 10⁻⁶), relative to the bounding-box diagonal; `None`
    /// under the other criteria.
    pub flatness_relative: Option<f64>,
    /// The validator's verdict on `mesh`.
    pub validation: ValidationReport,
    /// Fallbacks used.
    pub refinement: RefineCounts,
    /// Stage timings.
    pub timings: MeshingTimings,
}

/// Why [`extract_mesh`] cannot run.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MeshingError {
    /// The labels array does not have one entry per face.
    #[error("expected {expected} labels (one per face), got {got}")]
    LabelsLength {
        /// Number of faces.
        expected: usize,
        /// Number of labels.
        got: usize,
    },
    /// A label has no proxy.
    #[error("face {face} has label {label}, but there are only {proxies} proxies")]
    LabelOutOfRange {
        /// Face index.
        face: usize,
        /// Its label.
        label: u32,
        /// Number of proxies.
        proxies: usize,
    },
    /// A proxy used by some face has a non-unit or non-finite normal, or a non-finite center.
    #[error("proxy {proxy} is invalid: {reason}")]
    InvalidProxy {
        /// Proxy index.
        proxy: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// An option is out of range.
    #[error("{name} = {value} is invalid: {expected}")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// Value given.
        value: f64,
        /// What is expected.
        expected: &'static str,
    },
    /// A region covers a whole closed component: it has no boundary to build a polygon from.
    #[error(
        "region of proxy {proxy} ({faces} faces) covers a whole closed component and has no \
         boundary to mesh; use at least two proxies per closed component (raise k)"
    )]
    ClosedRegion {
        /// Proxy index.
        proxy: usize,
        /// Number of faces of the region.
        faces: usize,
    },
    /// No face is usable (every face repeats a vertex or has zero area).
    #[error("the mesh has no usable face (every face repeats a vertex or has zero area)")]
    NoUsableFace,
    /// An internal invariant failed (a bug: please report it with the input).
    #[error("internal error in {stage}: {detail}")]
    Internal {
        /// Stage.
        stage: &'static str,
        /// Details.
        detail: String,
    },
}

/// Largest surface displacement of an edge flip or of a polygon's non-planarity, as a fraction
/// of the [`ChordCriterion::Deviation`] tolerance (of the partition's flatness under
/// [`ChordCriterion::Balanced`]).
pub(crate) const POST_GAP: f64 = 0.25;

/// Most rounds of splitting regions that cover a whole closed component.
const MAX_CLOSED_SPLITS: usize = 4;

/// Most times the meshing starts over after merging the regions it could not mesh into their
/// neighbours (degenerate regions only: on the shared meshes it never happens).
const MAX_MERGE_PASSES: usize = 2;

/// Builds the concise mesh of a partition (paper §4).
///
/// * `mesh` — the input surface (any: open, non-manifold, several components, degenerate
///   faces are cut or ignored, see the module documentation);
/// * `labels` — `#F` proxy ids in input face order, each `< proxies.len()` (e.g.
///   [`crate::Partition::labels`]);
/// * `proxies` — the proxies (e.g. [`crate::Partition::proxies`]); only `center` and `normal`
///   are used.
///
/// Returns the mesh with its validation report, or an error for invalid arguments. Cost:
/// O(F log F) for the first triangulation, then O(R log R) per refined region of R faces
/// (`refine`).
pub fn extract_mesh(
    mesh: &TriMesh,
    labels: &[u32],
    proxies: &[Proxy],
    options: &MeshingOptions,
) -> Result<Meshing, MeshingError> {
    extract_mesh_sharing(mesh, &OnceLock::new(), labels, proxies, options)
}

/// [`extract_mesh`] with the input's BVH shared with the caller (built on first use, by the
/// deviation refinement or by the caller), for a caller that meshes the same input many times.
pub(crate) fn extract_mesh_sharing(
    mesh: &TriMesh,
    input: &OnceLock<crate::eval::Bvh>,
    labels: &[u32],
    proxies: &[Proxy],
    options: &MeshingOptions,
) -> Result<Meshing, MeshingError> {
    let t_start = Instant::now();
    check_arguments(mesh, labels, proxies, options)?;
    let diagonal = mesh.diagonal();

    // cut surface
    let mut surf = Surface::cut(mesh);
    surf.drop_flat_components();
    if !surf.face_ok.iter().any(|&ok| ok) {
        return Err(MeshingError::NoUsableFace);
    }

    // patches and their loops; a patch without boundary (a whole closed component) is split
    let mut work_labels = labels.to_vec();
    let mut planes: Vec<geometry::Plane> = proxies
        .iter()
        .map(|p| geometry::Plane {
            point: p.center,
            normal: p.normal,
        })
        .collect();
    let mut parent: Vec<u32> = (0..proxies.len() as u32).collect();
    let mut scratch = vec![NONE; mesh.num_faces()];
    let mut split_regions = 0;
    let mut merged_regions = 0;
    let mut pass = 0;
    let (mut anchors_s, mut triangulation_s) = (0.0, 0.0);
    let mut base_reference: Option<ValidationReference> = None;
    let mut t_pass = t_start;
    let (failed, anchor_set, regions, tris, refs, flatness, mut counts) = loop {
        let mut round = 0;
        let loops = loop {
            surf.set_patches(&work_labels);
            if surf.absorb_flat_patches(&mut work_labels) {
                surf.set_patches(&work_labels);
            }
            let loops = anchors::boundary_loops(&surf)?;
            let closed: Vec<usize> = (0..surf.num_patches())
                .filter(|&p| loops.patch_off[p] == loops.patch_off[p + 1])
                .collect();
            let Some(&first) = closed.first() else {
                break loops;
            };
            if round >= MAX_CLOSED_SPLITS {
                return Err(MeshingError::ClosedRegion {
                    proxy: parent[surf.patch_label[first] as usize] as usize,
                    faces: surf.faces_of(first).len(),
                });
            }
            for p in closed {
                let label = surf.patch_label[p] as usize;
                let parts = split::split_region(
                    &surf,
                    surf.faces_of(p),
                    planes[label].normal,
                    &mut scratch,
                );
                if parts.len() < 2 {
                    continue;
                }
                split_regions += 1;
                for part in &parts {
                    let l = planes.len() as u32;
                    planes.push(split::fit(&surf, part, planes[label].normal));
                    parent.push(parent[label]);
                    for &f in part {
                        work_labels[f as usize] = l;
                    }
                }
            }
            round += 1;
        };

        // anchors, chords, discrete triangulation, local refinement
        // the validator's reference (the cut surface's loops, components and volume: not
        // the patches) is computed beside the first pass's anchors
        let mut mesher = if base_reference.is_some() {
            refine::Mesher::new(mesh, input, &surf, &loops, &planes, options, diagonal)
        } else {
            let (m, r) = rayon::join(
                || refine::Mesher::new(mesh, input, &surf, &loops, &planes, options, diagonal),
                || surface_reference(&surf),
            );
            base_reference = Some(r);
            m
        };
        anchors_s += t_pass.elapsed().as_secs_f64();
        let t_tri = Instant::now();
        let failed = mesher.run();
        triangulation_s += t_tri.elapsed().as_secs_f64();
        t_pass = Instant::now();
        if failed.is_empty() || pass >= MAX_MERGE_PASSES {
            mesher.counts.placed_vertices = mesher.place_vertices(options.placement);
            let refine::Mesher {
                anchors,
                regions,
                tris,
                refs,
                flatness,
                counts,
                ..
            } = mesher;
            break (failed, anchors, regions, tris, refs, flatness, counts);
        }
        // regions that cannot be meshed at all (a chord polygon with three collinear anchors
        // and nothing else) join a neighbouring region, and the meshing starts over
        drop(mesher);
        for &p in &failed {
            if let Some(l) = surf.label_across(p, &work_labels) {
                for &f in surf.faces_of(p) {
                    work_labels[f as usize] = l;
                }
                merged_regions += 1;
            }
        }
        pass += 1;
    };
    counts.failed_regions = failed.len();
    counts.split_regions = split_regions;
    counts.merged_regions = merged_regions;

    // flips and polygons; under the deviation criterion neither may move the surface by more
    // than a fraction of the tolerance the refinement reached; polygons, under the balanced
    // one, by more than that fraction of the partition's flatness (nor, with a deviation
    // target, of the target): a viewer's triangulation of a polygon is then as close as ours.
    // The flips are part of ours and stay unbounded under the balanced criterion: bounded by
    // that fraction they lowered the Hausdorff distance by 2-3 % but left triangles of a
    // sphere and a torus facing against the surface that the free flips remove
    let t_poly = Instant::now();
    let max_gap = match options.chord {
        ChordCriterion::Deviation { threshold } => POST_GAP * threshold * diagonal,
        _ => f64::INFINITY,
    };
    let polygon_gap = flatness
        .map_or(max_gap, |e| POST_GAP * e)
        .min(options.post_gap.map_or(f64::INFINITY, |g| g * diagonal));
    let mut all: Vec<[u32; 3]> = Vec::new();
    let mut all_refs: Vec<Vec3> = Vec::new();
    let mut tri_patch: Vec<u32> = Vec::new();
    for (p, (t, r)) in tris.iter().zip(&refs).enumerate() {
        all.extend_from_slice(t);
        all_refs.extend_from_slice(r);
        tri_patch.extend(std::iter::repeat_n(p as u32, t.len()));
    }
    let mut chord_keys: FastSet<u64> = regions
        .iter()
        .flat_map(|r| r.chord_keys.iter().copied())
        .collect();
    counts.flat_flips = flips::flip_flat(
        &mut all,
        &mut tri_patch,
        &mut all_refs,
        &anchor_set.pos,
        &mut chord_keys,
    );
    if options.flip_edges {
        counts.flips = flips::flip_pass(
            &mut all,
            &tri_patch,
            &mut all_refs,
            &anchor_set.pos,
            &chord_keys,
            max_gap,
        );
    }
    let polys = match options.output {
        OutputKind::Polygons => polygons::merge(
            &all,
            &tri_patch,
            &all_refs,
            &anchor_set.pos,
            &chord_keys,
            options.polygon_angle_degrees.to_radians(),
            polygon_gap,
        ),
        OutputKind::Triangles => polygons::Polygons {
            faces: all.iter().map(|t| t.to_vec()).collect(),
            patch: tri_patch.clone(),
            reference: all_refs.clone(),
        },
    };
    let polygons_s = t_poly.elapsed().as_secs_f64();

    // compact the anchors into output vertices
    let mut out_id = vec![NONE; anchor_set.pos.len()];
    let mut positions = Vec::new();
    let mut max_shift: f64 = 0.0;
    for t in &all {
        for &a in t {
            if out_id[a as usize] == NONE {
                out_id[a as usize] = positions.len() as u32;
                positions.push(anchor_set.pos[a as usize]);
                max_shift = max_shift.max(anchor_set.shift[a as usize]);
            }
        }
    }
    let proxy_of_patch = |p: u32| parent[surf.patch_label[p as usize] as usize];
    let out_labels: Vec<u32> = work_labels.iter().map(|&l| parent[l as usize]).collect();
    let relabelled_faces = out_labels
        .iter()
        .zip(labels)
        .filter(|(a, b)| a != b)
        .count();
    let triangles: Vec<[u32; 3]> = all.iter().map(|t| t.map(|a| out_id[a as usize])).collect();
    let triangle_proxy: Vec<u32> = tri_patch.iter().map(|&p| proxy_of_patch(p)).collect();
    let mut indices = Vec::new();
    let mut offsets = vec![0u32];
    for f in &polys.faces {
        indices.extend(f.iter().map(|&a| out_id[a as usize]));
        offsets.push(indices.len() as u32);
    }
    let face_normals: Vec<Vec3> = polys
        .reference
        .iter()
        .map(|&r| geometry::normalize(r).unwrap_or([0.0; 3]))
        .collect();
    let out_mesh = PolyMesh {
        positions,
        indices,
        offsets,
        face_proxy: Some(polys.patch.iter().map(|&p| proxy_of_patch(p)).collect()),
    };

    // validation against the cut input
    let t_val = Instant::now();
    let reference = ValidationReference {
        proxy_normals: Some(proxies.iter().map(|p| p.normal).collect()),
        face_normals: Some(face_normals.clone()),
        ..base_reference.unwrap_or_else(|| surface_reference(&surf))
    };
    let validation = validate(&out_mesh, &reference);
    counts.faces_against_proxy = validate::count_against(&out_mesh, proxies);
    let validation_s = t_val.elapsed().as_secs_f64();

    Ok(Meshing {
        anchors: out_mesh.positions.len(),
        mesh: out_mesh,
        triangles,
        triangle_proxy,
        labels: out_labels,
        relabelled_faces,
        face_normals,
        max_anchor_displacement: max_shift,
        max_anchor_displacement_relative: if diagonal > 0.0 {
            max_shift / diagonal
        } else {
            0.0
        },
        flatness_relative: flatness.map(|e| if diagonal > 0.0 { e / diagonal } else { 0.0 }),
        validation,
        refinement: counts,
        timings: MeshingTimings {
            anchors_s,
            triangulation_s,
            polygons_s,
            validation_s,
            total_s: t_start.elapsed().as_secs_f64(),
        },
    })
}

/// Boundary loops, components and signed volume of the cut surface: what the output must
/// preserve.
fn surface_reference(surf: &Surface) -> ValidationReference {
    let nf = surf.patch.len();
    // components across clean edges
    let mut comp = vec![NONE; nf];
    let mut stack = Vec::new();
    let mut components = 0;
    for f in 0..nf {
        if !surf.face_ok[f] || comp[f] != NONE {
            continue;
        }
        comp[f] = components;
        stack.push(f as u32);
        while let Some(g) = stack.pop() {
            for i in 0..3 {
                let o = surf.opp[3 * g as usize + i];
                if o != NONE && comp[(o / 3) as usize] == NONE {
                    comp[(o / 3) as usize] = components;
                    stack.push(o / 3);
                }
            }
        }
        components += 1;
    }
    // border loops: every border vertex of the cut surface has one border edge in and one out
    let mut border_next = vec![NONE; surf.num_vertices()];
    let mut volume = 0.0;
    for f in 0..nf {
        if !surf.face_ok[f] {
            continue;
        }
        let p = [0, 1, 2].map(|i| surf.pos[surf.cv[3 * f + i] as usize]);
        volume += geometry::dot(p[0], geometry::cross(p[1], p[2])) / 6.0;
        for i in 0..3 {
            let h = (3 * f + i) as u32;
            if surf.opp[h as usize] == NONE {
                border_next[surf.from(h) as usize] = surf.to(h);
            }
        }
    }
    // a loop of two edges is a slit (a cut edge whose ends were not cut); the output closes it
    let mut seen = vec![false; border_next.len()];
    let mut border_loops = 0;
    for v in 0..border_next.len() {
        if border_next[v] == NONE || seen[v] {
            continue;
        }
        let mut w = v as u32;
        let mut len = 0;
        while w != NONE && !seen[w as usize] {
            seen[w as usize] = true;
            w = border_next[w as usize];
            len += 1;
        }
        if len >= 3 {
            border_loops += 1;
        }
    }
    ValidationReference {
        proxy_normals: None,
        face_normals: None,
        boundary_loops: Some(border_loops),
        components: Some(components as usize),
        signed_volume: if border_loops == 0 {
            Some(volume)
        } else {
            None
        },
    }
}

fn check_arguments(
    mesh: &TriMesh,
    labels: &[u32],
    proxies: &[Proxy],
    options: &MeshingOptions,
) -> Result<(), MeshingError> {
    let nf = mesh.num_faces();
    if labels.len() != nf {
        return Err(MeshingError::LabelsLength {
            expected: nf,
            got: labels.len(),
        });
    }
    let mut used = vec![false; proxies.len()];
    for (face, &label) in labels.iter().enumerate() {
        match used.get_mut(label as usize) {
            Some(u) => *u = true,
            None => {
                return Err(MeshingError::LabelOutOfRange {
                    face,
                    label,
                    proxies: proxies.len(),
                })
            }
        }
    }
    for (proxy, p) in proxies.iter().enumerate() {
        if !used[proxy] {
            continue;
        }
        if !p.center.iter().chain(&p.normal).all(|c| c.is_finite()) {
            return Err(MeshingError::InvalidProxy {
                proxy,
                reason: "non-finite center or normal",
            });
        }
        if (geometry::norm(p.normal) - 1.0).abs() > 1e-6 {
            return Err(MeshingError::InvalidProxy {
                proxy,
                reason: "normal is not a unit vector",
            });
        }
    }
    options.validate()?;
    Ok(())
}

/// Undirected key of the edge `(a, b)`.
#[inline]
pub(crate) fn edge_key(a: u32, b: u32) -> u64 {
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    (u64::from(lo) << 32) | u64::from(hi)
}

/// Multiply–rotate hasher for integer keys (the FxHash scheme): the hash maps of the meshing
/// stages hold only vertex ids and edge keys, which need no DoS resistance and are hashed
/// millions of times.
#[derive(Debug, Default, Clone, Copy)]
pub(crate) struct FastHasher(u64);

impl Hasher for FastHasher {
    #[inline]
    fn finish(&self) -> u64 {
        self.0
    }
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    #[inline]
    fn write_u32(&mut self, i: u32) {
        self.write_u64(u64::from(i));
    }
    #[inline]
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    #[inline]
    fn write_usize(&mut self, i: usize) {
        self.write_u64(i as u64);
    }
}

/// Hash map with [`FastHasher`].
pub(crate) type FastMap<K, V> = HashMap<K, V, BuildHasherDefault<FastHasher>>;
/// Hash set with [`FastHasher`].
pub(crate) type FastSet<K> = HashSet<K, BuildHasherDefault<FastHasher>>;
