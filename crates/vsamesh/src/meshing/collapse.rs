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
    boundary: &FastMap<u32, (u32, u32)>,
    p: usize,
    is_anchor: &[bool],
    pos: &dyn Fn(u32) -> Vec3,
    forbidden: &dyn Fn(u32, u32) -> bool,
) -> Collapsed {
    let faces = surf.faces_of(p);
    // local vertex numbering
    let mut verts: Vec<u32> = faces
        .iter()
        .flat_map(|&f| (0..3).map(move |i| surf.cv[3 * f as usize + i]))
        .collect();
    verts.sort_unstable();
    verts.dedup();
    let local = |v: u32| verts.binary_search(&v).map_or(NONE, |i| i as u32);
    let n = verts.len();
    let mut r = Region {
        tris: faces
            .iter()
            .map(|&f| [0, 1, 2].map(|i| local(surf.cv[3 * f as usize + i])))
            .collect(),
        refs: Vec::new(),
        alive: vec![true; faces.len()],
        star: vec![Vec::new(); n],
        pos: verts.iter().map(|&v| pos(v)).collect(),
        fixed: verts.iter().map(|&v| is_anchor[v as usize]).collect(),
        along: verts
            .iter()
            .map(|v| {
                boundary
                    .get(v)
                    .map_or([NONE; 2], |&(a, b)| [local(a), local(b)])
            })
            .collect(),
        mark: vec![0; n],
        stamp: 0,
    };
    r.refs = faces
        .iter()
        .map(|&f| {
            let q = [0, 1, 2].map(|i| surf.pos[surf.cv[3 * f as usize + i] as usize]);
            geometry::triangle_area_vector(q[0], q[1], q[2])
        })
        .collect();
    for (t, tri) in r.tris.iter().enumerate() {
        for &v in tri {
            r.star[v as usize].push(t as u32);
        }
    }
    let forbidden_local = |a: u32, b: u32| forbidden(verts[a as usize], verts[b as usize]);
    let mut heap: BinaryHeap<Reverse<(u64, u32, u32)>> = BinaryHeap::new();
    let push_edges = |heap: &mut BinaryHeap<Reverse<(u64, u32, u32)>>, r: &Region, t: usize| {
        let tri = r.tris[t];
        for i in 0..3 {
            let (a, b) = (tri[i], tri[(i + 1) % 3]);
            if a < b {
                let l = geometry::distance(r.pos[a as usize], r.pos[b as usize]);
                heap.push(Reverse((l.to_bits(), a, b)));
            }
        }
    };
    for t in 0..r.tris.len() {
        push_edges(&mut heap, &r, t);
    }
    // each interior edge was pushed from one side only when a < b: push the other orientation's
    // edges too (boundary edges appear once)
    for t in 0..r.tris.len() {
        let tri = r.tris[t];
        for i in 0..3 {
            let (a, b) = (tri[i], tri[(i + 1) % 3]);
            if a > b {
                let l = geometry::distance(r.pos[a as usize], r.pos[b as usize]);
                heap.push(Reverse((l.to_bits(), b, a)));
            }
        }
    }
    let mut removed = vec![false; n];
    while let Some(Reverse((_, a, b))) = heap.pop() {
        if removed[a as usize] || removed[b as usize] {
            continue;
        }
        for (u, v) in [(a, b), (b, a)] {
            if r.fixed[u as usize] {
                continue;
            }
            let along = r.along[u as usize];
            if along[0] != NONE && along[0] != v && along[1] != v {
                // a boundary vertex slides along its arc only
                continue;
            }
            if r.try_collapse(u, v, &forbidden_local) {
                removed[u as usize] = true;
                if along[0] != NONE {
                    // the arc now skips u
                    let other = if along[0] == v { along[1] } else { along[0] };
                    for (x, y) in [(v, other), (other, v)] {
                        for e in r.along[x as usize].iter_mut() {
                            if *e == u {
                                *e = y;
                            }
                        }
                    }
                }
                let sv = r.star[v as usize].clone();
                for t in sv {
                    push_edges(&mut heap, &r, t as usize);
                    let tri = r.tris[t as usize];
                    for i in 0..3 {
                        let (x, y) = (tri[i], tri[(i + 1) % 3]);
                        if x > y {
                            let l = geometry::distance(r.pos[x as usize], r.pos[y as usize]);
                            heap.push(Reverse((l.to_bits(), y, x)));
                        }
                    }
                }
                break;
            }
        }
    }
    let mut out = Collapsed::default();
    for (t, tri) in r.tris.iter().enumerate() {
        if r.alive[t] {
            out.tris.push(tri.map(|v| verts[v as usize]));
            out.refs.push(r.refs[t]);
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

/// The region being simplified, in local vertex numbers.
struct Region {
    tris: Vec<[u32; 3]>,
    refs: Vec<Vec3>,
    alive: Vec<bool>,
    /// Vertex → incident live triangles.
    star: Vec<Vec<u32>>,
    pos: Vec<Vec3>,
    /// Anchors (never removed).
    fixed: Vec<bool>,
    /// Boundary vertex → previous and next vertex along its loop ([`NONE`] inside).
    along: Vec<[u32; 2]>,
    /// Scratch marks for neighbour sets.
    mark: Vec<u32>,
    stamp: u32,
}

impl Region {
    /// Collapses `u` into `v` if the rules allow it; whether it did.
    fn try_collapse(&mut self, u: u32, v: u32, forbidden: &dyn Fn(u32, u32) -> bool) -> bool {
        let (su, sv) = (&self.star[u as usize], &self.star[v as usize]);
        let shared: Vec<u32> = su.iter().copied().filter(|t| sv.contains(t)).collect();
        if shared.is_empty() {
            return false;
        }
        // link condition: common neighbours = apexes of the triangles on uv
        self.stamp += 2;
        let (in_v, counted) = (self.stamp - 1, self.stamp);
        for &t in sv {
            for w in self.tris[t as usize] {
                self.mark[w as usize] = in_v;
            }
        }
        let mut common = 0;
        let mut new_edges = Vec::new();
        for &t in su {
            for w in self.tris[t as usize] {
                if w == u || w == v || self.mark[w as usize] == counted {
                    continue;
                }
                if self.mark[w as usize] == in_v {
                    common += 1;
                } else {
                    new_edges.push(w);
                }
                self.mark[w as usize] = counted;
            }
        }
        if common != shared.len() {
            return false;
        }
        // new edges must be free
        if new_edges.iter().any(|&w| forbidden(v, w)) {
            return false;
        }
        // the new fan around v replaces the whole star of u: each of its triangles must face
        // the star's total reference (on a crumpled scan the faces of the star may face every
        // way; their sum is the orientation of the surface the fan replaces)
        let total = su
            .iter()
            .fold([0.0; 3], |s, &t| geometry::add(s, self.refs[t as usize]));
        let mut areas = Vec::with_capacity(su.len());
        for &t in su {
            if shared.contains(&t) {
                continue;
            }
            let q = self.tris[t as usize].map(|w| self.pos[if w == u { v } else { w } as usize]);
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
        let su = std::mem::take(&mut self.star[u as usize]);
        for &t in &shared {
            self.alive[t as usize] = false;
            for x in self.tris[t as usize] {
                self.star[x as usize].retain(|&y| y != t);
            }
        }
        let mut i = 0;
        for &t in &su {
            if shared.contains(&t) {
                continue;
            }
            for w in self.tris[t as usize].iter_mut() {
                if *w == u {
                    *w = v;
                }
            }
            self.refs[t as usize] = geometry::scale(total, areas[i] / area_sum);
            i += 1;
            self.star[v as usize].push(t);
        }
        true
    }
}
