//! Discrete constrained Delaunay triangulation by flooding (paper §4, "Triangulation"), and the
//! reference orientation of its triangles.
//!
//! Every cut vertex gets the *colour* of its nearest anchor, as in a multi-source Dijkstra
//! with edge weight = edge length:
//! 1. **Boundary first.** The vertices of each chord's arc take the colour of the nearer of
//!    the chord's two anchors, measured along the arc (ties: the anchor at the arc end with the
//!    smaller vertex id, and lengths always summed from that end, so both copies of an arc agree
//!    bit for bit). This forces the chord into the triangulation: the arc is split into the two
//!    anchors' cells, so the faces along it see both colours.
//! 2. **Interiors.** A Dijkstra flood per patch, from the patch's boundary vertices (at their arc
//!    distances) and its interior anchors, colours the interior vertices. Interior vertices
//!    belong to one patch and boundary vertices are never relaxed, so no cell leaks across a
//!    region boundary, and the patches are flooded independently (in parallel).
//! 3. **Extraction.** Each input face whose three corners have three distinct colours gives the
//!    output triangle over those anchors, in the face's orientation (identical triangles from
//!    adjacent faces — a Voronoi vertex spread over several faces — are kept once).
//!
//! **Reference orientation** ([`references`]). Each output triangle replaces a piece of the
//! input surface: the piece bounded by three surface paths, one per triangle edge — for a chord,
//! its arc; for an interior edge `ab`, the shortest flooding path from `a` to `b` through the
//! boundary between their cells (down the Dijkstra trees from the cheapest input edge joining a
//! vertex of colour `a` to one of colour `b`). The area vector of *any* surface bounded by a
//! closed curve is `½ ∮ x × dx` (Stokes), so the piece's area vector is computed from the three
//! paths alone, whatever the piece looks like. A triangle is accepted only when its area vector
//! points the same way (positive dot product): it is then not inverted relative to the surface
//! it replaces. Interior paths are shared by the two triangles of an edge and run opposite ways,
//! so the references of a region's triangles add up exactly to the region's own area vector.
//!
//! The result is a discrete Voronoi diagram's dual; where it is not a valid triangulation of
//! the region the refinement takes over ([`super::refine`]).
//!
//! Cost: O(B) for the boundary (B boundary vertices), O(V log V) for the floods (binary heaps,
//! parallel over patches), O(F) for the extraction and the references.

use super::anchors::Loops;
use super::chords::Arcs;
use super::surface::{next, prev, Surface, NONE};
use super::{edge_key, FastMap};
use crate::geometry::{self, Vec3};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Colour (anchor id), distance to it and path toward it of every cut vertex.
#[derive(Debug)]
pub(crate) struct Coloring {
    /// Cut vertex → anchor id ([`NONE`] until coloured).
    pub color: Vec<u32>,
    /// Cut vertex → flooding distance to its anchor.
    pub dist: Vec<f64>,
    /// Cut vertex → previous vertex on its path to its anchor ([`NONE`] at anchors).
    pub pred: Vec<u32>,
}

clone_by_field!(Coloring { color, dist, pred });

/// The interior (non-boundary) vertices of every patch, numbered patch by patch.
#[derive(Debug)]
pub(crate) struct Interiors {
    /// Interior vertices grouped by patch.
    pub verts: Vec<u32>,
    /// Patch → `verts`, CSR offsets (`#patches + 1`).
    pub off: Vec<u32>,
    /// Cut vertex → its index in `verts`, or [`NONE`] for boundary vertices.
    pub local: Vec<u32>,
}

clone_by_field!(Interiors { verts, off, local });

impl Interiors {
    /// Interior vertices of patch `p`.
    pub fn of(&self, p: usize) -> &[u32] {
        &self.verts[self.off[p] as usize..self.off[p + 1] as usize]
    }

    /// Whether `v` lies inside a patch (on no region boundary).
    #[inline]
    pub fn is_interior(&self, v: u32) -> bool {
        self.local[v as usize] != NONE
    }
}

