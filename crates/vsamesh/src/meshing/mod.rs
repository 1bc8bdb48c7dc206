//! Meshing (paper §4): turn a partition and its proxies into a concise, valid polygon mesh —
//! anchors, chords, a discrete constrained Delaunay triangulation, edge flips, polygons.
//!
//! [`extract_mesh`] runs the stages in order:
//! * [`surface`](self) — cut the input into an oriented manifold with boundary and group faces
//!   into connected patches of equal label (so messy inputs mesh like clean ones);
//! * [`anchors`] — region boundary loops, junction anchors, at least three anchors per loop,
//!   anchor positions (projection onto the incident proxies, with a safeguard);
//! * [`chords`] — recursive chord subdivision of the boundary arcs (paper criterion or plain
//!   distance), and a fix-up so that no two chords join the same anchors;
//! * [`cdt`] — discrete constrained Delaunay triangulation by multi-source flooding;
//! * [`repair`] — per-region checks and repairs (planar ear clipping, interior anchors) where
//!   the discrete construction fails;
//! * [`flips`] — compactness-improving edge flips inside regions;
//! * [`polygons`] — quads, then larger convex polygons within an angle bound;
//! * [`validate`] — the validator (public), run on every result.
//!
//! Around the paper's construction, an outer loop of *attempts* (at most [`MAX_ATTEMPTS`])
//! handles the regions that no triangulation over their anchors can serve:
//! 1. before flooding, every region's chord polygon is projected onto its plane; where chords
//!    cross, the crossing arcs get anchors at their farthest vertices and the region's boundary
//!    is pinned at the input positions (so refinement converges to the full-resolution
//!    boundary) — as long as that full boundary itself projects cleanly;
//! 2. a region that folds over its plane (an L² region wrapping both flanks of a gear tooth, an
//!    L²,¹ region curling round a finger, a whole closed component under one proxy) cannot be
//!    triangulated facing its proxy at all; it is split into parts by a small L²,¹ clustering
//!    of its normals, each part meshed against its own mean-normal plane, all keeping the
//!    input proxy id ([`RepairCounts::split_regions`]);
//! 3. after flooding and the per-region repairs ([`repair`]), regions that still fail are
//!    refined or split as above, and from attempt [`EXPLODE_AFTER`] on (or at once when tiny)
//!    meshed face by face at their input positions — exact, hence always valid unless the input
//!    faces themselves are degenerate.
//!
//! Guarantees, checked by [`validate`] on every output and reported in
//! [`Meshing::validation`]: for a closed, manifold, consistently oriented input the output is
//! closed, manifold and oriented like the input; it has no duplicate faces, no zero-area faces
//! and no flipped faces — a face's normal never points against its reference normal, which is
//! its proxy's normal, or for the parts of a split region the part's mean normal
//! ([`Meshing::face_normals`]; [`RepairCounts::faces_against_proxy`] counts the faces of split
//! regions that face away from the input proxy, which no closed output covering a folded region
//! can avoid); every face carries its input proxy id; open inputs keep their boundary loops (a
//! two-edge slit left by a cut non-manifold edge is closed instead) and several components stay
//! several components. Where a region still cannot be meshed after the last attempt
//! ([`RepairCounts::failed_regions`]), the report says what is wrong instead of hiding it.
//!
//! Cost: about 1 µs per input face per attempt on one core; most partitions need one to three
//! attempts, the fix-ups before flooding are cheaper than a full attempt.

pub mod anchors;
mod cdt;
mod check;
pub mod chords;
pub mod flips;
mod planar;
pub mod polygons;
pub mod repair;
mod split;
mod surface;
pub mod validate;

pub use validate::{validate, ValidationReference, ValidationReport};

use crate::geometry::{self, Vec3};
use crate::mesh::{PolyMesh, TriMesh};
use crate::proxy::Proxy;
use rayon::prelude::*;
use std::collections::{HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};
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
    /// Split while `d / diagonal` exceeds `threshold` (`diagonal`: the input's bounding-box
    /// diagonal), whatever the angle between the proxies. Range ≥ 0; e.g. 0.005.
    Distance {
        /// Threshold, ≥ 0, relative to the bounding-box diagonal.
        threshold: f64,
    },
}

