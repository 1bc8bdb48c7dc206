//! Polygons (paper §4, "Polygons"): remove the interior edges that do not contribute to the
//! shape, in two greedy passes.
//!
//! 1. **Quads.** Every interior edge (between two triangles of one region, never a chord) is a
//!    candidate when removing it leaves a strictly convex quad that faces its reference ("no
//!    normal flips": the sum of its triangles' references, `cdt`) and whose two triangles' normals are within the polygon angle of each other.
//!    Candidates are sorted by the quad's *scaled Jacobian* (Pébay 2002: the smallest
//!    `sin` of a corner angle, 1 for a rectangle), best first, and removed while both
//!    triangles are still unmerged.
//! 2. **Polygons.** Every remaining interior edge is a candidate when removing it leaves a
//!    polygon that is convex (no reflex corner; straight corners allowed, since an anchor on a
//!    straight chord is shared with the neighbour region), faces its reference, and keeps the
//!    normal of every triangle it is made of within `polygon_angle_degrees` of its own (Newell)
//!    normal — a bound on the whole polygon, not only on the last merge, so repeated merges
//!    cannot drift. Candidates are taken by decreasing area of the merged polygon, largest
//!    first, from a priority queue re-evaluated lazily when a side has changed.
//!
//! Cost: O(T log T) for T triangles.

use super::surface::NONE;
use super::validate::{area_vector, face_state, FaceState};
use super::{edge_key, FastMap, FastSet};
use crate::geometry::{self, Vec3};
use std::collections::BinaryHeap;

#[inline]
fn directed(a: u32, b: u32) -> u64 {
    (u64::from(a) << 32) | u64::from(b)
}

/// The faces after merging: polygons (anchor ids) with the patch and reference of each.
#[derive(Debug, Clone, Default)]
pub(crate) struct Polygons {
    /// Vertex cycles.
    pub faces: Vec<Vec<u32>>,
    /// Patch of each face.
    pub patch: Vec<u32>,
    /// Reference area vector of each face: the sum of its triangles'.
    pub reference: Vec<Vec3>,
}

/// Unit normal of a polygon, or `None` if degenerate.
fn unit_normal(pos: &[Vec3], face: &[u32], buf: &mut Vec<Vec3>) -> Option<Vec3> {
    buf.clear();
    buf.extend(face.iter().map(|&v| pos[v as usize]));
    geometry::normalize(area_vector(buf))
}

/// Smallest corner `sin` of a polygon around `n` (negative at a reflex corner).
fn min_corner_sin(pos: &[Vec3], face: &[u32], n: Vec3) -> f64 {
    let k = face.len();
    let mut worst = f64::INFINITY;
    for i in 0..k {
        let p = pos[face[(i + k - 1) % k] as usize];
        let c = pos[face[i] as usize];
        let q = pos[face[(i + 1) % k] as usize];
        let (e1, e2) = (geometry::sub(c, p), geometry::sub(q, c));
        let l = geometry::norm(e1) * geometry::norm(e2);
        let s = if l > 0.0 {
            geometry::dot(geometry::cross(e1, e2), n) / l
        } else {
            -1.0
        };
        worst = worst.min(s);
    }
    worst
}

/// Per-vertex marks for the duplicate test of [`merged`], cleared in O(1) by a new generation.
struct Marks {
    /// Vertex → generation of its last mark.
    at: Vec<u32>,
    /// The current generation.
    now: u32,
}

impl Marks {
    fn new(vertices: usize) -> Self {
        Self {
            at: vec![0; vertices],
            now: 0,
        }
    }

    /// Starts a new, empty set.
    fn clear(&mut self) {
        self.now += 1;
    }

    /// Marks `v`; whether it was marked already.
    fn mark(&mut self, v: u32) -> bool {
        let m = &mut self.at[v as usize];
        std::mem::replace(m, self.now) == self.now
    }
}

/// Merges faces `f` (containing the directed edge `a → b`) and `g` (containing `b → a`) into
/// one cycle, written to `out`; false (and `out` undefined) when they share more than that
/// edge.
fn merged(fa: &[u32], fb: &[u32], a: u32, b: u32, out: &mut Vec<u32>, marks: &mut Marks) -> bool {
    let (Some(ia), Some(ib)) = (
        fa.iter().position(|&v| v == a),
        fb.iter().position(|&v| v == b),
    ) else {
        return false;
    };
    let (n, m) = (fa.len(), fb.len());
    if fa[(ia + 1) % n] != b || fb[(ib + 1) % m] != a {
        return false;
    }
    // fa from b around to a, then fb from a (exclusive) around to b (exclusive)
    out.clear();
    marks.clear();
    for t in 0..n {
        out.push(fa[(ia + 1 + t) % n]);
    }
    for t in 1..m - 1 {
        out.push(fb[(ib + 1 + t) % m]);
    }
    !out.iter().any(|&v| marks.mark(v))
}