/// The interior vertices of every patch: those not on any loop.
pub(crate) fn interiors(surf: &Surface, loops: &Loops) -> Interiors {
    let nv = surf.num_vertices();
    let mut on_loop = vec![false; nv];
    for &h in &loops.he {
        on_loop[surf.from(h) as usize] = true;
    }
    let mut local = vec![NONE; nv];
    let mut verts = Vec::new();
    let mut off = vec![0u32];
    for p in 0..surf.num_patches() {
        let start = verts.len();
        for &f in surf.faces_of(p) {
            for i in 0..3 {
                let v = surf.cv[3 * f as usize + i];
                if !on_loop[v as usize] && local[v as usize] == NONE {
                    local[v as usize] = 0;
                    verts.push(v);
                }
            }
        }
        verts[start..].sort_unstable();
        for (i, &v) in verts[start..].iter().enumerate() {
            local[v as usize] = (start + i) as u32;
        }
        off.push(verts.len() as u32);
    }
    Interiors { verts, off, local }
}

/// The flooded colours of one patch's interior vertices, in [`Interiors::of`] order.
pub(crate) struct PatchFlood {
    color: Vec<u32>,
    dist: Vec<f64>,
    pred: Vec<u32>,
}

impl Coloring {
    /// Every vertex uncoloured.
    pub fn new(nv: usize) -> Self {
        Self {
            color: vec![NONE; nv],
            dist: vec![f64::INFINITY; nv],
            pred: vec![NONE; nv],
        }
    }

    /// Colours anchor `a` at cut vertex `v`.
    pub fn set_anchor(&mut self, v: u32, a: u32) {
        self.color[v as usize] = a;
        self.dist[v as usize] = 0.0;
        self.pred[v as usize] = NONE;
    }

    /// Colours the inner vertices of arc `a` (step 1); `anchor_id` maps cut vertices to anchors.
    /// The vertices whose colour or distance changed are appended to `changed`.
    #[allow(clippy::too_many_arguments)]
    pub fn color_arc(
        &mut self,
        surf: &Surface,
        loops: &Loops,
        arcs: &Arcs,
        a: usize,
        anchor_id: &[u32],
        cum: &mut Vec<f64>,
        changed: &mut Vec<u32>,
    ) {
        let len = arcs.len[a] as usize;
        if len < 2 {
            return;
        }
        let (u, w) = arcs.ends(surf, loops, a);
        // walk from the end with the smaller vertex id, whichever copy of the arc this is
        let rev = w < u;
        let vert = |t: usize| arcs.vertex(surf, loops, a, if rev { len - t } else { t });
        let (s, e) = if rev { (w, u) } else { (u, w) };
        cum.clear();
        cum.push(0.0);
        let mut prev_v = vert(0);
        for t in 1..=len {
            let v = vert(t);
            let last = cum[t - 1];
            cum.push(last + geometry::distance(surf.pos[prev_v as usize], surf.pos[v as usize]));
            prev_v = v;
        }
        let total = cum[len];
        let (cs, ce) = (anchor_id[s as usize], anchor_id[e as usize]);
        for (t, &c) in cum.iter().enumerate().take(len).skip(1) {
            let v = vert(t) as usize;
            let (ds, de) = (c, total - c);
            let (color, dist, pred) = if ds <= de {
                (cs, ds, vert(t - 1))
            } else {
                (ce, de, vert(t + 1))
            };
            if (self.color[v], self.dist[v], self.pred[v]) != (color, dist, pred) {
                self.color[v] = color;
                self.dist[v] = dist;
                self.pred[v] = pred;
                changed.push(v as u32);
            }
        }
    }

