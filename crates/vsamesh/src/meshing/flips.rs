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

use super::validate::{face_state, FaceState};
use super::{edge_key, FastMap, FastSet};
use crate::geometry::{self, Vec3};

/// Flip budget per triangle.
pub const MAX_FLIPS_PER_TRIANGLE: usize = 8;

#[inline]
fn directed(a: u32, b: u32) -> u64 {
    (u64::from(a) << 32) | u64::from(b)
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