/// Runs both passes over the triangles `tris` (anchor ids) of regions `patch` with reference
/// area vectors `refs`; `chords` are the undirected chord keys, `max_angle` the polygon angle in
/// Whether the points `q` lie within `max_gap` of the plane through their centroid with unit
/// normal `n`: then any triangulation a reader makes of the polygon is within `max_gap` of the
/// triangles it was merged from (both lie in the slab). Always true for an infinite bound.
fn flat_within(q: &[Vec3], n: Vec3, max_gap: f64) -> bool {
    if max_gap.is_infinite() {
        return true;
    }
    let g = q.iter().fold([0.0; 3], |s, &p| geometry::add(s, p));
    let g = geometry::scale(g, 1.0 / q.len() as f64);
    let (lo, hi) = q
        .iter()
        .map(|&p| geometry::dot(geometry::sub(p, g), n))
        .fold((0.0f64, 0.0f64), |(l, h), x| (l.min(x), h.max(x)));
    hi - lo <= max_gap
}

/// radians.
pub(crate) fn merge(
    tris: &[[u32; 3]],
    patch: &[u32],
    refs: &[Vec3],
    pos: &[Vec3],
    chords: &FastSet<u64>,
    max_angle: f64,
    max_gap: f64,
) -> Polygons {
    let cos_max = max_angle.cos();
    let mut st = Merging::new(tris);
    let mut marks = Marks::new(pos.len());
    let mut q = Vec::new();
    let reference = |st: &Merging, f: u32, g: u32| {
        st.members(f)
            .chain(st.members(g))
            .fold([0.0; 3], |s, t| geometry::add(s, refs[t as usize]))
    };
    let mut buf = Vec::new();
    let tri_normal: Vec<Vec3> = tris
        .iter()
        .map(|t| unit_normal(pos, t, &mut buf).unwrap_or([0.0; 3]))
        .collect();
    let mut interior: Vec<(u32, u32)> = Vec::new();
    for (t, tri) in tris.iter().enumerate() {
        for i in 0..3 {
            let (a, b) = (tri[i], tri[(i + 1) % 3]);
            if a < b && !chords.contains(&edge_key(a, b)) {
                if let Some(&g) = st.edge_face.get(&directed(b, a)) {
                    if patch[g as usize] == patch[t] {
                        interior.push((a, b));
                    }
                }
            }
        }
    }

    // pass 1: quads by scaled Jacobian
    let mut quads: Vec<(f64, u32, u32)> = Vec::new();
    for &(a, b) in &interior {
        let Some((f, g)) = st.sides(a, b) else {
            continue;
        };
        if geometry::dot(tri_normal[f as usize], tri_normal[g as usize]) < cos_max {
            continue;
        }
        if !merged(
            &st.faces[f as usize],
            &st.faces[g as usize],
            a,
            b,
            &mut q,
            &mut marks,
        ) {
            continue;
        }
        let n = reference(&st, f, g);
        buf.clear();
        buf.extend(q.iter().map(|&v| pos[v as usize]));
        if face_state(&buf, Some(n)) != FaceState::Ok {
            continue;
        }
        let Some(qn) = geometry::normalize(area_vector(&buf)) else {
            continue;
        };
        if !flat_within(&buf, qn, max_gap) {
            continue;
        }
        let score = min_corner_sin(pos, &q, qn);
        if score > 1e-6 {
            quads.push((score, a, b));
        }
    }
    quads.sort_by(|x, y| y.0.total_cmp(&x.0).then((x.1, x.2).cmp(&(y.1, y.2))));
    for &(_, a, b) in &quads {
        // (an invalid triangulation, e.g. of a region the refinement left failing, can hold a
        // directed edge twice: the edge can then be gone by now)
        let Some((f, g)) = st.sides(a, b) else {
            continue;
        };
        if st.faces[f as usize].len() != 3 || st.faces[g as usize].len() != 3 {
            continue;
        }
        if merged(
            &st.faces[f as usize],
            &st.faces[g as usize],
            a,
            b,
            &mut q,
            &mut marks,
        ) {
            st.absorb(f, g, &q);
        }
    }

    // pass 2: largest convex polygons within the angle bound
    // the merged polygon's area, the polygon left in `m`
    let eval = |st: &Merging,
                (f, g, a, b): (u32, u32, u32, u32),
                m: &mut Vec<u32>,
                buf: &mut Vec<Vec3>,
                marks: &mut Marks| {
        let faces = &st.faces;
        if !merged(&faces[f as usize], &faces[g as usize], a, b, m, marks) {
            return None;
        }
        let m = &*m;
        buf.clear();
        buf.extend(m.iter().map(|&v| pos[v as usize]));
        if face_state(buf, Some(reference(st, f, g))) != FaceState::Ok {
            return None;
        }
        let av = area_vector(buf);
        let mn = geometry::normalize(av)?;
        let within = st
            .members(f)
            .chain(st.members(g))
            .all(|t| geometry::dot(tri_normal[t as usize], mn) >= cos_max);
        if !within || min_corner_sin(pos, m, mn) < -1e-9 || !flat_within(buf, mn, max_gap) {
            return None;
        }
        // at least three strictly convex corners
        let k = m.len();
        let convex = (0..k)
            .filter(|&i| {
                let p = pos[m[(i + k - 1) % k] as usize];
                let c = pos[m[i] as usize];
                let q = pos[m[(i + 1) % k] as usize];
                let (e1, e2) = (geometry::sub(c, p), geometry::sub(q, c));
                let l = geometry::norm(e1) * geometry::norm(e2);
                l > 0.0 && geometry::dot(geometry::cross(e1, e2), mn) / l > 1e-6
            })
            .count();
        if convex < 3 {
            return None;
        }
        Some(geometry::norm(av))
    };
    let mut heap: BinaryHeap<(OrdF64, u64, u32, u32)> = BinaryHeap::new();
    for &(a, b) in &interior {
        let Some((f, g)) = st.sides(a, b) else {
            continue;
        };
        if let Some(area) = eval(&st, (f, g, a, b), &mut q, &mut buf, &mut marks) {
            heap.push((OrdF64(area), st.stamp(f, g), a, b));
        }
    }
    while let Some((_, seen, a, b)) = heap.pop() {
        let Some((f, g)) = st.sides(a, b) else {
            continue;
        };
        if !st.alive[f as usize] || !st.alive[g as usize] {
            continue;
        }
        let Some(area) = eval(&st, (f, g, a, b), &mut q, &mut buf, &mut marks) else {
            continue;
        };
        if seen != st.stamp(f, g) {
            // a side changed since this entry was scored: score again
            heap.push((OrdF64(area), st.stamp(f, g), a, b));
            continue;
        }
        st.absorb(f, g, &q);
    }

    let mut out = Polygons::default();
    for (f, &p) in patch.iter().enumerate() {
        if st.alive[f] {
            out.reference.push(
                st.members(f as u32)
                    .fold([0.0; 3], |s, t| geometry::add(s, refs[t as usize])),
            );
            out.faces.push(std::mem::take(&mut st.faces[f]));
            out.patch.push(p);
        }
    }
    out
}

