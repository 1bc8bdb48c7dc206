//! Local edge flips (paper §4, end of "Triangulation"): swap interior edges where that makes
//! the two triangles more compact.
//!
//! For each edge inside a region (never a chord) shared by triangles `abc` and `bad`, the flip
//! to `cd` is made when the smaller compactness `4√3 · area / Σ edge²` (1 for an equilateral
//! triangle) of the pair strictly increases, `cd` is not already an edge anywhere (no duplicate
//! edge, hence no duplicate triangle), and both new triangles are non-degenerate and face the
//! pair's reference — the sum of the two triangles' references, the area vector of the surface
//! the pair replaces (`cdt`, `validate::face_state`); each new triangle then
//! takes half of it. Edges around a flip are queued again. Each flip
//! raises the sorted vector of compactness values lexicographically, so the pass terminates; a
//! cap of [`MAX_FLIPS_PER_TRIANGLE`] flips per triangle guards against rounding cycles.
//!
//! Cost: O(T) expected for T triangles (hash map of directed edges, work queue).

use super::validate::{face_state, longest_edge, FaceState};
use super::{edge_key, FastMap, FastSet};
use crate::geometry::{self, Vec3};

/// Flip budget per triangle.
pub const MAX_FLIPS_PER_TRIANGLE: usize = 8;

#[inline]
fn directed(a: u32, b: u32) -> u64 {
    (u64::from(a) << 32) | u64::from(b)
}

/// Distance between the segments `ab` and `cd` (`None` if not finite), by alternating
/// closest points (a few steps suffice for the near-crossing diagonals of a flip; an upper
/// bound otherwise, which only makes the test stricter).
fn segment_distance(a: Vec3, b: Vec3, c: Vec3, d: Vec3) -> Option<f64> {
    use crate::eval::distance::closest_point_on_segment;
    let mut p = geometry::scale(geometry::add(a, b), 0.5);
    let mut q = closest_point_on_segment(p, c, d);
    for _ in 0..8 {
        p = closest_point_on_segment(q, a, b);
        q = closest_point_on_segment(p, c, d);
    }
    let g = geometry::distance(p, q);
    g.is_finite().then_some(g)
}

/// Compactness `4√3 · area / (l₁² + l₂² + l₃²)` of a triangle, in `[0, 1]`.
pub(crate) fn compactness(a: Vec3, b: Vec3, c: Vec3) -> f64 {
    let area = geometry::norm(geometry::triangle_area_vector(a, b, c));
    let s = geometry::norm2(geometry::sub(b, a))
        + geometry::norm2(geometry::sub(c, b))
        + geometry::norm2(geometry::sub(a, c));
    if s > 0.0 {
        4.0 * 3f64.sqrt() * area / s
    } else {
        0.0
    }
}

