//! Load-time repair: weld, drop degenerate and duplicate faces, cut non-manifold edges and
//! vertices, orient each component consistently — every step switchable and counted.
//!
//! The steps run in this order, each on the output of the previous one:
//! 1. **Weld** vertices with exactly equal coordinates (`-0.0 == 0.0`) onto the lowest-numbered
//!    one. No tolerance: near-duplicates are left alone, so no feature is ever collapsed.
//! 2. **Drop degenerate faces**, those repeating a vertex index once welded. Faces with three
//!    distinct indices but zero area (collinear or coincident corners) are *kept*: removing
//!    them would open holes in an otherwise closed surface, and every metric handles zero area.
//! 3. **Drop duplicate faces** (same vertex set, any order or orientation), keeping the first
//!    in input order; the dropped copy's label is that of the kept face.
//! 4. **Cut non-manifold edges and vertices**: every vertex is split into one copy per fan (the
//!    faces around it connected through manifold edges, see [`stats`](super::stats)). Copies
//!    have identical positions. Afterwards every edge has at most two faces and every vertex a
//!    single fan. Two faces of a non-manifold edge stay joined only when they are the two ends
//!    of the same fan at both endpoints (a closed surface with a fin attached keeps its edge and
//!    loses the fin); otherwise every face of the edge is separated, so the cut never joins
//!    faces that [`Topology`](super::topology::Topology) kept apart — except in that case.
//! 5. **Orient** each component (face adjacency across manifold edges) by breadth-first search:
//!    of its two consistent orientations, keep the one that flips the fewer faces (ties: the
//!    smaller flipped area, then the one keeping the component's lowest face as given), so as
//!    much of the input orientation as possible survives. Non-orientable components (Möbius
//!    bands) are reported and left exactly as given; the others are still oriented.
//!
//! Vertices no kept face uses are removed; output vertices keep the order of the input vertices
//! they copy (copies of one vertex are consecutive), output faces the order of the input faces
//! they come from. Deterministic. Cost: a few sorts and union-find passes over the `3F` corners —
//! O(F log F + V log V), O(F + V) memory, no recursion.

use super::stats::analysis::{
    is_degenerate, position_key, Adjacency, Fans, HalfEdges, Orientation,
};
use super::{MeshError, TriMesh};
use crate::geometry;
use std::fmt;
use thiserror::Error;

/// Which repair steps to run. Every step is on by default.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RepairOptions {
    /// Merge vertices with exactly equal coordinates (default `true`). Needed for STL and other
    /// "triangle soup" files, where every face has its own three vertices.
    pub weld_vertices: bool,
    /// Drop faces that repeat a vertex index after welding (default `true`). Zero-area faces with
    /// three distinct indices are always kept.
    pub drop_degenerate_faces: bool,
    /// Drop faces with the same vertex set as an earlier face, in any order or orientation
    /// (default `true`).
    pub drop_duplicate_faces: bool,
    /// Make the orientation consistent within each orientable component, flipping the minority
    /// (default `true`).
    pub orient: bool,
    /// Split every vertex into one copy per fan so that every edge has at most two faces and
    /// every vertex one fan (default `true`). With `drop_degenerate_faces` off, kept degenerate
    /// faces are attached to their vertices' first fan and are not themselves manifold.
    pub cut_nonmanifold: bool,
}

impl Default for RepairOptions {
    fn default() -> Self {
        Self {
            weld_vertices: true,
            drop_degenerate_faces: true,
            drop_duplicate_faces: true,
            orient: true,
            cut_nonmanifold: true,
        }
    }
}

impl RepairOptions {
    /// Every step off: `repair` then only removes unreferenced vertices.
    pub fn none() -> Self {
        Self {
            weld_vertices: false,
            drop_degenerate_faces: false,
            drop_duplicate_faces: false,
            orient: false,
            cut_nonmanifold: false,
        }
    }
}