/// The faces while they merge, with what the merge loop looks up.
struct Merging {
    /// Face → its polygon (anchor ids); empty once retired.
    faces: Vec<Vec<u32>>,
    /// Face → the first and the last of the input triangles it holds, in the order they
    /// joined (a list through `next`).
    members: Vec<(u32, u32)>,
    /// Input triangle → the next one of its face ([`NONE`]: the last).
    next: Vec<u32>,
    /// Face → whether it has not been absorbed into another.
    alive: Vec<bool>,
    /// Face → how many times it changed (stale queue entries are scored again).
    version: Vec<u32>,
    /// Directed edge → the face holding it.
    edge_face: FastMap<u64, u32>,
    /// Vertex sets of the current faces of four vertices or more: a merge must not recreate
    /// one (two regions spanning the same anchors would otherwise end as duplicate polygons).
    /// A merge has four vertices or more, so it cannot recreate a triangle.
    keys: FastSet<Vec<u32>>,
    /// Scratch for a sorted vertex set.
    key: Vec<u32>,
}

impl Merging {
    fn new(tris: &[[u32; 3]]) -> Self {
        let mut edge_face: FastMap<u64, u32> = FastMap::default();
        edge_face.reserve(3 * tris.len());
        for (t, tri) in tris.iter().enumerate() {
            for i in 0..3 {
                edge_face.insert(directed(tri[i], tri[(i + 1) % 3]), t as u32);
            }
        }
        Self {
            keys: FastSet::default(),
            faces: tris.iter().map(|t| t.to_vec()).collect(),
            members: (0..tris.len() as u32).map(|t| (t, t)).collect(),
            next: vec![NONE; tris.len()],
            alive: vec![true; tris.len()],
            version: vec![0; tris.len()],
            edge_face,
            key: Vec::new(),
        }
    }