    /// Floods the interior vertices of patch `p` (step 2) from its boundary vertices (coloured
    /// already) and its interior anchors (`anchor_id[v] != NONE`). Pure: the result is stored
    /// with [`Coloring::store`], so patches can be flooded in parallel.
    pub fn flood_patch(
        &self,
        surf: &Surface,
        loops: &Loops,
        inner: &Interiors,
        anchor_id: &[u32],
        p: usize,
    ) -> PatchFlood {
        let verts = inner.of(p);
        let base = inner.off[p] as usize;
        let n = verts.len();
        let mut out = PatchFlood {
            color: vec![NONE; n],
            dist: vec![f64::INFINITY; n],
            pred: vec![NONE; n],
        };
        let mut heap: BinaryHeap<Reverse<(u64, u32)>> = BinaryHeap::new();
        for (i, &v) in verts.iter().enumerate() {
            let a = anchor_id[v as usize];
            if a != NONE {
                out.color[i] = a;
                out.dist[i] = 0.0;
                heap.push(Reverse((0, v)));
            }
        }
        for l in loops.patch_off[p] as usize..loops.patch_off[p + 1] as usize {
            for &h in loops.of(l) {
                let v = surf.from(h);
                if self.color[v as usize] != NONE {
                    // distances are ≥ 0, so their bit patterns order like the values
                    heap.push(Reverse((self.dist[v as usize].to_bits(), v)));
                }
            }
        }
        let p32 = p as u32;
        while let Some(Reverse((bits, v))) = heap.pop() {
            let d = f64::from_bits(bits);
            let li = inner.local[v as usize];
            let color = if li == NONE {
                self.color[v as usize]
            } else {
                let i = li as usize - base;
                if d > out.dist[i] {
                    continue;
                }
                out.color[i]
            };
            let pv = surf.pos[v as usize];
            for &c in surf.corners_of(v) {
                if surf.patch[(c / 3) as usize] != p32 {
                    continue;
                }
                for w in [surf.cv[next(c) as usize], surf.cv[prev(c) as usize]] {
                    let lw = inner.local[w as usize];
                    if lw == NONE || anchor_id[w as usize] != NONE {
                        continue;
                    }
                    let i = lw as usize - base;
                    let nd = d + geometry::distance(pv, surf.pos[w as usize]);
                    if nd < out.dist[i] {
                        out.dist[i] = nd;
                        out.color[i] = color;
                        out.pred[i] = v;
                        heap.push(Reverse((nd.to_bits(), w)));
                    }
                }
            }
        }
        for (i, &v) in verts.iter().enumerate() {
            if anchor_id[v as usize] != NONE {
                out.pred[i] = NONE;
            }
        }
        out
    }

    /// Updates the flood of patch `p` after anchors were added: the vertices `seeds` (new
    /// anchors, boundary vertices coloured anew) carry their new colours and distances already,
    /// which can only have decreased; a Dijkstra from them moves every interior vertex that is
    /// now closer to another anchor, or whose path runs through a vertex that changed colour.
    /// The cost is that of the cells that change, not of the patch. Pure, like
    /// [`Coloring::flood_patch`]: returns `(vertex, colour, distance, previous)` updates.
    pub fn reflood_patch(
        &self,
        surf: &Surface,
        inner: &Interiors,
        anchor_id: &[u32],
        p: usize,
        seeds: &[u32],
    ) -> Vec<(u32, u32, f64, u32)> {
        let mut overlay: FastMap<u32, (u32, f64, u32)> = FastMap::default();
        let get = |overlay: &FastMap<u32, (u32, f64, u32)>, v: u32| {
            overlay.get(&v).copied().unwrap_or((
                self.color[v as usize],
                self.dist[v as usize],
                self.pred[v as usize],
            ))
        };
        let mut heap: BinaryHeap<Reverse<(u64, u32)>> = seeds
            .iter()
            .filter(|&&v| self.color[v as usize] != NONE)
            .map(|&v| Reverse((self.dist[v as usize].to_bits(), v)))
            .collect();
        let p32 = p as u32;
        while let Some(Reverse((bits, v))) = heap.pop() {
            let d = f64::from_bits(bits);
            let (color, dv, _) = get(&overlay, v);
            if d > dv {
                continue;
            }
            let pv = surf.pos[v as usize];
            for &c in surf.corners_of(v) {
                if surf.patch[(c / 3) as usize] != p32 {
                    continue;
                }
                for w in [surf.cv[next(c) as usize], surf.cv[prev(c) as usize]] {
                    if !inner.is_interior(w) || anchor_id[w as usize] != NONE {
                        continue;
                    }
                    let nd = d + geometry::distance(pv, surf.pos[w as usize]);
                    let (wc, wd, wp) = get(&overlay, w);
                    if nd < wd || (wp == v && (wc, wd) != (color, nd)) {
                        overlay.insert(w, (color, nd, v));
                        heap.push(Reverse((nd.to_bits(), w)));
                    }
                }
            }
        }
        let mut out: Vec<(u32, u32, f64, u32)> = overlay
            .into_iter()
            .map(|(v, (c, d, pr))| (v, c, d, pr))
            .collect();
        out.sort_unstable_by_key(|e| e.0);
        out
    }

