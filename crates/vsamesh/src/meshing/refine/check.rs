//! Per-region acceptance test of a triangulation: is it a valid triangulation of the region's
//! chord polygon(s)?
//!
//! A region's triangles are accepted when
//! * every triangle is non-degenerate and faces its reference — the area vector of the input
//!   surface it replaces ([`crate::meshing::cdt::references`], [`crate::meshing::validate::face_state`]);
//! * no directed edge is used twice, every chord of the region's loops is used once in the
//!   loop's direction, and every other edge is used once each way (so the triangles cover a
//!   surface bounded exactly by the chords, oriented like the input);
//! * no two triangles have the same three anchors;
//! * the triangles form one connected surface whose genus is at most the input patch's: with
//!   its boundary fixed (the chord loops), that is an Euler characteristic at least the
//!   patch's. A disk stays a disk and a region with holes keeps them; a *handle* inside one
//!   region (a tunnel entering and leaving the same region — on scans, typically a tiny
//!   artifact far below the region's size) may be closed over, which no triangulation over the
//!   region's boundary anchors could otherwise avoid without anchors all around the tunnel.
//!   The number of handles closed is returned;
//! * the triangles around every anchor form a single fan (no pinched vertex).
//!
//! Cost: O(T) expected (hash maps) for T triangles.

use crate::geometry::Vec3;
use crate::meshing::validate::{face_state, FaceState};
use crate::meshing::FastMap;

/// Why a region's triangulation was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Defect {
    /// No triangle at all.
    Empty,
    /// A degenerate (zero-area) triangle.
    Degenerate,
    /// A triangle facing away from its reference.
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

/// A rejected triangulation: the first defect found and the triangles at fault (all of them
/// for [`Defect::Degenerate`] and [`Defect::Flipped`]; none for defects of the whole region).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Failure {
    /// What is wrong.
    pub defect: Defect,
    /// Indices of the triangles at fault.
    pub tris: Vec<u32>,
}

impl Failure {
    fn of(defect: Defect) -> Self {
        Self {
            defect,
            tris: Vec::new(),
        }
    }
}

#[inline]
fn directed(a: u32, b: u32) -> u64 {
    (u64::from(a) << 32) | u64::from(b)
}

/// Checks `tris` (anchor ids) against the region's directed `chords`, the patch's Euler
/// characteristic `euler`, anchor positions `pos` and the triangles' reference area vectors
/// `refs` (`#T`). Returns the number of handles of the patch that the triangulation closes.
pub(crate) fn check_region(
    tris: &[[u32; 3]],
    refs: &[Vec3],
    chords: &[(u32, u32)],
    euler: i64,
    pos: &[Vec3],
) -> Result<u32, Failure> {
    if tris.is_empty() {
        return Err(Failure::of(Defect::Empty));
    }
    let mut bad = Failure::of(Defect::Flipped);
    for (ti, (t, &r)) in tris.iter().zip(refs).enumerate() {
        match face_state(&t.map(|v| pos[v as usize]), Some(r)) {
            FaceState::Ok => continue,
            FaceState::Degenerate => bad.defect = Defect::Degenerate,
            FaceState::Flipped => {}
        }
        bad.tris.push(ti as u32);
    }
    if !bad.tris.is_empty() {
        return Err(bad);
    }
    // directed edge → (triangle, corner of its origin)
    let mut edges: FastMap<u64, (u32, u8)> = FastMap::default();
    edges.reserve(3 * tris.len());
    for (ti, t) in tris.iter().enumerate() {
        for i in 0..3 {
            if let Some((tj, _)) =
                edges.insert(directed(t[i], t[(i + 1) % 3]), (ti as u32, i as u8))
            {
                return Err(Failure {
                    defect: Defect::Edge,
                    tris: vec![tj, ti as u32],
                });
            }
        }
    }
    // the directed chords, sorted (a region has few: a search beats a hash set)
    let mut chord_set: Vec<u64> = chords.iter().map(|&(a, b)| directed(a, b)).collect();
    chord_set.sort_unstable();
    if chord_set.windows(2).any(|w| w[0] == w[1]) {
        return Err(Failure::of(Defect::Boundary));
    }
    let is_chord = |k: u64| chord_set.binary_search(&k).is_ok();
    for &(a, b) in chords {
        if !edges.contains_key(&directed(a, b)) {
            return Err(Failure::of(Defect::Boundary));
        }
    }
    for (&key, &(ti, _)) in &edges {
        if is_chord(key) {
            continue;
        }
        let rev = key.rotate_left(32);
        if !edges.contains_key(&rev) || is_chord(rev) {
            return Err(Failure {
                defect: Defect::Boundary,
                tris: vec![ti],
            });
        }
    }
    // two triangles on one anchor triple: the first triangle whose triple an earlier one has,
    // with the first of those (sorted by triple, then by triangle)
    let mut triples: Vec<([u32; 3], u32)> = tris
        .iter()
        .enumerate()
        .map(|(ti, t)| {
            let mut s = *t;
            s.sort_unstable();
            (s, ti as u32)
        })
        .collect();
    triples.sort_unstable();
    let duplicate = triples
        .chunk_by(|x, y| x.0 == y.0)
        .filter(|run| run.len() > 1)
        .map(|run| (run[1].1, run[0].1))
        .min();
    if let Some((ti, tj)) = duplicate {
        return Err(Failure {
            defect: Defect::Duplicate,
            tris: vec![tj, ti],
        });
    }
    let mut verts: Vec<u32> = tris.iter().flatten().copied().collect();
    verts.sort_unstable();
    verts.dedup();
    let e = (3 * tris.len() + chords.len()) / 2;
    let chi = verts.len() as i64 - e as i64 + tris.len() as i64;
    if chi < euler || !connected(tris, &edges) {
        return Err(Failure::of(Defect::Topology));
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
            return Err(Failure {
                defect: Defect::Vertex,
                tris: corners[start..end].iter().map(|c| c.1).collect(),
            });
        }
        start = end;
    }
    // (pinched patches can make the difference odd)
    Ok(((chi - euler + 1) / 2) as u32)
}

/// Whether the triangles are connected across their shared edges (`edges`: directed edge →
/// triangle and corner).
fn connected(tris: &[[u32; 3]], edges: &FastMap<u64, (u32, u8)>) -> bool {
    let mut seen = vec![false; tris.len()];
    let mut stack = vec![0u32];
    seen[0] = true;
    let mut count = 1;
    while let Some(t) = stack.pop() {
        let tri = tris[t as usize];
        for i in 0..3 {
            if let Some(&(u, _)) = edges.get(&directed(tri[(i + 1) % 3], tri[i])) {
                if !seen[u as usize] {
                    seen[u as usize] = true;
                    count += 1;
                    stack.push(u);
                }
            }
        }
    }
    count == tris.len()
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