/// What [`repair`] changed. All counts refer to the input mesh.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RepairReport {
    /// Vertices merged onto an earlier vertex at the same position.
    pub welded_vertices: usize,
    /// Faces dropped because they repeat a vertex index (after welding).
    pub degenerate_faces: usize,
    /// Faces dropped as extra copies of an earlier face.
    pub duplicate_faces: usize,
    /// Faces whose orientation was reversed.
    pub flipped_faces: usize,
    /// Components that cannot be oriented consistently, left as given (only looked for when
    /// `orient` is on).
    pub non_orientable_components: usize,
    /// Edges with three or more faces that were cut.
    pub nonmanifold_edges_cut: usize,
    /// Vertices with two or more fans that were split.
    pub nonmanifold_vertices_split: usize,
    /// Vertex copies created by the splits.
    pub vertices_added: usize,
    /// Vertices removed because no kept face uses them (welded vertices not included).
    pub unreferenced_vertices: usize,
}

impl RepairReport {
    /// Number of input faces without an output face of their own.
    pub fn faces_dropped(&self) -> usize {
        self.degenerate_faces + self.duplicate_faces
    }

    /// Whether the mesh came out exactly as it went in.
    pub fn is_clean(&self) -> bool {
        *self == Self::default()
    }
}

impl fmt::Display for RepairReport {
    /// One line, naming only what happened, e.g. `welded 28 vertices, flipped 1 face`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fn n(count: usize, one: &str, many: &str) -> String {
            format!("{count} {}", if count == 1 { one } else { many })
        }
        let mut parts = Vec::new();
        if self.welded_vertices > 0 {
            parts.push(format!(
                "welded {}",
                n(self.welded_vertices, "vertex", "vertices")
            ));
        }
        for (count, what) in [
            (self.degenerate_faces, "degenerate"),
            (self.duplicate_faces, "duplicate"),
        ] {
            if count > 0 {
                parts.push(format!(
                    "dropped {}",
                    n(count, &format!("{what} face"), &format!("{what} faces"))
                ));
            }
        }
        if self.flipped_faces > 0 {
            parts.push(format!(
                "flipped {}",
                n(self.flipped_faces, "face", "faces")
            ));
        }
        if self.nonmanifold_edges_cut > 0 {
            parts.push(format!(
                "cut {}",
                n(
                    self.nonmanifold_edges_cut,
                    "non-manifold edge",
                    "non-manifold edges"
                )
            ));
        }
        if self.nonmanifold_vertices_split > 0 {
            parts.push(format!(
                "split {} (+{})",
                n(
                    self.nonmanifold_vertices_split,
                    "non-manifold vertex",
                    "non-manifold vertices"
                ),
                n(self.vertices_added, "vertex", "vertices")
            ));
        }
        if self.unreferenced_vertices > 0 {
            parts.push(format!(
                "removed {}",
                n(
                    self.unreferenced_vertices,
                    "unreferenced vertex",
                    "unreferenced vertices"
                )
            ));
        }
        if self.non_orientable_components > 0 {
            parts.push(format!(
                "left {} as is",
                n(
                    self.non_orientable_components,
                    "non-orientable component",
                    "non-orientable components"
                )
            ));
        }
        if parts.is_empty() {
            f.write_str("nothing to repair")
        } else {
            f.write_str(&parts.join(", "))
        }
    }
}

/// Why [`repair`] could not produce a mesh.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RepairError {
    /// Every face repeats a vertex index (after welding), so no face is left.
    #[error(
        "all {faces} faces are degenerate (repeat a vertex index after welding): nothing is left"
    )]
    AllFacesDegenerate {
        /// Number of input faces.
        faces: usize,
    },
    /// The repaired arrays are not a valid mesh (only possible when splitting vertices exceeds
    /// [`MAX_ELEMENTS`](super::MAX_ELEMENTS)).
    #[error("the repaired mesh is invalid: {0}")]
    Mesh(#[from] MeshError),
}

/// A repaired mesh with its correspondence to the input.
#[derive(Debug, Clone, PartialEq)]
pub struct Repaired {
    /// The repaired mesh.
    pub mesh: TriMesh,
    /// `#F_out` entries: the input face each output face comes from (strictly increasing).
    pub face_map: Vec<u32>,
    /// `#F_in` entries: the output face that carries the input face's label — itself, or the
    /// kept copy for a dropped duplicate — or `u32::MAX` for a dropped degenerate face.
    pub input_face: Vec<u32>,
    /// `#V_out` entries: the input vertex each output vertex copies (after welding, the lowest
    /// input vertex at that position; non-decreasing). Positions are bit-identical.
    pub vertex_source: Vec<u32>,
    /// What was changed.
    pub report: RepairReport,
}