    /// Applies the updates of [`Coloring::reflood_patch`].
    pub fn store_updates(&mut self, updates: &[(u32, u32, f64, u32)]) {
        for &(v, c, d, pr) in updates {
            self.color[v as usize] = c;
            self.dist[v as usize] = d;
            self.pred[v as usize] = pr;
        }
    }

    /// Stores the flood of patch `p` ([`Coloring::flood_patch`]).
    pub fn store(&mut self, inner: &Interiors, p: usize, flood: PatchFlood) {
        for (i, &v) in inner.of(p).iter().enumerate() {
            self.color[v as usize] = flood.color[i];
            self.dist[v as usize] = flood.dist[i];
            self.pred[v as usize] = flood.pred[i];
        }
    }

    /// The output triangles of a patch (step 3): one per face with three distinct colours,
    /// identical oriented triangles once. `dual` gets one input face of each triangle.
    pub fn extract(&self, surf: &Surface, faces: &[u32], out: &mut Vec<[u32; 3]>) -> Vec<u32> {
        out.clear();
        let mut found: Vec<([u32; 3], u32)> = Vec::new();
        for &f in faces {
            let c = [0, 1, 2].map(|i| self.color[surf.cv[3 * f as usize + i] as usize]);
            if c[0] != c[1] && c[1] != c[2] && c[0] != c[2] && !c.contains(&NONE) {
                // rotate the smallest id first: equal keys are the same oriented triangle
                let r = if c[0] < c[1] && c[0] < c[2] {
                    c
                } else if c[1] < c[2] {
                    [c[1], c[2], c[0]]
                } else {
                    [c[2], c[0], c[1]]
                };
                found.push((r, f));
            }
        }
        found.sort_unstable();
        found.dedup_by_key(|x| x.0);
        out.extend(found.iter().map(|x| x.0));
        found.iter().map(|x| x.1).collect()
    }

    /// `½ Σ (u − o) × (v − o)` along the path from `v` down to its anchor.
    fn chain(&self, surf: &Surface, mut v: u32, o: Vec3) -> Vec3 {
        let mut s = [0.0; 3];
        let guard = self.pred.len();
        for _ in 0..guard {
            let u = self.pred[v as usize];
            if u == NONE {
                break;
            }
            let (pv, pu) = (
                geometry::sub(surf.pos[v as usize], o),
                geometry::sub(surf.pos[u as usize], o),
            );
            s = geometry::add(s, geometry::scale(geometry::cross(pv, pu), 0.5));
            v = u;
        }
        s
    }
}

