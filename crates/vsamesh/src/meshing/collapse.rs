//! The last-resort triangulation of a region: its input faces, simplified by half-edge
//! collapses down to its anchors.
//!
//! Where the discrete Voronoi dual of [`super::cdt`] will not become valid (scan regions whose
//! flooding cells stay ragged however many anchors are added), the region's own input faces are
//! a valid triangulation of it, and collapsing their edges one at a time keeps it valid if every
//! collapse is checked. Each triangle carries a *reference*: the sum of the area vectors of the
//! input faces it has absorbed — the surface it replaces, as in [`super::cdt`]. A collapse
//! `u → v` of a vertex that is not an anchor is made when
//! * `u` is inside the region, or on a boundary arc and `v` is its neighbour along that arc
//!   (arcs shrink toward their chord and never leave the region boundary);
//! * the link condition holds (the common neighbours of `u` and `v` are exactly the apexes of
//!   the triangles on `uv`), so the surface stays a manifold with the same boundary loops;
//! * the new fan around `v` replaces the old star of `u`: every triangle of it is non-degenerate
//!   and faces the star's total reference ([`super::validate::face_state`]) — on a crumpled
//!   scan the faces of a star can face every way, their sum is the orientation of the surface
//!   the fan replaces — and no new edge is one that another region uses.
//!
//! The fan's triangles then share the star's reference in proportion to their areas, so the
//! references always add up to the region's area vector. Shortest edges go
//! first (a lazy priority queue); when no collapse is possible any more, the vertices left over
//! become anchors (on an arc, they split it for both regions).
//!
//! Cost: O(R log R) for a region of R faces (vertex degrees bounded in practice).

use super::surface::{Surface, NONE};
use super::validate::{face_state, FaceState};
use super::FastMap;
use crate::geometry::{self, Vec3};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The simplified region.
#[derive(Debug, Clone, Default)]
pub(crate) struct Collapsed {
    /// Triangles over cut vertices, in the region's orientation.
    pub tris: Vec<[u32; 3]>,
    /// Reference area vector of each triangle.
    pub refs: Vec<Vec3>,
    /// Vertices left that are not anchors (they must become anchors).
    pub kept: Vec<u32>,
}

/// Simplifies the faces of patch `p` down to the vertices marked in `is_anchor` as far as the
/// rules allow (see the module documentation). `boundary` maps each boundary vertex of the patch
/// that is no anchor to its previous and next vertex along its loop; `pos` gives each cut
/// vertex's output position (anchors) or input position (others); `forbidden(a, b)` rejects
/// edges between cut vertices.
pub(crate) fn collapse_region(
    surf: &Surface,
    mut boundary: FastMap<u32, (u32, u32)>,
    p: usize,
    is_anchor: &[bool],
    pos: &dyn Fn(u32) -> Vec3,
    forbidden: &dyn Fn(u32, u32) -> bool,
) -> Collapsed {
    let faces = surf.faces_of(p);
    let mut tris: Vec<[u32; 3]> = faces
        .iter()
        .map(|&f| [0, 1, 2].map(|i| surf.cv[3 * f as usize + i]))
        .collect();
    let mut refs: Vec<Vec3> = tris
        .iter()
        .map(|t| {
            let q = t.map(|v| surf.pos[v as usize]);
            geometry::triangle_area_vector(q[0], q[1], q[2])
        })
        .collect();
    let mut alive = vec![true; tris.len()];
    // vertex → incident triangles
    let mut star: FastMap<u32, Vec<u32>> = FastMap::default();
    for (t, tri) in tris.iter().enumerate() {
        for &v in tri {
            star.entry(v).or_default().push(t as u32);
        }
    }
    let mut heap: BinaryHeap<Reverse<(u64, u32, u32)>> = BinaryHeap::new();
    let push_edges = |heap: &mut BinaryHeap<Reverse<(u64, u32, u32)>>, t: &[u32; 3]| {
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            let l = geometry::distance(pos(a), pos(b));
            heap.push(Reverse((l.to_bits(), a.min(b), a.max(b))));
        }
    };
    for t in &tris {
        push_edges(&mut heap, t);
    }
    let mut removed: FastMap<u32, ()> = FastMap::default();
    while let Some(Reverse((_, a, b))) = heap.pop() {
        if removed.contains_key(&a) || removed.contains_key(&b) {
            continue;
        }
        for (u, v) in [(a, b), (b, a)] {
            if is_anchor[u as usize] {
                continue;
            }
            let along = boundary.get(&u).copied();
            if let Some((prev, next)) = along {
                // a boundary vertex slides along its arc only
                if prev != v && next != v {
                    continue;
                }
            }
            if try_collapse(
                &mut tris, &mut refs, &mut alive, &mut star, u, v, pos, forbidden,
            ) {
                removed.insert(u, ());
                if let Some((prev, next)) = along {
                    // the arc now skips u
                    let other = if prev == v { next } else { prev };
                    for (x, y) in [(v, other), (other, v)] {
                        if let Some(e) = boundary.get_mut(&x) {
                            if e.0 == u {
                                e.0 = y;
                            }
                            if e.1 == u {
                                e.1 = y;
                            }
                        }
                    }
                }
                if let Some(sv) = star.get(&v) {
                    for &t in sv {
                        push_edges(&mut heap, &tris[t as usize]);
                    }
                }
                break;
            }
        }
    }
    let mut out = Collapsed::default();
    for (t, tri) in tris.iter().enumerate() {
        if alive[t] {
            out.tris.push(*tri);
            out.refs.push(refs[t]);
        }
    }
    let mut kept: Vec<u32> = out
        .tris
        .iter()
        .flatten()
        .copied()
        .filter(|&v| !is_anchor[v as usize])
        .collect();
    kept.sort_unstable();
    kept.dedup();
    out.kept = kept;
    out
}

