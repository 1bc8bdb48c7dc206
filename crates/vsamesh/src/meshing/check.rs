//! Per-region acceptance test of a triangulation: is it a valid triangulation of the region's
//! chord polygon(s)?
//!
//! A region's triangles are accepted when
//! * every triangle is non-degenerate and faces its proxy ([`super::validate::face_state`]);
//! * no directed edge is used twice, every chord of the region's loops is used once in the
//!   loop's direction, and every other edge is used once each way (so the triangles cover a
//!   surface bounded exactly by the chords, oriented like the input);
//! * no two triangles have the same three anchors;
//! * the Euler characteristic equals the input patch's (same topology: a disk stays a disk, a
//!   region with holes keeps them);
//! * the triangles around every anchor form a single fan (no pinched vertex).
//!
//! Cost: O(T) expected (hash maps) for T triangles.

use super::validate::{face_state, FaceState};
use super::{FastMap, FastSet};
use crate::geometry::Vec3;

/// Why a region's triangulation was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Defect {
    /// No triangle at all.
    Empty,
    /// A degenerate (zero-area) triangle.
    Degenerate,
    /// A triangle facing away from its proxy.
    Flipped,
    /// A chord missing, or an edge without its twin: the triangles do not fill the polygon.
    Boundary,
    /// A directed edge used twice.
    Edge,
    /// Two triangles over the same three anchors.
    Duplicate,
    /// Wrong Euler characteristic.
    Topology,
    /// The triangles around an anchor form more than one fan.
    Vertex,
    /// An edge also used by another region.
    Conflict,
}

#[inline]
fn directed(a: u32, b: u32) -> u64 {
    (u64::from(a) << 32) | u64::from(b)
}

/// Checks `tris` (anchor ids) against the region's directed `chords`, the patch's Euler
/// characteristic `euler`, anchor positions `pos` and the proxy `normal`.
pub(crate) fn check_region(
    tris: &[[u32; 3]],
    chords: &[(u32, u32)],
    euler: i64,
    pos: &[Vec3],
    normal: Vec3,
) -> Result<(), Defect> {
    if tris.is_empty() {
        return Err(Defect::Empty);
    }
    for t in tris {
        match face_state(&t.map(|v| pos[v as usize]), Some(normal)) {
            FaceState::Ok => {}
            FaceState::Degenerate => return Err(Defect::Degenerate),
            FaceState::Flipped => return Err(Defect::Flipped),
        }
    }
    // directed edge → (triangle, corner of its origin)
    let mut edges: FastMap<u64, (u32, u8)> = FastMap::default();
    edges.reserve(3 * tris.len());
    for (ti, t) in tris.iter().enumerate() {
        for i in 0..3 {
            if edges
                .insert(directed(t[i], t[(i + 1) % 3]), (ti as u32, i as u8))
                .is_some()
            {
                return Err(Defect::Edge);
            }
        }
    }
    let chord_set: FastSet<u64> = chords.iter().map(|&(a, b)| directed(a, b)).collect();
    if chord_set.len() != chords.len() {
        return Err(Defect::Boundary);
    }
    for &(a, b) in chords {
        if !edges.contains_key(&directed(a, b)) {
            return Err(Defect::Boundary);
        }
    }
    for &key in edges.keys() {
        if chord_set.contains(&key) {
            continue;
        }
        let rev = key.rotate_left(32);
        if !edges.contains_key(&rev) || chord_set.contains(&rev) {
            return Err(Defect::Boundary);
        }
    }
    let mut triples: FastSet<[u32; 3]> = FastSet::default();
    for t in tris {
        let mut s = *t;
        s.sort_unstable();
        if !triples.insert(s) {
            return Err(Defect::Duplicate);
        }
    }
    let mut verts: Vec<u32> = tris.iter().flatten().copied().collect();
    verts.sort_unstable();
    verts.dedup();
    let e = (3 * tris.len() + chords.len()) / 2;
    if verts.len() as i64 - e as i64 + tris.len() as i64 != euler {
        return Err(Defect::Topology);
    }

    // single fan per vertex: walk the fans from their boundary corners, then any cycle
    let mut corners: Vec<(u32, u32, u8)> = tris
        .iter()
        .enumerate()
        .flat_map(|(ti, t)| (0..3).map(move |i| (t[i], ti as u32, i as u8)))
        .collect();
    corners.sort_unstable();
    let mut seen = vec![0u32; tris.len()];
    let mut stamp = 0u32;
    let mut start = 0;
    while start < corners.len() {
        let v = corners[start].0;
        stamp += 1;
        let mut end = start;
        while end < corners.len() && corners[end].0 == v {
            end += 1;
        }
        let total = end - start;
        let mut walked = 0;
        let mut boundary_starts = 0;
        for &(_, ti, i) in &corners[start..end] {
            let t = tris[ti as usize];
            let incoming_from = t[(i as usize + 2) % 3];
            // a fan starts where the incoming edge has no twin (it is a chord)
            if edges.contains_key(&directed(v, incoming_from)) {
                continue;
            }
            boundary_starts += 1;
            walked += walk_fan(tris, &edges, ti, i, &mut seen, stamp, v);
        }
        if boundary_starts == 0 {
            let (_, ti, i) = corners[start];
            walked += walk_fan(tris, &edges, ti, i, &mut seen, stamp, v);
        }
        if walked != total {
            return Err(Defect::Vertex);
        }
        start = end;
    }
    Ok(())
}

/// Walks the fan around `v` from corner `i` of triangle `ti` across outgoing edges; returns
/// the number of corners visited (each at most once: `seen` marks triangles with `stamp`).
fn walk_fan(
    tris: &[[u32; 3]],
    edges: &FastMap<u64, (u32, u8)>,
    mut ti: u32,
    mut i: u8,
    seen: &mut [u32],
    stamp: u32,
    v: u32,
) -> usize {
    let mark = stamp;
    let mut count = 0;
    loop {
        if seen[ti as usize] == mark {
            return count;
        }
        seen[ti as usize] = mark;
        count += 1;
        let t = tris[ti as usize];
        let out_to = t[(i as usize + 1) % 3];
        match edges.get(&directed(out_to, v)) {
            // the twin edge out_to → v: v is its target, i.e. the next corner of that triangle
            Some(&(tj, j)) => {
                ti = tj;
                i = (j + 1) % 3;
            }
            None => return count,
        }
    }
}
