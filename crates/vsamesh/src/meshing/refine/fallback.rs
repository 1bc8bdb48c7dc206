//! Fallback triangulations of a region whose flood will not become valid: ear clipping of its
//! chord polygon in the proxy plane ([`planar`](super::planar)), simplification of its input
//! faces by checked edge collapses ([`collapse`](super::collapse)), a stale triangulation
//! updated with the anchors a neighbour added to its chords, and, last, the input faces
//! themselves (every vertex an anchor).

use super::collapse::{self, Collapsed};
use super::conflicts::Usage;
use super::{planar, Mesher, Triangulation};
use crate::geometry;
use crate::meshing::surface::NONE;
use crate::meshing::validate::{face_state, longest_edge, FaceState};
use crate::meshing::{edge_key, FastMap, FastSet};
impl Mesher<'_> {
    /// Use counts of the edges of patch `p`'s current triangles.
    pub(super) fn own_edges(&self, p: usize) -> FastMap<u64, u32> {
        let mut own: FastMap<u64, u32> = FastMap::default();
        for t in &self.tris[p] {
            for i in 0..3 {
                *own.entry(edge_key(t[i], t[(i + 1) % 3])).or_insert(0) += 1;
            }
        }
        own
    }

    /// Ear clipping of patch `p`'s chord polygon in its plane, avoiding the edges other regions
    /// use (`usage` less `p`'s own triangles); triangles, references (the proxy normal scaled by
    /// the triangle's area) and dual faces, or `None`.
    pub(super) fn planar(&self, p: usize, usage: &Usage) -> Option<Triangulation> {
        let r = &self.regions[p];
        let own = self.own_edges(p);
        let forbidden = |a: u32, b: u32| {
            let k = edge_key(a, b);
            !r.chord_keys.contains(&k)
                && usage.edges.get(&k).copied().unwrap_or(0) > own.get(&k).copied().unwrap_or(0)
        };
        let loops: Vec<&[u32]> = r.loops.iter().map(|l| l.as_slice()).collect();
        let t = planar::triangulate(&loops, &self.anchors.pos, r.normal, &forbidden).ok()?;
        let refs = t
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| self.anchors.pos[v as usize]);
                let area = geometry::norm(geometry::triangle_area_vector(a, b, c));
                geometry::scale(r.normal, area)
            })
            .collect();
        let n = t.len();
        Some((t, refs, vec![NONE; n]))
    }

    /// Patch `p` simplified from its input faces ([`collapse::collapse_region`]), avoiding the
    /// edges other regions use.
    pub(super) fn collapse(&self, p: usize, usage: &Usage) -> Collapsed {
        let (surf, loops) = (self.surf, self.loops);
        let mut boundary: FastMap<u32, (u32, u32)> = FastMap::default();
        for l in loops.patch_off[p] as usize..loops.patch_off[p + 1] as usize {
            let hes = loops.of(l);
            let n = hes.len();
            for i in 0..n {
                let v = surf.from(hes[i]);
                if !self.is_anchor[v as usize] {
                    boundary.insert(v, (surf.from(hes[(i + n - 1) % n]), surf.to(hes[i])));
                }
            }
        }
        let r = &self.regions[p];
        let own = self.own_edges(p);
        let id = &self.anchors.id;
        let forbidden = |a: u32, b: u32| {
            let (ia, ib) = (id[a as usize], id[b as usize]);
            if ia == NONE || ib == NONE {
                return false;
            }
            let k = edge_key(ia, ib);
            !r.chord_keys.contains(&k)
                && usage.edges.get(&k).copied().unwrap_or(0) > own.get(&k).copied().unwrap_or(0)
        };
        let pos = |v: u32| {
            let a = id[v as usize];
            if a == NONE {
                surf.pos[v as usize]
            } else {
                self.anchors.pos[a as usize]
            }
        };
        collapse::collapse_region(surf, &boundary, p, &self.is_anchor, &pos, &forbidden)
    }

    /// Patch `p`'s current triangulation with the anchors its chords gained since it was made
    /// (a neighbour split a shared arc): every triangle on a former chord becomes a fan from its
    /// apex over the new chords, sharing its reference in proportion to area. `None` if a
    /// former chord cannot be followed or a fan triangle would be degenerate or flipped.
    pub(super) fn insert_anchors(&self, p: usize) -> Option<Triangulation> {
        let r = &self.regions[p];
        let chords: FastSet<u64> = r
            .chords
            .iter()
            .map(|&(a, b)| (u64::from(a) << 32) | u64::from(b))
            .collect();
        let mut next: FastMap<u32, Vec<u32>> = FastMap::default();
        for &(a, b) in &r.chords {
            next.entry(a).or_default().push(b);
        }
        let mut tris = self.tris[p].clone();
        if tris.is_empty() {
            return None;
        }
        let directed: FastSet<u64> = tris
            .iter()
            .flat_map(|t| (0..3).map(move |i| (u64::from(t[i]) << 32) | u64::from(t[(i + 1) % 3])))
            .collect();
        // the former chords: boundary edges of the triangulation that are chords no more (the
        // fans' own edges never are)
        let mut stale_edges: FastSet<u64> = directed
            .iter()
            .copied()
            .filter(|&k| !directed.contains(&k.rotate_left(32)) && !chords.contains(&k))
            .collect();
        let mut refs = self.refs[p].clone();
        let pos = &self.anchors.pos;
        let mut changed = false;
        let mut t = 0;
        while t < tris.len() {
            let tri = tris[t];
            let stale = (0..3).find(|&i| {
                let fwd = (u64::from(tri[i]) << 32) | u64::from(tri[(i + 1) % 3]);
                stale_edges.remove(&fwd)
            });
            let Some(i) = stale else {
                t += 1;
                continue;
            };
            let (a, b, c) = (tri[i], tri[(i + 1) % 3], tri[(i + 2) % 3]);
            // follow the chords from a to b
            let mut path = vec![a];
            let mut x = a;
            while x != b {
                let step = next.get(&x)?.iter().copied().find(|&y| {
                    y == b || (pos[y as usize] != pos[b as usize] && !path.contains(&y))
                })?;
                path.push(step);
                x = step;
                if path.len() > r.chords.len() + 1 {
                    return None;
                }
            }
            if path.len() < 3 {
                return None;
            }
            let fan: Vec<[u32; 3]> = path.windows(2).map(|w| [w[0], w[1], c]).collect();
            let areas: Vec<f64> = fan
                .iter()
                .map(|f| {
                    let q = f.map(|v| pos[v as usize]);
                    geometry::norm(geometry::triangle_area_vector(q[0], q[1], q[2]))
                })
                .collect();
            let total: f64 = areas.iter().sum();
            if total <= 0.0 {
                return None;
            }
            let reference = refs[t];
            for (f, &ar) in fan.iter().zip(&areas) {
                let share = geometry::scale(reference, ar / total);
                if face_state(&f.map(|v| pos[v as usize]), Some(share)) != FaceState::Ok {
                    return None;
                }
            }
            tris[t] = fan[0];
            refs[t] = geometry::scale(reference, areas[0] / total);
            for (f, &ar) in fan.iter().zip(&areas).skip(1) {
                tris.push(*f);
                refs.push(geometry::scale(reference, ar / total));
            }
            changed = true;
        }
        if !changed {
            return None;
        }
        let n = tris.len();
        Some((tris, refs, vec![NONE; n]))
    }

    /// Makes every vertex of patch `p` an anchor pinned at its input position (the last
    /// resort: the input faces are then their own triangulation). A vertex in the middle of a
    /// zero-area face (inside the region or on its boundary) stays out unless it is an anchor
    /// already, so that face collapses instead of giving a zero-area triangle.
    /// Returns the anchors already there that moved back to their vertex.
    pub(super) fn explode(&mut self, p: usize, new_anchors: &mut Vec<u32>) -> Vec<u32> {
        let surf = self.surf;
        let mut skip: FastSet<u32> = FastSet::default();
        for &f in surf.faces_of(p) {
            let c = [0, 1, 2].map(|i| surf.cv[3 * f as usize + i]);
            let q = c.map(|v| surf.pos[v as usize]);
            if face_state(&q, None) == FaceState::Degenerate {
                // the corner opposite the longest edge
                let i = (longest_edge(&q) + 2) % 3;
                if !self.is_anchor[c[i] as usize] {
                    skip.insert(c[i]);
                }
            }
        }
        for &f in surf.faces_of(p) {
            for i in 0..3 {
                let v = surf.cv[3 * f as usize + i];
                if !skip.contains(&v) {
                    self.pinned[v as usize] = true;
                    new_anchors.push(v);
                }
            }
        }
        // anchors already there move back to their vertex too
        let mut moved = Vec::new();
        for &f in surf.faces_of(p) {
            for i in 0..3 {
                let v = surf.cv[3 * f as usize + i];
                let a = self.anchors.id[v as usize];
                if a != NONE && self.place(a) {
                    moved.push(a);
                }
            }
        }
        moved
    }
}