impl ChordCriterion {
    /// The threshold, whichever the criterion.
    pub fn threshold(self) -> f64 {
        match self {
            ChordCriterion::Paper { threshold } | ChordCriterion::Distance { threshold } => {
                threshold
            }
        }
    }
}

impl Default for ChordCriterion {
    fn default() -> Self {
        ChordCriterion::Paper {
            threshold: DEFAULT_CHORD_THRESHOLD,
        }
    }
}

/// Default threshold of [`ChordCriterion::Paper`].
pub const DEFAULT_CHORD_THRESHOLD: f64 = 0.2;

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
pub struct MeshingOptions {
    /// Chord subdivision. Default: [`ChordCriterion::Paper`] with threshold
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
}

impl Default for MeshingOptions {
    fn default() -> Self {
        Self {
            chord: ChordCriterion::default(),
            output: OutputKind::Polygons,
            polygon_angle_degrees: 20.0,
            flip_edges: true,
        }
    }
}

/// How often each fallback was needed.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RepairCounts {
    /// Anchors added so that every loop has at least three.
    pub loop_anchors: usize,
    /// Anchors added by chord subdivision.
    pub chord_anchors: usize,
    /// Anchors added so that no two chords join the same pair of anchors.
    pub fixup_anchors: usize,
    /// Regions whose discrete triangulation was rejected, by reason: no triangle.
    pub empty: usize,
    /// … a zero-area triangle.
    pub degenerate: usize,
    /// … a triangle facing away from its proxy.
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
    /// Regions re-triangulated in their proxy plane.
    pub planar: usize,
    /// Regions re-triangulated with interior anchors.
    pub steiner_regions: usize,
    /// Interior anchors added.
    pub steiner_anchors: usize,
    /// Regions that could not be repaired in the final attempt (the validator reports their
    /// defects).
    pub failed_regions: usize,
    /// Attempts after the first (see [`MAX_ATTEMPTS`]).
    pub restarts: usize,
    /// Regions split in two for meshing because their plane cannot carry them
    /// ([`split`](self)).
    pub split_regions: usize,
    /// Chord refinements of regions whose chords crossed in their plane.
    pub refined_regions: usize,
    /// Regions meshed face by face as the last resort (tiny regions, or late attempts).
    pub exploded_regions: usize,
    /// Output faces whose normal points against their input proxy's normal: non-zero only for
    /// split regions, whose parts are checked against their own normals.
    pub faces_against_proxy: usize,
    /// Edge flips made.
    pub flips: usize,
}