    /// The input triangles of face `f`, in the order they joined it.
    fn members(&self, f: u32) -> impl Iterator<Item = u32> + '_ {
        let mut t = self.members[f as usize].0;
        std::iter::from_fn(move || {
            let this = t;
            (this != NONE).then(|| {
                t = self.next[this as usize];
                this
            })
        })
    }

    /// The faces holding `a → b` and `b → a`, if both exist and differ.
    fn sides(&self, a: u32, b: u32) -> Option<(u32, u32)> {
        let f = *self.edge_face.get(&directed(a, b))?;
        let g = *self.edge_face.get(&directed(b, a))?;
        (f != g).then_some((f, g))
    }

    /// Version stamp of a pair of faces.
    fn stamp(&self, f: u32, g: u32) -> u64 {
        (u64::from(self.version[f as usize]) << 32) | u64::from(self.version[g as usize])
    }

    /// Replaces face `f` by the merged cycle `m` and retires `g`, unless a face with the
    /// vertices of `m` exists already.
    fn absorb(&mut self, f: u32, g: u32, m: &[u32]) {
        if !self.keys.insert(vertex_key(m)) {
            return;
        }
        let (fi, gi) = (f as usize, g as usize);
        for h in [fi, gi] {
            if self.faces[h].len() > 3 {
                sorted_into(&self.faces[h], &mut self.key);
                self.keys.remove(self.key.as_slice());
            }
        }
        // the removed edge
        let fa = &self.faces[fi];
        for i in 0..fa.len() {
            let (a, b) = (fa[i], fa[(i + 1) % fa.len()]);
            if self.edge_face.get(&directed(b, a)) == Some(&g) {
                self.edge_face.remove(&directed(a, b));
                self.edge_face.remove(&directed(b, a));
                break;
            }
        }
        for i in 0..m.len() {
            self.edge_face
                .insert(directed(m[i], m[(i + 1) % m.len()]), f);
        }
        self.faces[fi].clear();
        self.faces[fi].extend_from_slice(m);
        self.faces[gi].clear();
        // g's triangles after f's
        let (head, tail) = self.members[gi];
        self.next[self.members[fi].1 as usize] = head;
        self.members[fi].1 = tail;
        self.alive[gi] = false;
        self.version[fi] += 1;
        self.version[gi] += 1;
    }
}

/// The sorted vertex set of a face.
fn vertex_key(f: &[u32]) -> Vec<u32> {
    let mut k = Vec::with_capacity(f.len());
    sorted_into(f, &mut k);
    k
}

/// Writes the sorted vertex set of a face to `k`.
fn sorted_into(f: &[u32], k: &mut Vec<u32>) {
    k.clear();
    k.extend_from_slice(f);
    k.sort_unstable();
}

/// `f64` ordered by `total_cmp`, for the priority queue.
#[derive(Debug, Clone, Copy, PartialEq)]
struct OrdF64(f64);

impl Eq for OrdF64 {}

impl PartialOrd for OrdF64 {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for OrdF64 {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit square in z = 0 split along 0–2, its reference area vectors up.
    fn square() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let pos = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        (pos, vec![[0, 1, 2], [0, 2, 3]])
    }

    #[test]
    fn two_triangles_of_a_square_merge_into_the_square() {
        let (pos, tris) = square();
        let refs = vec![[0.0, 0.0, 0.5]; 2];
        let p = merge(
            &tris,
            &[0, 0],
            &refs,
            &pos,
            &FastSet::default(),
            0.5,
            f64::INFINITY,
        );
        assert_eq!(p.faces.len(), 1);
        assert_eq!(vertex_key(&p.faces[0]), vec![0, 1, 2, 3]);
        assert_eq!(p.reference, vec![[0.0, 0.0, 1.0]]);
    }

    #[test]
    fn a_triangle_given_twice_is_left_alone_without_a_panic() {
        // an invalid triangulation (a region the refinement left failing) holds the directed
        // edge 0 → 2 twice: the first merge across it removes it, the second finds it gone
        let (pos, mut tris) = square();
        tris.push(tris[1]);
        let refs = vec![[0.0, 0.0, 0.5]; 3];
        let p = merge(
            &tris,
            &[0; 3],
            &refs,
            &pos,
            &FastSet::default(),
            0.5,
            f64::INFINITY,
        );
        // one copy merged with the other half into the square, the other copy kept
        assert_eq!(p.faces.len(), 2);
        let mut keys: Vec<Vec<u32>> = p.faces.iter().map(|f| vertex_key(f)).collect();
        keys.sort();
        assert_eq!(keys, vec![vec![0, 1, 2, 3], vec![0, 2, 3]]);
    }
}