/// Collapses `u` into `v` if the rules allow it; whether it did.
#[allow(clippy::too_many_arguments)]
fn try_collapse(
    tris: &mut [[u32; 3]],
    refs: &mut [Vec3],
    alive: &mut [bool],
    star: &mut FastMap<u32, Vec<u32>>,
    u: u32,
    v: u32,
    pos: &dyn Fn(u32) -> Vec3,
    forbidden: &dyn Fn(u32, u32) -> bool,
) -> bool {
    let (Some(su), Some(sv)) = (star.get(&u), star.get(&v)) else {
        return false;
    };
    let shared: Vec<u32> = su.iter().copied().filter(|t| sv.contains(t)).collect();
    if shared.is_empty() {
        return false;
    }
    // link condition: common neighbours = apexes of the triangles on uv
    let apexes: Vec<u32> = shared
        .iter()
        .map(|&t| {
            tris[t as usize]
                .iter()
                .copied()
                .find(|&w| w != u && w != v)
                .unwrap_or(NONE)
        })
        .collect();
    let neighbours = |s: &[u32], x: u32| {
        let mut n: Vec<u32> = s
            .iter()
            .flat_map(|&t| tris[t as usize])
            .filter(|&w| w != x)
            .collect();
        n.sort_unstable();
        n.dedup();
        n
    };
    let nu = neighbours(su, u);
    let nv = neighbours(sv, v);
    let common = nu.iter().filter(|w| nv.binary_search(w).is_ok()).count();
    if common != apexes.len() {
        return false;
    }
    // new edges must be free
    if nu
        .iter()
        .any(|&w| w != v && nv.binary_search(&w).is_err() && forbidden(v, w))
    {
        return false;
    }
    // the new fan around v replaces the whole star of u: each of its triangles must face the
    // star's total reference (on a crumpled scan the faces of the star may face every way; their
    // sum is the orientation of the surface the fan replaces)
    let total = su
        .iter()
        .fold([0.0; 3], |s, &t| geometry::add(s, refs[t as usize]));
    let mut areas = Vec::with_capacity(su.len());
    for &t in su {
        if shared.contains(&t) {
            continue;
        }
        let moved = tris[t as usize].map(|w| if w == u { v } else { w });
        let q = moved.map(pos);
        if face_state(&q, Some(total)) != FaceState::Ok {
            return false;
        }
        areas.push(geometry::norm(geometry::triangle_area_vector(
            q[0], q[1], q[2],
        )));
    }
    let area_sum: f64 = areas.iter().sum();
    if area_sum <= 0.0 {
        return false;
    }
    // apply: the fan shares the star's reference in proportion to area
    let su = su.clone();
    for &t in &shared {
        alive[t as usize] = false;
        for x in tris[t as usize] {
            if let Some(s) = star.get_mut(&x) {
                s.retain(|&y| y != t);
            }
        }
    }
    let mut moved = Vec::new();
    for &t in &su {
        if shared.contains(&t) {
            continue;
        }
        for w in tris[t as usize].iter_mut() {
            if *w == u {
                *w = v;
            }
        }
        refs[t as usize] = geometry::scale(total, areas[moved.len()] / area_sum);
        moved.push(t);
    }
    star.remove(&u);
    if let Some(s) = star.get_mut(&v) {
        s.extend(moved);
    }
    true
}