/// Runs the flip pass over `tris` (anchor ids), whose regions are `patch` and reference area
/// vectors `refs` (updated); `chords` are the undirected chord keys. Returns the number of flips.
pub(crate) fn flip_pass(
    tris: &mut [[u32; 3]],
    patch: &[u32],
    refs: &mut [Vec3],
    pos: &[Vec3],
    chords: &FastSet<u64>,
    max_gap: f64,
) -> usize {
    let mut map: FastMap<u64, (u32, u8)> = FastMap::default();
    map.reserve(3 * tris.len());
    for (t, tri) in tris.iter().enumerate() {
        for i in 0..3 {
            map.insert(directed(tri[i], tri[(i + 1) % 3]), (t as u32, i as u8));
        }
    }
    let mut undirected: FastSet<u64> = map
        .keys()
        .map(|&k| edge_key((k >> 32) as u32, k as u32))
        .collect();
    let mut queue: Vec<u64> = undirected
        .iter()
        .copied()
        .filter(|k| !chords.contains(k))
        .collect();
    queue.sort_unstable_by(|a, b| b.cmp(a));
    let budget = MAX_FLIPS_PER_TRIANGLE * tris.len();
    let mut flips = 0;
    while let Some(key) = queue.pop() {
        if flips >= budget {
            break;
        }
        let (a, b) = ((key >> 32) as u32, key as u32);
        let (Some(&(t1, i1)), Some(&(t2, i2))) =
            (map.get(&directed(a, b)), map.get(&directed(b, a)))
        else {
            continue;
        };
        if patch[t1 as usize] != patch[t2 as usize] || chords.contains(&key) {
            continue;
        }
        let c = tris[t1 as usize][(i1 as usize + 2) % 3];
        let d = tris[t2 as usize][(i2 as usize + 2) % 3];
        if c == d || undirected.contains(&edge_key(c, d)) {
            continue;
        }
        let n = geometry::add(refs[t1 as usize], refs[t2 as usize]);
        let [pa, pb, pc, pd] = [a, b, c, d].map(|v| pos[v as usize]);
        // the flip moves the surface by up to the distance between the two diagonals
        if max_gap.is_finite() && segment_distance(pa, pb, pc, pd).is_none_or(|g| g > max_gap) {
            continue;
        }
        let old = compactness(pa, pb, pc).min(compactness(pb, pa, pd));
        let new = compactness(pc, pa, pd).min(compactness(pc, pd, pb));
        if new <= old * (1.0 + 1e-9) + 1e-12 {
            continue;
        }
        if face_state(&[pc, pa, pd], Some(n)) != FaceState::Ok
            || face_state(&[pc, pd, pb], Some(n)) != FaceState::Ok
        {
            continue;
        }
        // apply: t1 = cad, t2 = cdb
        map.remove(&directed(a, b));
        map.remove(&directed(b, a));
        undirected.remove(&key);
        undirected.insert(edge_key(c, d));
        tris[t1 as usize] = [c, a, d];
        tris[t2 as usize] = [c, d, b];
        refs[t1 as usize] = geometry::scale(n, 0.5);
        refs[t2 as usize] = geometry::scale(n, 0.5);
        for t in [t1, t2] {
            let tri = tris[t as usize];
            for i in 0..3 {
                map.insert(directed(tri[i], tri[(i + 1) % 3]), (t, i as u8));
            }
        }
        flips += 1;
        for (u, v) in [(a, c), (c, b), (b, d), (d, a)] {
            let k = edge_key(u, v);
            if !chords.contains(&k) {
                queue.push(k);
            }
        }
    }
    flips
}