impl RepairCounts {
    fn count_defect(&mut self, d: check::Defect) {
        use check::Defect::*;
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

/// Wall-clock seconds of each stage.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshingTimings {
    /// Cut surface, loops, anchors, chords, placement.
    pub anchors_s: f64,
    /// Flooding, extraction, checks and repairs.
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
pub struct Meshing {
    /// The output: polygons or triangles (per [`MeshingOptions::output`]), with `face_proxy`.
    pub mesh: PolyMesh,
    /// The triangulation before polygon merging: `#T` triangles over `mesh.positions`.
    pub triangles: Vec<[u32; 3]>,
    /// `#T` proxy ids of `triangles`.
    pub triangle_proxy: Vec<u32>,
    /// Reference orientation of each face of `mesh`: its proxy's normal, or for the parts of a
    /// region split for meshing, the part's mean normal. The validator checks flips against it.
    pub face_normals: Vec<Vec3>,
    /// Number of anchors (= output vertices).
    pub anchors: usize,
    /// Largest distance between an anchor and its input vertex (input units).
    pub max_anchor_displacement: f64,
    /// `max_anchor_displacement` divided by the input's bounding-box diagonal.
    pub max_anchor_displacement_relative: f64,
    /// The validator's verdict on `mesh`.
    pub validation: ValidationReport,
    /// Fallbacks used.
    pub repairs: RepairCounts,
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
    /// No face is usable (every face repeats a vertex).
    #[error("the mesh has no usable face (every face repeats a vertex)")]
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

/// Most meshing attempts: each later attempt refines the chords of, or splits, the regions
/// the previous one could not triangulate.
pub const MAX_ATTEMPTS: usize = 16;

/// From this attempt on, regions that still fail are meshed face by face.
pub const EXPLODE_AFTER: usize = 6;

/// Failing regions with at most this many faces are meshed face by face at once.
pub const EXPLODE_BELOW: usize = 12;

/// Most rounds of chord refinement before triangulating, per attempt.
pub const MAX_PREP_ROUNDS: usize = 8;

/// Most chord refinements of one region before it is split instead.
pub const MAX_REFINEMENTS: u8 = 5;

/// The working partition: the input's, refined where meshing needs it.
struct Work {
    /// `#F` working labels.
    labels: Vec<u32>,
    /// Plane of each working label.
    planes: Vec<split::Plane>,
    /// Input proxy of each working label.
    parent: Vec<u32>,
    /// Chord refinements made per working label.
    refined: Vec<u8>,
    /// Labels from this one on were made by the explosion under way.
    first_exploded: usize,
    /// Scratch for [`split::split_region`]: `#F` entries, all [`NONE`] between uses.
    scratch: Vec<u32>,
}

impl Work {
    /// Gives the faces `faces` a new working label with its own plane.
    fn relabel(&mut self, surf: &Surface, faces: &[u32], parent: u32) {
        let l = self.planes.len() as u32;
        let fallback = self.planes[parent as usize].normal;
        self.planes.push(split::fit(surf, faces, fallback));
        self.parent.push(parent);
        self.refined.push(0);
        for &f in faces {
            self.labels[f as usize] = l;
        }
    }

    /// Gives every face of patch `p` its own working label (the last resort: a single face is
    /// its own exact triangulation); a zero-area face, which cannot stand alone, joins a
    /// neighbouring face's label. False if it has a single face.
    fn explode(&mut self, surf: &Surface, p: usize) -> bool {
        let faces = surf.faces_of(p);
        if faces.len() < 2 {
            return false;
        }
        let parent = self.parent[surf.patch_label[p] as usize];
        self.first_exploded = self.planes.len();
        let degenerate = |f: u32| {
            let c = [0, 1, 2].map(|i| surf.pos[surf.cv[3 * f as usize + i] as usize]);
            validate::face_state(&c, None) == validate::FaceState::Degenerate
        };
        let mut pending = Vec::new();
        for &f in faces {
            if degenerate(f) {
                pending.push(f);
            } else {
                self.relabel(surf, &[f], parent);
            }
        }
        // zero-area faces join an already relabelled neighbour of the same patch
        while !pending.is_empty() {
            let before = pending.len();
            pending.retain(|&f| {
                let joined = (0..3).find_map(|i| {
                    let o = surf.opp[3 * f as usize + i];
                    let g = (o != NONE).then_some(o / 3)?;
                    let l = self.labels[g as usize] as usize;
                    (surf.patch[g as usize] == p as u32 && l >= self.first_exploded).then_some(l)
                });
                match joined {
                    Some(l) => {
                        self.labels[f as usize] = l as u32;
                        false
                    }
                    None => true,
                }
            });
            if pending.len() == before {
                let f = pending.remove(0);
                self.relabel(surf, &[f], parent);
            }
        }
        true
    }

    /// Splits patch `p` of `surf` into parts ([`split::split_region`]); false if it has a
    /// single face.
    fn split(&mut self, surf: &Surface, p: usize) -> bool {
        let label = surf.patch_label[p];
        let parent = self.parent[label as usize];
        let parts = split::split_region(
            surf,
            surf.faces_of(p),
            self.planes[label as usize].normal,
            &mut self.scratch,
        );
        if parts.len() < 2 {
            return false;
        }
        for part in &parts {
            self.relabel(surf, part, parent);
        }
        true
    }
}

/// Anchors and chords of the current patches, before triangulation.
struct Prepared {
    /// Patch → loops offsets (a copy of the loops' CSR).
    patch_loops: Vec<u32>,
    arcs: chords::Arcs,
    anchors: repair::AnchorSet,
    regions: Vec<repair::Region>,
    counts: RepairCounts,
}

impl Prepared {
    /// First loop of patch `p`.
    fn loops_patch_off(&self, p: usize) -> usize {
        self.patch_loops[p] as usize
    }
}

/// What [`fix_region`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fix {
    /// Anchors forced on some of its arcs (and its boundary pinned).
    Refined,
    /// Its boundary (or, for a single face, its corners) pinned at the input positions.
    Pinned,
    /// Split into parts with their own planes.
    Split,
    /// One working label per face.
    Exploded,
    /// Nothing left to try.
    Nothing,
}

/// How many fixes of each kind were made.
#[derive(Debug, Clone, Copy, Default)]
struct FixCounts {
    refined: usize,
    pinned: usize,
    split: usize,
    exploded: usize,
}

impl FixCounts {
    fn count(&mut self, f: Fix) {
        match f {
            Fix::Refined => self.refined += 1,
            Fix::Pinned => self.pinned += 1,
            Fix::Split => self.split += 1,
            Fix::Exploded => self.exploded += 1,
            Fix::Nothing => {}
        }
    }
}

/// Chooses and applies the fix for a patch that cannot be triangulated: a single face is pinned
/// at its input corners; tiny patches and every patch of a late attempt are exploded into
/// faces; a patch whose full-resolution boundary projects cleanly gets anchors on the arcs
/// `hint` (all its arcs if empty) and a pinned boundary, up to [`MAX_REFINEMENTS`] times;
/// anything else is split ([`split::split_region`]).
#[allow(clippy::too_many_arguments)]
fn fix_region(
    surf: &Surface,
    loops: &anchors::Loops,
    arcs: &chords::Arcs,
    p: usize,
    hint: &[usize],
    late: bool,
    work: &mut Work,
    forced: &mut [bool],
    pinned: &mut [bool],
) -> Fix {
    let faces = surf.faces_of(p);
    let label = surf.patch_label[p] as usize;
    let unpinned = |pinned: &[bool]| {
        faces
            .iter()
            .any(|&f| (0..3).any(|i| !pinned[surf.cv[3 * f as usize + i] as usize]))
    };
    if faces.len() == 1 {
        if unpinned(pinned) {
            pin_patch(surf, p, pinned);
            return Fix::Pinned;
        }
        return Fix::Nothing;
    }
    if late || faces.len() <= EXPLODE_BELOW {
        work.explode(surf, p);
        pin_patch(surf, p, pinned);
        return Fix::Exploded;
    }
    if work.refined[label] < MAX_REFINEMENTS
        && full_boundary_clean(surf, loops, p, work.planes[label].normal)
    {
        let (l0, l1) = (loops.patch_off[p] as usize, loops.patch_off[p + 1] as usize);
        let all: Vec<usize> = (arcs.loop_off[l0] as usize..arcs.loop_off[l1] as usize).collect();
        let targets = if hint.is_empty() { &all[..] } else { hint };
        let mut refined = false;
        for &arc in targets {
            if let Some(v) = chords::farthest(surf, loops, arcs, arc) {
                refined |= !forced[v as usize];
                forced[v as usize] = true;
            }
        }
        work.refined[label] += 1;
        let boundary_unpinned =
            (l0..l1).any(|l| loops.of(l).iter().any(|&h| !pinned[surf.from(h) as usize]));
        pin_boundary(surf, loops, p, pinned);
        if refined {
            return Fix::Refined;
        }
        if boundary_unpinned {
            return Fix::Pinned;
        }
    }
    if work.split(surf, p) {
        Fix::Split
    } else {
        work.explode(surf, p);
        pin_patch(surf, p, pinned);
        Fix::Exploded
    }
}

/// Whether the full-resolution boundary of patch `p` projects cleanly onto the plane of
/// `normal` (then refining its chords converges to a clean polygon).
fn full_boundary_clean(surf: &Surface, loops: &anchors::Loops, p: usize, normal: Vec3) -> bool {
    let (l0, l1) = (loops.patch_off[p] as usize, loops.patch_off[p + 1] as usize);
    let full: Vec<Vec<u32>> = (l0..l1)
        .map(|l| loops.of(l).iter().map(|&h| surf.from(h)).collect())
        .collect();
    let refs: Vec<&[u32]> = full.iter().map(|l| l.as_slice()).collect();
    planar::projects_cleanly(&refs, &surf.pos, normal)
}

/// Pins every vertex of patch `p` at its input position.
fn pin_patch(surf: &Surface, p: usize, pinned: &mut [bool]) {
    for &f in surf.faces_of(p) {
        for i in 0..3 {
            pinned[surf.cv[3 * f as usize + i] as usize] = true;
        }
    }
}

/// Pins every boundary vertex of patch `p` at its input position.
fn pin_boundary(surf: &Surface, loops: &anchors::Loops, p: usize, pinned: &mut [bool]) {
    for l in loops.patch_off[p] as usize..loops.patch_off[p + 1] as usize {
        for &h in loops.of(l) {
            pinned[surf.from(h) as usize] = true;
        }
    }
}

/// One triangulation attempt over the current patches.
struct Attempt {
    loops: anchors::Loops,
    arcs: chords::Arcs,
    anchors: repair::AnchorSet,
    regions: Vec<repair::Region>,
    tris: Vec<Vec<[u32; 3]>>,
    failed: Vec<usize>,
    counts: RepairCounts,
}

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
/// O(F log F) per attempt (see [`MAX_ATTEMPTS`]); see the stage modules.
pub fn extract_mesh(
    mesh: &TriMesh,
    labels: &[u32],
    proxies: &[Proxy],
    options: &MeshingOptions,
) -> Result<Meshing, MeshingError> {
    let t_start = Instant::now();
    check_arguments(mesh, labels, proxies, options)?;
    let diagonal = mesh.diagonal();

    // cut surface
    let mut surf = Surface::cut(mesh);
    if !surf.face_ok.iter().any(|&ok| ok) {
        return Err(MeshingError::NoUsableFace);
    }
    let mut work = Work {
        labels: labels.to_vec(),
        planes: proxies
            .iter()
            .map(|p| split::Plane {
                center: p.center,
                normal: p.normal,
            })
            .collect(),
        parent: (0..proxies.len() as u32).collect(),
        refined: vec![0; proxies.len()],
        first_exploded: 0,
        scratch: vec![NONE; mesh.num_faces()],
    };
    let mut forced = vec![false; surf.num_vertices()];
    let mut pinned = vec![false; surf.num_vertices()];
    let mut restarts = 0;
    let mut fixes = FixCounts::default();
    let mut t_anchors = 0.0;
    let mut triangulation_s = 0.0;

    let attempt = 'attempts: loop {
        let last = restarts + 1 >= MAX_ATTEMPTS;
        let t = Instant::now();
        surf.set_patches(&work.labels);
        let loops = anchors::boundary_loops(&surf)?;
        // a patch without boundary (a whole closed component) is split before anything else
        let closed: Vec<usize> = (0..surf.num_patches())
            .filter(|&p| loops.patch_off[p] == loops.patch_off[p + 1])
            .collect();
        if !closed.is_empty() {
            if last {
                let p = closed[0];
                return Err(MeshingError::ClosedRegion {
                    proxy: work.parent[surf.patch_label[p] as usize] as usize,
                    faces: surf.faces_of(p).len(),
                });
            }
            for p in closed {
                if work.split(&surf, p) {
                    fixes.split += 1;
                }
            }
            restarts += 1;
            t_anchors += t.elapsed().as_secs_f64();
            continue;
        }

        // anchors and chords, refined until every chord polygon projects cleanly onto its
        // plane (cheap: no flooding yet)
        let mut round = 0;
        let prep = loop {
            let prep = prepare(
                &surf,
                &loops,
                &work.planes,
                &forced,
                &pinned,
                options,
                diagonal,
            );
            let bad: Vec<(usize, Vec<usize>)> = (0..surf.num_patches())
                .into_par_iter()
                .filter_map(|p| {
                    let r = &prep.regions[p];
                    let (u, v) = planar::plane_basis(r.normal);
                    let ls: Vec<&[u32]> = r.loops.iter().map(|l| l.as_slice()).collect();
                    let pts: Vec<Vec<planar::P2>> = r
                        .loops
                        .iter()
                        .map(|l| {
                            l.iter()
                                .map(|&a| {
                                    let q = prep.anchors.pos[a as usize];
                                    [geometry::dot(q, u), geometry::dot(q, v)]
                                })
                                .collect()
                        })
                        .collect();
                    match planar::clean_configuration(&ls, &pts) {
                        Ok(_) => None,
                        Err("crossing") => {
                            // chord index within the region → arc
                            let segs = planar::crossing_segments(&ls, &pts, false);
                            let (l0, mut at) = (prep.loops_patch_off(p), 0usize);
                            let mut arcs_hit = Vec::new();
                            let mut s = 0;
                            for (li, l) in r.loops.iter().enumerate() {
                                let base = prep.arcs.loop_off[l0 + li] as usize;
                                while at < segs.len() && segs[at] < s + l.len() {
                                    arcs_hit.push(base + segs[at] - s);
                                    at += 1;
                                }
                                s += l.len();
                            }
                            Some((p, arcs_hit))
                        }
                        Err(_) => Some((p, Vec::new())),
                    }
                })
                .collect();
            if bad.is_empty() || last || round >= MAX_PREP_ROUNDS {
                break prep;
            }
            let mut refined_any = false;
            let mut split_any = false;
            let late = restarts + 1 >= EXPLODE_AFTER;
            for (p, arcs_hit) in bad {
                let fix = fix_region(
                    &surf,
                    &loops,
                    &prep.arcs,
                    p,
                    &arcs_hit,
                    late,
                    &mut work,
                    &mut forced,
                    &mut pinned,
                );
                match fix {
                    Fix::Refined | Fix::Pinned => refined_any = true,
                    Fix::Split | Fix::Exploded => split_any = true,
                    Fix::Nothing => {}
                }
                fixes.count(fix);
            }
            if split_any {
                restarts += 1;
                t_anchors += t.elapsed().as_secs_f64();
                continue 'attempts;
            }
            if !refined_any {
                break prep;
            }
            round += 1;
        };
        t_anchors += t.elapsed().as_secs_f64();

        let a = triangulate(&surf, loops, prep, &work.planes, &mut triangulation_s);
        if a.failed.is_empty() || last {
            break a;
        }
        // refine the chords of regions whose full boundary projects cleanly, split the others
        let late = restarts + 1 >= EXPLODE_AFTER;
        for &p in &a.failed {
            let fix = fix_region(
                &surf,
                &a.loops,
                &a.arcs,
                p,
                &[],
                late,
                &mut work,
                &mut forced,
                &mut pinned,
            );
            fixes.count(fix);
        }
        restarts += 1;
    };

    // flips and polygons
    let t_poly = Instant::now();
    let Attempt {
        anchors: anchor_set,
        regions,
        tris,
        failed,
        mut counts,
        ..
    } = attempt;
    counts.failed_regions = failed.len();
    counts.restarts = restarts;
    counts.split_regions = fixes.split;
    counts.refined_regions = fixes.refined + fixes.pinned;
    counts.exploded_regions = fixes.exploded;
    let mut all: Vec<[u32; 3]> = Vec::new();
    let mut tri_patch: Vec<u32> = Vec::new();
    for (p, t) in tris.iter().enumerate() {
        all.extend_from_slice(t);
        tri_patch.extend(std::iter::repeat_n(p as u32, t.len()));
    }
    let chord_keys: FastSet<u64> = regions
        .iter()
        .flat_map(|r| r.chord_keys.iter().copied())
        .collect();
    let normals: Vec<Vec3> = regions.iter().map(|r| r.normal).collect();
    if options.flip_edges {
        counts.flips =
            flips::flip_pass(&mut all, &tri_patch, &normals, &anchor_set.pos, &chord_keys);
    }
    let polys = match options.output {
        OutputKind::Polygons => polygons::merge(
            &all,
            &tri_patch,
            &normals,
            &anchor_set.pos,
            &chord_keys,
            options.polygon_angle_degrees.to_radians(),
        ),
        OutputKind::Triangles => polygons::Polygons {
            faces: all.iter().map(|t| t.to_vec()).collect(),
            patch: tri_patch.clone(),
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
    let proxy_of_patch = |p: u32| work.parent[surf.patch_label[p as usize] as usize];
    let triangles: Vec<[u32; 3]> = all.iter().map(|t| t.map(|a| out_id[a as usize])).collect();
    let triangle_proxy: Vec<u32> = tri_patch.iter().map(|&p| proxy_of_patch(p)).collect();
    let mut indices = Vec::new();
    let mut offsets = vec![0u32];
    for f in &polys.faces {
        indices.extend(f.iter().map(|&a| out_id[a as usize]));
        offsets.push(indices.len() as u32);
    }
    let face_normals: Vec<Vec3> = polys.patch.iter().map(|&p| normals[p as usize]).collect();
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
        ..surface_reference(&surf)
    };
    let validation = validate(&out_mesh, &reference);
    counts.faces_against_proxy = validate::count_against(&out_mesh, proxies);
    let validation_s = t_val.elapsed().as_secs_f64();

    Ok(Meshing {
        anchors: out_mesh.positions.len(),
        mesh: out_mesh,
        triangles,
        triangle_proxy,
        face_normals,
        max_anchor_displacement: max_shift,
        max_anchor_displacement_relative: if diagonal > 0.0 {
            max_shift / diagonal
        } else {
            0.0
        },
        validation,
        repairs: counts,
        timings: MeshingTimings {
            anchors_s: t_anchors,
            triangulation_s,
            polygons_s,
            validation_s,
            total_s: t_start.elapsed().as_secs_f64(),
        },
    })
}

/// Anchors, chords and placement over the current patches.
fn prepare(
    surf: &Surface,
    loops: &anchors::Loops,
    planes: &[split::Plane],
    forced: &[bool],
    pinned: &[bool],
    options: &MeshingOptions,
    diagonal: f64,
) -> Prepared {
    let mut counts = RepairCounts::default();
    let mut is_anchor = anchors::junctions(surf, loops);
    for (a, &f) in is_anchor.iter_mut().zip(forced) {
        *a |= f;
    }
    counts.loop_anchors = anchors::ensure_loop_anchors(surf, loops, &mut is_anchor);

    // chords
    let (arcs, by_chord, by_fixup) =
        chords::subdivide(surf, loops, &mut is_anchor, planes, options.chord, diagonal);
    counts.chord_anchors = by_chord;
    counts.fixup_anchors = by_fixup;

    // anchor ids and positions
    let nv = surf.num_vertices();
    let mut anchor_id = vec![NONE; nv];
    let mut anchor_cv = Vec::new();
    for v in 0..nv {
        if is_anchor[v] {
            anchor_id[v] = anchor_cv.len() as u32;
            anchor_cv.push(v as u32);
        }
    }
    let mut shortest = vec![f64::INFINITY; anchor_cv.len()];
    for a in 0..arcs.count() {
        let (u, v) = arcs.ends(surf, loops, a);
        let l = geometry::distance(surf.pos[u as usize], surf.pos[v as usize]);
        for w in [u, v] {
            let s = &mut shortest[anchor_id[w as usize] as usize];
            *s = s.min(l);
        }
    }
    for (s, &v) in shortest.iter_mut().zip(&anchor_cv) {
        if pinned[v as usize] {
            *s = 0.0;
        }
    }
    let (apos, shift) = anchors::place(surf, &anchor_cv, &shortest, planes);
    let anchor_set = repair::AnchorSet {
        cv: anchor_cv,
        pos: apos,
        shift,
        id: anchor_id,
    };

    // regions: chord loops, Euler characteristic, plane normal
    let regions: Vec<repair::Region> = (0..surf.num_patches())
        .into_par_iter()
        .map(|p| {
            let (l0, l1) = (loops.patch_off[p] as usize, loops.patch_off[p + 1] as usize);
            let mut rl = Vec::with_capacity(l1 - l0);
            let mut chords = Vec::new();
            let mut boundary_he = 0usize;
            for l in l0..l1 {
                boundary_he += loops.of(l).len();
                let (a0, a1) = (arcs.loop_off[l] as usize, arcs.loop_off[l + 1] as usize);
                let ids: Vec<u32> = (a0..a1)
                    .map(|a| anchor_set.id[arcs.vertex(surf, loops, a, 0) as usize])
                    .collect();
                for i in 0..ids.len() {
                    chords.push((ids[i], ids[(i + 1) % ids.len()]));
                }
                rl.push(ids);
            }
            let faces = surf.faces_of(p);
            let mut verts: Vec<u32> = faces
                .iter()
                .flat_map(|&f| (0..3).map(move |i| 3 * f as usize + i))
                .map(|c| surf.cv[c])
                .collect();
            verts.sort_unstable();
            verts.dedup();
            let edges = (3 * faces.len() + boundary_he) / 2;
            let euler = verts.len() as i64 - edges as i64 + faces.len() as i64;
            let label = surf.patch_label[p];
            repair::Region {
                chord_keys: chords.iter().map(|&(a, b)| edge_key(a, b)).collect(),
                loops: rl,
                chords,
                euler,
                normal: planes[label as usize].normal,
                label,
            }
        })
        .collect();
    Prepared {
        patch_loops: loops.patch_off.clone(),
        arcs,
        anchors: anchor_set,
        regions,
        counts,
    }
}

/// The discrete triangulation and its repairs over prepared anchors and chords.
fn triangulate(
    surf: &Surface,
    loops: anchors::Loops,
    prep: Prepared,
    planes: &[split::Plane],
    t_triangulation: &mut f64,
) -> Attempt {
    let Prepared {
        arcs,
        anchors: mut anchor_set,
        regions,
        mut counts,
        ..
    } = prep;
    // discrete CDT: boundary colouring, interior flood, extraction
    let t = Instant::now();
    let mut coloring = cdt::Coloring::boundary(surf, &loops, &arcs, &anchor_set.id);
    coloring.flood_all(surf);
    let mut tris: Vec<Vec<[u32; 3]>> = (0..surf.num_patches())
        .into_par_iter()
        .map(|p| {
            let mut out = Vec::new();
            coloring.extract(surf, surf.faces_of(p), &mut out);
            out
        })
        .collect();

    // checks and repairs
    let failed = repair::repair(
        surf,
        &regions,
        &mut tris,
        &mut coloring,
        &mut anchor_set,
        planes,
        &mut counts,
    );
    *t_triangulation += t.elapsed().as_secs_f64();
    Attempt {
        loops,
        arcs,
        anchors: anchor_set,
        regions,
        tris,
        failed,
        counts,
    }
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
    let t = options.chord.threshold();
    if !(t.is_finite() && t >= 0.0) {
        return Err(MeshingError::InvalidOption {
            name: "chord threshold",
            value: t,
            expected: "a finite number >= 0",
        });
    }
    let a = options.polygon_angle_degrees;
    if !(a.is_finite() && (0.0..90.0).contains(&a)) {
        return Err(MeshingError::InvalidOption {
            name: "polygon angle",
            value: a,
            expected: "degrees in [0, 90)",
        });
    }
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
