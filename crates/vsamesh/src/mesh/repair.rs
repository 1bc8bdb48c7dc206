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
//! they come from. Deterministic. Cost: a hash of the positions, a few bucket sorts (by vertex)
//! and union-find passes over the `3F` corners — O(F log F + V) at worst, O(F + V) memory, no
//! recursion.

use super::halfedge::{cut_fans, is_degenerate, Connectivity, FanEdges};
use super::stats::analysis::Orientation;
use super::weld::PositionTable;
use super::{MeshError, TriMesh};
use crate::geometry::{self, Vec3};
use std::fmt;
use thiserror::Error;

/// Which repair steps to run. Every step is on by default.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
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
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[non_exhaustive]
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
#[non_exhaustive]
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
    let mut report = RepairReport::default();
    let weld = weld_map(mesh.positions(), options.weld_vertices, &mut report);
    let welded: Vec<[u32; 3]> = mesh
        .triangles()
        .iter()
        .map(|t| t.map(|v| weld[v as usize]))
        .collect();
    let Selection {
        mut tris,
        face_map,
        input_face,
    } = select_faces(&welded, options, &mut report)?;
    drop(welded);
    let (vertex_source, connectivity) =
        renumber_vertices(&mut tris, mesh.num_vertices(), options, &mut report);
    let positions: Vec<Vec3> = vertex_source
        .iter()
        .map(|&v| mesh.positions()[v as usize])
        .collect();
    let connectivity = if options.orient {
        Some(orient(&mut tris, &positions, connectivity, &mut report))
    } else {
        connectivity
    };
    let mut mesh = TriMesh::new(positions, tris)?;
    if let Some(connectivity) = connectivity {
        // the stages after the repair read it, built once
        mesh = mesh.with_connectivity(connectivity);
    }
    Ok(Repaired {
        mesh,
        face_map,
        input_face,
        vertex_source,
        report,
    })
}

/// `#V` entries: the vertex each vertex is welded onto, the lowest-numbered one at exactly the
/// same position (itself when `weld` is off).
fn weld_map(positions: &[Vec3], weld: bool, report: &mut RepairReport) -> Vec<u32> {
    let mut map: Vec<u32> = (0..positions.len() as u32).collect();
    if weld {
        // vertices visited in order: the first vertex at a position is the lowest one, and the
        // one the later ones are welded onto
        let mut table = PositionTable::with_capacity(positions.len());
        for (v, &p) in positions.iter().enumerate() {
            if let Some(w) = table.get_or_insert(positions, p, v as u32) {
                map[v] = w;
                report.welded_vertices += 1;
            }
        }
    }
    map
}

/// The faces that survive the degenerate and duplicate tests, with the face correspondences.
struct Selection {
    tris: Vec<[u32; 3]>,
    face_map: Vec<u32>,
    input_face: Vec<u32>,
}