/// Removes zero-area triangles (three collinear anchors: a zero-area input face whose corners
/// all became anchors, or anchors projected onto one line) by flipping each one's longest edge
/// `ab` with the triangle `bax` across it: `abm` + `bax` → `axm` + `xbm`, when `mx` is not an
/// edge yet and both new triangles are non-degenerate and face the pair's reference. Chords may
/// be flipped here (validity before region boundaries): both new triangles join the region of
/// the non-degenerate one, and `chords` loses `ab` and gains `am` and `bm` when those now
/// separate two regions. Returns the number of flips; zero-area triangles left are for the
/// validator to report. A zero-area triangle whose longest edge is on the boundary is
/// removed instead: the boundary then runs through its third corner, which lies on that edge
/// (unless that corner is on the boundary already: a surface pinched there keeps the face).
pub(crate) fn flip_flat(
    tris: &mut Vec<[u32; 3]>,
    patch: &mut Vec<u32>,
    refs: &mut Vec<Vec3>,
    pos: &[Vec3],
    chords: &mut FastSet<u64>,
) -> usize {
    let flat =
        |t: &[u32; 3]| face_state(&t.map(|v| pos[v as usize]), None) == FaceState::Degenerate;
    if !tris.iter().any(flat) {
        return 0;
    }
    let mut map: FastMap<u64, (u32, u8)> = FastMap::default();
    map.reserve(3 * tris.len());
    for (t, tri) in tris.iter().enumerate() {
        for i in 0..3 {
            map.insert(directed(tri[i], tri[(i + 1) % 3]), (t as u32, i as u8));
        }
    }
    // boundary edges (directed edges without their twin) at each vertex
    let mut on_boundary: FastMap<u32, u32> = FastMap::default();
    for &k in map.keys() {
        if !map.contains_key(&k.rotate_left(32)) {
            for v in [(k >> 32) as u32, k as u32] {
                *on_boundary.entry(v).or_insert(0) += 1;
            }
        }
    }
    let mut flips = 0;
    let mut removed = vec![false; tris.len()];
    // a flip can make a neighbour's flip possible: a few sweeps
    for _ in 0..3 {
        let before = flips;
        for t in 0..tris.len() {
            let tri = tris[t];
            if removed[t] || !flat(&tri) {
                continue;
            }
            let q = tri.map(|v| pos[v as usize]);
            let i = longest_edge(&q);
            let (a, b, m) = (tri[i], tri[(i + 1) % 3], tri[(i + 2) % 3]);
            let Some(&(s, j)) = map.get(&directed(b, a)) else {
                // on the boundary: drop it, its other two edges become boundary (or chords),
                // unless `m` is on the boundary already (the output would pinch there)
                let twinless = |u: u32, v: u32| !map.contains_key(&directed(v, u));
                let own = usize::from(twinless(b, m)) + usize::from(twinless(m, a));
                // (an ear at `m` — one of its edges there on the boundary — is fine)
                if own == 0 && on_boundary.get(&m).copied().unwrap_or(0) > 0 {
                    continue;
                }
                for (u, v) in [(a, b), (b, m), (m, a)] {
                    let delta = if twinless(u, v) { -1 } else { 1 };
                    for w in [u, v] {
                        let c = on_boundary.entry(w).or_insert(0);
                        *c = c.saturating_add_signed(delta);
                    }
                }
                removed[t] = true;
                for e in 0..3 {
                    map.remove(&directed(tri[e], tri[(e + 1) % 3]));
                }
                chords.remove(&edge_key(a, b));
                for (u, v) in [(b, m), (m, a)] {
                    if map.contains_key(&directed(v, u)) {
                        chords.insert(edge_key(u, v));
                    }
                }
                flips += 1;
                continue;
            };
            let s = s as usize;
            let x = tris[s][(j as usize + 2) % 3];
            if x == m
                || map.contains_key(&directed(m, x))
                || map.contains_key(&directed(x, m))
                || flat(&tris[s])
            {
                continue;
            }
            let (n1, n2) = ([a, x, m], [x, b, m]);
            let reference = geometry::add(refs[t], refs[s]);
            let ok = [n1, n2]
                .iter()
                .all(|n| face_state(&n.map(|v| pos[v as usize]), Some(reference)) == FaceState::Ok);
            if !ok {
                continue;
            }
            for old in [tri, tris[s]] {
                for e in 0..3 {
                    map.remove(&directed(old[e], old[(e + 1) % 3]));
                }
            }
            tris[t] = n1;
            tris[s] = n2;
            for (tri, k) in [(n1, t), (n2, s)] {
                for e in 0..3 {
                    map.insert(directed(tri[e], tri[(e + 1) % 3]), (k as u32, e as u8));
                }
            }
            let (pt, ps) = (patch[t], patch[s]);
            patch[t] = ps;
            refs[t] = geometry::scale(reference, 0.5);
            refs[s] = refs[t];
            if pt != ps {
                chords.remove(&edge_key(a, b));
            }
            // edges of the pair's outline now between two regions are chords
            for (u, v) in [(m, a), (b, m), (a, x), (x, b)] {
                let other = map.get(&directed(v, u)).map(|&(o, _)| patch[o as usize]);
                if other.is_some_and(|o| o != ps) {
                    chords.insert(edge_key(u, v));
                } else {
                    chords.remove(&edge_key(u, v));
                }
            }
            flips += 1;
        }
        if flips == before {
            break;
        }
    }
    if removed.iter().any(|&r| r) {
        let mut keep = removed.iter().map(|&r| !r);
        tris.retain(|_| keep.next().unwrap_or(true));
        let mut keep = removed.iter().map(|&r| !r);
        patch.retain(|_| keep.next().unwrap_or(true));
        let mut keep = removed.iter().map(|&r| !r);
        refs.retain(|_| keep.next().unwrap_or(true));
    }
    flips
}