impl Repaired {
    /// Carries per-output-face values back to the input faces: `values[input_face[f]]`, or
    /// `missing` for dropped degenerate faces. `values` has `#F_out` entries; the result `#F_in`.
    pub fn to_input_faces<T: Copy>(&self, values: &[T], missing: T) -> Vec<T> {
        self.input_face
            .iter()
            .map(|&o| values.get(o as usize).copied().unwrap_or(missing))
            .collect()
    }
}

/// Repairs `mesh` as configured by `options` (see the module documentation for the steps and
/// their order). O(F log F + V log V).
///
/// # Errors
/// [`RepairError::AllFacesDegenerate`] when no face survives.
pub fn repair(mesh: &TriMesh, options: &RepairOptions) -> Result<Repaired, RepairError> {
    let positions = mesh.positions();
    let (nv, nf) = (mesh.num_vertices(), mesh.num_faces());
    let mut report = RepairReport::default();

    // weld: every vertex onto the lowest-numbered vertex at the same position
    let mut weld: Vec<u32> = (0..nv as u32).collect();
    if options.weld_vertices {
        let mut keys: Vec<([u64; 3], u32)> = positions
            .iter()
            .enumerate()
            .map(|(v, &p)| (position_key(p), v as u32))
            .collect();
        keys.sort_unstable();
        for run in keys.chunk_by(|a, b| a.0 == b.0) {
            let first = run[0].1;
            for &(_, v) in &run[1..] {
                weld[v as usize] = first;
            }
            report.welded_vertices += run.len() - 1;
        }
    }
    let welded: Vec<[u32; 3]> = mesh
        .triangles()
        .iter()
        .map(|t| t.map(|v| weld[v as usize]))
        .collect();

    // degenerate and duplicate faces
    const KEEP: u32 = u32::MAX;
    const DROP: u32 = u32::MAX - 1;
    // per input face: KEEP, DROP, or the input face it duplicates
    let mut fate = vec![KEEP; nf];
    for (f, &t) in welded.iter().enumerate() {
        if options.drop_degenerate_faces && is_degenerate(t) {
            fate[f] = DROP;
            report.degenerate_faces += 1;
        }
    }
    if fate.iter().all(|&x| x == DROP) {
        return Err(RepairError::AllFacesDegenerate { faces: nf });
    }
    if options.drop_duplicate_faces {
        let mut keys: Vec<([u32; 3], u32)> = welded
            .iter()
            .enumerate()
            .filter(|&(_, &t)| !is_degenerate(t))
            .map(|(f, &t)| {
                let mut k = t;
                k.sort_unstable();
                (k, f as u32)
            })
            .collect();
        keys.sort_unstable();
        for run in keys.chunk_by(|a, b| a.0 == b.0) {
            for &(_, f) in &run[1..] {
                fate[f as usize] = run[0].1;
            }
            report.duplicate_faces += run.len() - 1;
        }
    }
    let mut face_map = Vec::with_capacity(nf);
    let mut input_face = vec![u32::MAX; nf];
    let mut tris = Vec::with_capacity(nf);
    for f in 0..nf {
        if fate[f] == KEEP {
            input_face[f] = face_map.len() as u32;
            face_map.push(f as u32);
            tris.push(welded[f]);
        }
    }
    for f in 0..nf {
        if fate[f] != KEEP && fate[f] != DROP {
            // the kept face precedes its copies, so it is already numbered
            input_face[f] = input_face[fate[f] as usize];
        }
    }
    drop(welded);

    // vertex classes: one per fan when cutting, one per vertex otherwise
    let half = HalfEdges::new(&tris);
    let mut fans = Fans::new(&tris, &half, nv);
    if options.cut_nonmanifold {
        report.nonmanifold_edges_cut = half.edges().filter(|e| e.len() > 2).count();
        for &n in &fans.per_vertex {
            if n > 1 {
                report.nonmanifold_vertices_split += 1;
                report.vertices_added += n as usize - 1;
            }
        }
    }
    drop(half);
    let corners = &mut fans.corners;
    // a vertex's anchor: its lowest non-degenerate corner, else its lowest corner
    let mut lowest = vec![[u32::MAX; 2]; nv];
    for (f, &t) in tris.iter().enumerate() {
        let kind = usize::from(is_degenerate(t));
        for (s, &v) in t.iter().enumerate() {
            let l = &mut lowest[v as usize][kind];
            *l = (*l).min((3 * f + s) as u32);
        }
    }
    let corner_count = 3 * tris.len();
    for c in 0..corner_count {
        let (f, s) = (c / 3, c % 3);
        let t = tris[f];
        if !options.cut_nonmanifold || is_degenerate(t) {
            let [regular, degenerate] = lowest[t[s] as usize];
            let anchor = if regular == u32::MAX {
                degenerate
            } else {
                regular
            };
            corners.union(c as u32, anchor);
        }
    }
    // number the classes by (source vertex, lowest corner)
    let mut first = vec![u32::MAX; corner_count];
    let mut classes: Vec<(u32, u32)> = Vec::new();
    for c in 0..corner_count as u32 {
        let r = corners.find(c);
        if first[r as usize] == u32::MAX {
            first[r as usize] = c;
            classes.push((tris[c as usize / 3][c as usize % 3], c));
        }
    }
    classes.sort_unstable();
    let mut id = first; // reuse: class root → output vertex
    let mut vertex_source = Vec::with_capacity(classes.len());
    let mut out_positions = Vec::with_capacity(classes.len());
    for (i, &(v, c)) in classes.iter().enumerate() {
        let r = corners.find(c);
        id[r as usize] = i as u32;
        vertex_source.push(v);
        out_positions.push(positions[v as usize]);
    }
    for (f, t) in tris.iter_mut().enumerate() {
        for (s, v) in t.iter_mut().enumerate() {
            *v = id[corners.find((3 * f + s) as u32) as usize];
        }
    }
    let distinct_sources = classes.chunk_by(|a, b| a.0 == b.0).count();
    report.unreferenced_vertices = nv - report.welded_vertices - distinct_sources;
    drop(fans);

    // orientation: flip the minority parity class of every orientable component
    if options.orient {
        let half = HalfEdges::new(&tris);
        let adjacency = Adjacency::new(&tris, &half);
        let orientation = Orientation::new(&tris, &adjacency);
        let nc = orientation.num_components();
        // per component and parity: (faces, area)
        let mut tally = vec![[(0usize, 0.0f64); 2]; nc];
        for (f, t) in tris.iter().enumerate() {
            let comp = orientation.component[f];
            if comp == u32::MAX {
                continue;
            }
            let [a, b, c] = t.map(|v| out_positions[v as usize]);
            let area = geometry::norm(geometry::triangle_area_vector(a, b, c));
            let entry = &mut tally[comp as usize][usize::from(orientation.parity[f])];
            entry.0 += 1;
            entry.1 += area;
        }
        // per component: the parity class to flip, the smaller one (the even class holds the
        // component's lowest face and is kept on ties); none for non-orientable components
        let flip: Vec<Option<bool>> = tally
            .iter()
            .zip(&orientation.orientable)
            .map(|(&[even, odd], &orientable)| {
                (orientable && odd.0 > 0)
                    .then(|| odd.0.cmp(&even.0).then(odd.1.total_cmp(&even.1)).is_le())
            })
            .collect();
        report.non_orientable_components = orientation.orientable.iter().filter(|&&o| !o).count();
        for (f, t) in tris.iter_mut().enumerate() {
            let comp = orientation.component[f];
            if comp != u32::MAX && flip[comp as usize] == Some(orientation.parity[f]) {
                t.swap(1, 2);
                report.flipped_faces += 1;
            }
        }
    }

    Ok(Repaired {
        mesh: TriMesh::new(out_positions, tris)?,
        face_map,
        input_face,
        vertex_source,
        report,
    })
}