/// Reference area vectors of the triangles `tris` of patch `p` (see the module documentation):
/// `#T` vectors, each the area vector of the input surface the triangle replaces. `anchor_cv`
/// maps anchors to cut vertices.
#[allow(clippy::too_many_arguments)]
pub(crate) fn references(
    surf: &Surface,
    loops: &Loops,
    arcs: &Arcs,
    coloring: &Coloring,
    anchor_id: &[u32],
    anchor_cv: &[u32],
    p: usize,
    tris: &[[u32; 3]],
) -> Vec<Vec3> {
    let faces = surf.faces_of(p);
    let Some(&f0) = faces.first() else {
        return Vec::new();
    };
    let o = surf.pos[surf.cv[3 * f0 as usize] as usize];
    let half = |u: u32, v: u32| {
        let (pu, pv) = (
            geometry::sub(surf.pos[u as usize], o),
            geometry::sub(surf.pos[v as usize], o),
        );
        geometry::scale(geometry::cross(pu, pv), 0.5)
    };
    // chords: the arcs, in the patch's direction
    let mut chord: FastMap<u64, Vec3> = FastMap::default();
    let (l0, l1) = (loops.patch_off[p] as usize, loops.patch_off[p + 1] as usize);
    for a in arcs.loop_off[l0] as usize..arcs.loop_off[l1] as usize {
        let mut s = [0.0; 3];
        for t in 0..arcs.len[a] as usize {
            let h = arcs.he(loops, a, t);
            s = geometry::add(s, half(surf.from(h), surf.to(h)));
        }
        let (u, w) = arcs.ends(surf, loops, a);
        let key = (u64::from(anchor_id[u as usize]) << 32) | u64::from(anchor_id[w as usize]);
        chord.insert(key, s);
    }
    // interior edges: the cheapest input edge between the two cells
    let mut crossing: FastMap<u64, (f64, u32, u32)> = FastMap::default();
    for &f in faces {
        for i in 0..3 {
            let (x, y) = (
                surf.cv[3 * f as usize + i],
                surf.cv[3 * f as usize + (i + 1) % 3],
            );
            let (cx, cy) = (coloring.color[x as usize], coloring.color[y as usize]);
            if cx == cy || cx == NONE || cy == NONE {
                continue;
            }
            let (x, y) = if cx < cy { (x, y) } else { (y, x) };
            let cost = coloring.dist[x as usize]
                + geometry::distance(surf.pos[x as usize], surf.pos[y as usize])
                + coloring.dist[y as usize];
            crossing
                .entry(edge_key(cx, cy))
                .and_modify(|e| {
                    if (cost, x, y) < *e {
                        *e = (cost, x, y);
                    }
                })
                .or_insert((cost, x, y));
        }
    }
    let mut interior: FastMap<u64, Vec3> = FastMap::default();
    // the path from anchor min(a, b) to anchor max(a, b)
    let mut path = |a: u32, b: u32| -> Vec3 {
        let key = edge_key(a, b);
        if let Some(&s) = interior.get(&key) {
            return s;
        }
        let s = match crossing.get(&key) {
            Some(&(_, x, y)) => geometry::add(
                geometry::sub(half(x, y), coloring.chain(surf, x, o)),
                coloring.chain(surf, y, o),
            ),
            None => {
                let (lo, hi) = (a.min(b), a.max(b));
                half(anchor_cv[lo as usize], anchor_cv[hi as usize])
            }
        };
        interior.insert(key, s);
        s
    };
    tris.iter()
        .map(|t| {
            let mut r = [0.0; 3];
            for i in 0..3 {
                let (a, b) = (t[i], t[(i + 1) % 3]);
                let fwd = (u64::from(a) << 32) | u64::from(b);
                let back = (u64::from(b) << 32) | u64::from(a);
                let s = if let Some(&s) = chord.get(&fwd) {
                    s
                } else if let Some(&s) = chord.get(&back) {
                    geometry::scale(s, -1.0)
                } else if a < b {
                    path(a, b)
                } else {
                    geometry::scale(path(a, b), -1.0)
                };
                r = geometry::add(r, s);
            }
            r
        })
        .collect()
}