/// Drops degenerate faces and later copies of a face, as configured; keeps input order.
fn select_faces(
    welded: &[[u32; 3]],
    options: &RepairOptions,
    report: &mut RepairReport,
) -> Result<Selection, RepairError> {
    let nf = welded.len();
    const KEEP: u32 = u32::MAX;
    const DROP: u32 = u32::MAX - 1;
    // per input face: KEEP, DROP, or the (lower) input face it duplicates
    let mut fate = vec![KEEP; nf];
    if options.drop_degenerate_faces {
        for (f, &t) in welded.iter().enumerate() {
            if is_degenerate(t) {
                fate[f] = DROP;
                report.degenerate_faces += 1;
            }
        }
        if report.degenerate_faces == nf {
            return Err(RepairError::AllFacesDegenerate { faces: nf });
        }
    }
    if options.drop_duplicate_faces {
        let keys: Vec<([u32; 3], u32)> = welded
            .iter()
            .enumerate()
            .filter(|&(_, &t)| !is_degenerate(t))
            .map(|(f, &t)| {
                let mut k = t;
                k.sort_unstable();
                (k, f as u32)
            })
            .collect();
        // bucketed by the lowest vertex
        let vertices = keys
            .iter()
            .map(|(k, _)| k[0] as usize + 1)
            .max()
            .unwrap_or(0);
        let keys = crate::sort::bucket_sort(&keys, vertices, |(k, _)| k[0] as usize);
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
    for (f, &t) in welded.iter().enumerate() {
        match fate[f] {
            KEEP => {
                input_face[f] = face_map.len() as u32;
                face_map.push(f as u32);
                tris.push(t);
            }
            DROP => {}
            // the kept face precedes its copies, so it is already numbered
            kept => input_face[f] = input_face[kept as usize],
        }
    }
    Ok(Selection {
        tris,
        face_map,
        input_face,
    })
}

/// Gives every output vertex a number — one per fan of each vertex when cutting, one per used
/// vertex otherwise — and rewrites `tris` with them. Output vertices are sorted by the vertex
/// they copy, then by the lowest corner of their fan. Returns the source vertex of each, and
/// the connectivity of `tris` when it is still that of the renumbered faces: when no vertex
/// was split, the renumbering keeps the order of vertex ids, hence which half-edges pair up.
fn renumber_vertices(
    tris: &mut [[u32; 3]],
    num_vertices: usize,
    options: &RepairOptions,
    report: &mut RepairReport,
) -> (Vec<u32>, Option<Connectivity>) {
    let connectivity = Connectivity::new(tris, num_vertices);
    let fans = cut_fans(tris, num_vertices, &connectivity, FanEdges::Manifold);
    if options.cut_nonmanifold {
        report.nonmanifold_edges_cut = connectivity.nonmanifold_edges();
        for run in fans.source.chunk_by(|a, b| a == b) {
            if run.len() > 1 {
                report.nonmanifold_vertices_split += 1;
                report.vertices_added += run.len() - 1;
            }
        }
    }
    if options.cut_nonmanifold && !tris.iter().any(|&t| is_degenerate(t)) {
        // the fans are the output vertices, numbered as below
        for (c, v) in tris.as_flattened_mut().iter_mut().enumerate() {
            *v = fans.fan[c].0;
        }
        let vertex_source: Vec<u32> = fans.source.iter().map(|v| v.0).collect();
        let distinct = vertex_source.chunk_by(|a, b| a == b).count();
        report.unreferenced_vertices = num_vertices - report.welded_vertices - distinct;
        let kept = (distinct == vertex_source.len()).then_some(connectivity);
        return (vertex_source, kept);
    }
    // otherwise the corners of one fan in one class (corners of degenerate faces singletons),
    // joined below as the options ask
    let mut corners = crate::union_find::UnionFind::new(3 * tris.len());
    let mut first = vec![u32::MAX; fans.len()];
    for (c, fan) in fans.fan.iter().enumerate() {
        if fan.is_some() {
            let f = &mut first[fan.index()];
            if *f == u32::MAX {
                *f = c as u32;
            } else {
                corners.union(*f, c as u32);
            }
        }
    }
    drop(fans);
    let corners = &mut corners;

    // join corners that must share a vertex beyond the fans: all corners of a vertex when not
    // cutting; a degenerate face's corner with its vertex's anchor, the lowest non-degenerate
    // corner (its first fan), else the lowest corner
    let mut lowest = vec![[u32::MAX; 2]; num_vertices];
    for (f, &t) in tris.iter().enumerate() {
        let kind = usize::from(is_degenerate(t));
        for (s, &v) in t.iter().enumerate() {
            let l = &mut lowest[v as usize][kind];
            *l = (*l).min((3 * f + s) as u32);
        }
    }
    for (f, &t) in tris.iter().enumerate() {
        if options.cut_nonmanifold && !is_degenerate(t) {
            continue;
        }
        for (s, &v) in t.iter().enumerate() {
            let [regular, degenerate] = lowest[v as usize];
            let anchor = if regular == u32::MAX {
                degenerate
            } else {
                regular
            };
            corners.union((3 * f + s) as u32, anchor);
        }
    }

    // number the classes by (source vertex, lowest corner)
    let corner_count = 3 * tris.len();
    let mut id = vec![u32::MAX; corner_count];
    let mut classes: Vec<(u32, u32)> = Vec::with_capacity(num_vertices);
    for c in 0..corner_count as u32 {
        let r = corners.find(c);
        if id[r as usize] == u32::MAX {
            id[r as usize] = 0; // seen; numbered below
            classes.push((tris[c as usize / 3][c as usize % 3], c));
        }
    }
    let classes = crate::sort::bucket_sort(&classes, num_vertices, |&(v, _)| v as usize);
    for (i, &(_, c)) in classes.iter().enumerate() {
        let r = corners.find(c);
        id[r as usize] = i as u32;
    }
    for (f, t) in tris.iter_mut().enumerate() {
        for (s, v) in t.iter_mut().enumerate() {
            *v = id[corners.find((3 * f + s) as u32) as usize];
        }
    }
    let vertex_source: Vec<u32> = classes.iter().map(|&(v, _)| v).collect();
    let distinct = vertex_source.chunk_by(|a, b| a == b).count();
    report.unreferenced_vertices = num_vertices - report.welded_vertices - distinct;
    let kept = (distinct == vertex_source.len()).then_some(connectivity);
    (vertex_source, kept)
}

/// Orients every orientable component consistently, flipping its minority parity class:
/// fewer faces, then smaller area; on a full tie the class of the component's lowest face is
/// kept. Non-orientable components are counted and left as they are.
/// `connectivity`: that of `tris` if known. Returns the connectivity of the oriented faces.
fn orient(
    tris: &mut [[u32; 3]],
    positions: &[Vec3],
    connectivity: Option<Connectivity>,
    report: &mut RepairReport,
) -> Connectivity {
    let connectivity = connectivity.unwrap_or_else(|| Connectivity::new(tris, positions.len()));
    let orientation = Orientation::new(tris, &connectivity);
    // per component and parity class (class `false` holds the lowest face): (faces, area)
    let mut tally = vec![[(0usize, 0.0f64); 2]; orientation.num_components()];
    for (f, t) in tris.iter().enumerate() {
        let comp = orientation.component[f];
        if comp != u32::MAX {
            let [a, b, c] = t.map(|v| positions[v as usize]);
            let entry = &mut tally[comp as usize][usize::from(orientation.parity[f])];
            entry.0 += 1;
            entry.1 += geometry::norm(geometry::triangle_area_vector(a, b, c));
        }
    }
    // per component: the parity class to flip, if any
    let flip: Vec<Option<bool>> = tally
        .iter()
        .zip(&orientation.orientable)
        .map(|(&[even, odd], &orientable)| {
            (orientable && odd.0 > 0)
                .then(|| odd.0.cmp(&even.0).then(odd.1.total_cmp(&even.1)).is_le())
        })
        .collect();
    report.non_orientable_components = orientation.orientable.iter().filter(|&&o| !o).count();
    let mut flipped = vec![false; tris.len()];
    for (f, t) in tris.iter_mut().enumerate() {
        let comp = orientation.component[f];
        if comp != u32::MAX && flip[comp as usize] == Some(orientation.parity[f]) {
            t.swap(1, 2);
            flipped[f] = true;
            report.flipped_faces += 1;
        }
    }
    if report.flipped_faces == 0 {
        connectivity
    } else {
        connectivity.flip_faces(&flipped, tris)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::shapes;

    /// The connectivity the repair hands over equals one built afresh from the output faces,
    /// whichever steps ran (flips remap it, splits rebuild it, orient off keeps it).
    #[test]
    fn repaired_mesh_carries_the_connectivity_of_its_faces() {
        let cube = shapes::cube(2);
        let (p, mut t) = cube.clone().into_parts();
        for f in [0, 3, 7] {
            t[f].swap(1, 2);
        }
        let flipped = TriMesh::new(p.clone(), t.clone()).unwrap();
        // a fin on the cube: edge 0-1 gets a third face; a degenerate face; a bow-tie
        let mut q = p.clone();
        q.push([9.0, 9.0, 9.0]);
        q.push([8.0, 9.0, 9.0]);
        q.push([9.0, 8.0, 9.0]);
        let (a, b) = (t[0][0], t[0][1]);
        let n = q.len() as u32;
        let mut t2 = t.clone();
        t2.push([a, b, n - 3]);
        t2.push([a, a, b]);
        t2.push([a, n - 2, n - 1]);
        let defects = TriMesh::new(q, t2).unwrap();
        let keep_degenerate = RepairOptions {
            drop_degenerate_faces: false,
            ..RepairOptions::default()
        };
        let no_orient = RepairOptions {
            orient: false,
            ..RepairOptions::default()
        };
        for mesh in [&cube, &flipped, &defects] {
            for options in [
                RepairOptions::default(),
                RepairOptions::none(),
                keep_degenerate,
                no_orient,
            ] {
                let out = repair(mesh, &options).unwrap().mesh;
                let fresh = Connectivity::new(out.triangles(), out.num_vertices());
                assert!(*out.connectivity() == fresh, "{options:?}");
            }
        }
        let r = repair(&flipped, &RepairOptions::default()).unwrap();
        assert_eq!(r.report.flipped_faces, 3);
        assert_eq!(r.mesh.connectivity().inconsistent_edges(), 0);
    }
}
