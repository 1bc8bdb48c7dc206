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
//! Guarantees, checked by [`validate`] on every output and reported in
//! [`Meshing::validation`]: for a closed, manifold, consistently oriented input the output is
//! closed, manifold and oriented like the input; it never has duplicate faces, zero-area faces
//! or faces flipped against their proxy normal; every face carries its proxy id; open inputs
//! keep their boundary loops and several components stay several components. Where a region
//! cannot be repaired (see [`RepairCounts::failed_regions`]) the report says what is wrong
//! instead of hiding it.
//!
//! Limitations: a patch without any boundary (a whole closed component in one region) has no
//! polygon to triangulate and is rejected with [`MeshingError::ClosedRegion`]; give such a
//! component at least two proxies.

pub mod anchors;
mod cdt;
mod check;
pub mod chords;
pub mod flips;
mod planar;
pub mod polygons;
pub mod repair;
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
    /// Regions that could not be repaired (the validator reports their defects).
    pub failed_regions: usize,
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

/// Builds the concise mesh of a partition (paper §4).
///
/// * `mesh` — the input surface (any: open, non-manifold, several components, degenerate
///   faces are cut or ignored, see the module documentation);
/// * `labels` — `#F` proxy ids in input face order, each `< proxies.len()` (e.g.
///   [`crate::Partition::labels`]);
/// * `proxies` — the proxies (e.g. [`crate::Partition::proxies`]); only `center` and `normal`
///   are used.
///
/// Returns the mesh with its validation report, or an error for invalid arguments or a region
/// without boundary. Cost: O(F log F); see the stage modules.
pub fn extract_mesh(
    mesh: &TriMesh,
    labels: &[u32],
    proxies: &[Proxy],
    options: &MeshingOptions,
) -> Result<Meshing, MeshingError> {
    let t_start = Instant::now();
    check_arguments(mesh, labels, proxies, options)?;
    let diagonal = mesh.diagonal();
    let mut repairs = RepairCounts::default();

    // cut surface and patches
    let surf = Surface::new(mesh, labels);
    if surf.num_patches() == 0 {
        return Err(MeshingError::NoUsableFace);
    }

    // boundary loops and anchors
    let loops = anchors::boundary_loops(&surf)?;
    for p in 0..surf.num_patches() {
        if loops.patch_off[p] == loops.patch_off[p + 1] {
            return Err(MeshingError::ClosedRegion {
                proxy: surf.patch_label[p] as usize,
                faces: surf.faces_of(p).len(),
            });
        }
    }
    let mut is_anchor = anchors::junctions(&surf, &loops);
    repairs.loop_anchors = anchors::ensure_loop_anchors(&surf, &loops, &mut is_anchor);

    // chords
    let (arcs, by_chord, by_fixup) =
        chords::subdivide(&surf, &loops, &mut is_anchor, proxies, options.chord, diagonal);
    repairs.chord_anchors = by_chord;
    repairs.fixup_anchors = by_fixup;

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
        let (u, v) = arcs.ends(&surf, &loops, a);
        let l = geometry::distance(surf.pos[u as usize], surf.pos[v as usize]);
        for w in [u, v] {
            let s = &mut shortest[anchor_id[w as usize] as usize];
            *s = s.min(l);
        }
    }
    let (apos, shift) = anchors::place(&surf, &anchor_cv, &shortest, proxies);
    let mut anchor_set = repair::AnchorSet {
        cv: anchor_cv,
        pos: apos,
        shift,
        id: anchor_id,
    };

    // regions: chord loops, Euler characteristic, proxy normal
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
                    .map(|a| anchor_set.id[arcs.vertex(&surf, &loops, a, 0) as usize])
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
                normal: proxies[label as usize].normal,
                label,
            }
        })
        .collect();
    let t_anchors = t_start.elapsed().as_secs_f64();

    // discrete CDT: boundary colouring, interior flood, extraction
    let t_tri = Instant::now();
    let mut coloring = cdt::Coloring::boundary(&surf, &loops, &arcs, &anchor_set.id);
    coloring.flood_all(&surf);
    let mut tris: Vec<Vec<[u32; 3]>> = (0..surf.num_patches())
        .into_par_iter()
        .map(|p| {
            let mut out = Vec::new();
            coloring.extract(&surf, surf.faces_of(p), &mut out);
            out
        })
        .collect();

    // checks and repairs
    repair::repair(
        &surf,
        &regions,
        &mut tris,
        &mut coloring,
        &mut anchor_set,
        proxies,
        &mut repairs,
    );
    let triangulation_s = t_tri.elapsed().as_secs_f64();

    // flips and polygons
    let t_poly = Instant::now();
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
        repairs.flips = flips::flip_pass(&mut all, &tri_patch, &normals, &anchor_set.pos, &chord_keys);
    }
    let polys = match options.output {
        OutputKind::Polygons => Some(polygons::merge(
            &all,
            &tri_patch,
            &normals,
            &anchor_set.pos,
            &chord_keys,
            options.polygon_angle_degrees.to_radians(),
        )),
        OutputKind::Triangles => None,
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
    let triangles: Vec<[u32; 3]> = all.iter().map(|t| t.map(|a| out_id[a as usize])).collect();
    let triangle_proxy: Vec<u32> = tri_patch.iter().map(|&p| surf.patch_label[p as usize]).collect();
    let out_mesh = match polys {
        Some(polys) => {
            let mut indices = Vec::new();
            let mut offsets = vec![0u32];
            for f in &polys.faces {
                indices.extend(f.iter().map(|&a| out_id[a as usize]));
                offsets.push(indices.len() as u32);
            }
            PolyMesh {
                positions: positions.clone(),
                indices,
                offsets,
                face_proxy: Some(polys.patch.iter().map(|&p| surf.patch_label[p as usize]).collect()),
            }
        }
        None => PolyMesh::from_triangles(positions.clone(), &triangles, Some(triangle_proxy.clone())),
    };

    // validation against the cut input
    let t_val = Instant::now();
    let reference = ValidationReference {
        proxy_normals: Some(proxies.iter().map(|p| p.normal).collect()),
        ..surface_reference(&surf, &loops)
    };
    let validation = validate(&out_mesh, &reference);
    let validation_s = t_val.elapsed().as_secs_f64();

    Ok(Meshing {
        anchors: positions.len(),
        mesh: out_mesh,
        triangles,
        triangle_proxy,
        max_anchor_displacement: max_shift,
        max_anchor_displacement_relative: if diagonal > 0.0 { max_shift / diagonal } else { 0.0 },
        validation,
        repairs,
        timings: MeshingTimings {
            anchors_s: t_anchors,
            triangulation_s,
            polygons_s,
            validation_s,
            total_s: t_start.elapsed().as_secs_f64(),
        },
    })
}

/// Boundary loops, components and signed volume of the cut surface: what the output must
/// preserve.
fn surface_reference(surf: &Surface, loops: &anchors::Loops) -> ValidationReference {
    let _ = loops;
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
    let mut seen = vec![false; border_next.len()];
    let mut border_loops = 0;
    for v in 0..border_next.len() {
        if border_next[v] == NONE || seen[v] {
            continue;
        }
        border_loops += 1;
        let mut w = v as u32;
        while w != NONE && !seen[w as usize] {
            seen[w as usize] = true;
            w = border_next[w as usize];
        }
    }
    ValidationReference {
        proxy_normals: None,
        boundary_loops: Some(border_loops),
        components: Some(components as usize),
        signed_volume: if border_loops == 0 { Some(volume) } else { None },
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
