//! The fix of one refinement round: for every failing region, the anchors its first defect
//! asks for (or a fallback triangulation), then the new anchors applied — arcs split, cells
//! re-coloured, the regions to re-flood and re-check collected.

use super::check::{check_region, Defect, Failure};
use super::collapse::Collapsed;
use super::conflicts::Usage;
use super::{Mesher, Mode, EXPLODE_AFTER, PLANAR_AFTER, SAMPLE_AFTER};
use crate::geometry;
use crate::meshing::chords;
use crate::meshing::surface::NONE;
use crate::meshing::validate::{face_state, FaceState};
use crate::meshing::{edge_key, FastMap, FastSet};
use rayon::prelude::*;
impl Mesher<'_> {
    /// Decides and applies the fixes of one round for the `failing` patches (ascending).
    /// Returns the patches to re-triangulate, the anchors that moved, and the patches just
    /// collapsed (triangulated already: to check only).
    pub(super) fn fix(
        &mut self,
        failing: &[usize],
        usage: &Usage,
    ) -> (Vec<usize>, Vec<u32>, Vec<usize>) {
        let mut new_anchors: Vec<u32> = Vec::new();
        let mut pins: Vec<u32> = Vec::new();
        let mut reflood: Vec<usize> = Vec::new();
        let mut planar_done: Vec<usize> = Vec::new();
        let mut collapsed: Vec<(usize, Collapsed)> = Vec::new();
        let mut fresh: Vec<usize> = Vec::new();
        let mut moved = Vec::new();
        let mut to_collapse: Vec<usize> = Vec::new();
        let mut inserted: Vec<usize> = Vec::new();
        let mut required: FastSet<u32> = FastSet::default();
        for &p in failing {
            self.fails[p] = self.fails[p].saturating_add(1);
            self.refined[p] = true;
            if self.collapses[p] >= EXPLODE_AFTER && self.mode[p] != Mode::Exploded {
                moved.extend(self.explode(p, &mut new_anchors));
                self.mode[p] = Mode::Exploded;
                self.counts.exploded_regions += 1;
                reflood.push(p);
                continue;
            }
            if self.fails[p] >= PLANAR_AFTER && self.mode[p] == Mode::Flood {
                if let Some((t, r, d)) = self.planar(p, usage) {
                    let region = &self.regions[p];
                    if let Ok(h) =
                        check_region(&t, &r, &region.chords, region.euler, &self.anchors.pos)
                    {
                        self.handles[p] = h;
                        self.tris[p] = t;
                        self.refs[p] = r;
                        self.dual[p] = d;
                        self.mode[p] = Mode::Planar;
                        self.status[p] = None;
                        planar_done.push(p);
                        continue;
                    }
                }
            }
            if (self.fails[p] >= PLANAR_AFTER || self.mode[p] == Mode::Planar)
                && self.mode[p] != Mode::Exploded
            {
                // the flood will not do, or the planar triangulation went stale (a neighbour
                // changed): simplify the input faces instead
                // (a boundary changed by a neighbour does not count against the collapse)
                let stale = self.mode[p] == Mode::Collapsed
                    && self.status[p]
                        .as_ref()
                        .is_some_and(|f| matches!(f.defect, Defect::Boundary | Defect::Empty));
                if stale {
                    if let Some((t, r, d)) = self.insert_anchors(p) {
                        self.tris[p] = t;
                        self.refs[p] = r;
                        self.dual[p] = d;
                        inserted.push(p);
                        continue;
                    }
                } else {
                    self.collapses[p] += 1;
                }
                if self.mode[p] != Mode::Collapsed {
                    self.mode[p] = Mode::Collapsed;
                    self.counts.collapsed_regions += 1;
                }
                // its anchors stay at their vertices, like the input faces around them
                self.pin_region(p, &mut moved);
                to_collapse.push(p);
                continue;
            }
            let Some(failure) = self.status[p].clone() else {
                continue;
            };
            let before = (new_anchors.len(), pins.len());
            self.fix_region(p, &failure, usage, &mut new_anchors, &mut pins);
            if (new_anchors.len(), pins.len()) == before && failure.defect != Defect::Conflict {
                // nothing left to refine: go straight to the next fallback
                self.fails[p] = self.fails[p].max(PLANAR_AFTER - 1);
            }
        }
        self.counts.planar_regions += planar_done.len();

        // collapses: computed in parallel against this round's usage, then taken in order; one
        // that reuses an edge an earlier one of this round introduced is redone against it
        let this = &*self;
        let results: Vec<Collapsed> = to_collapse
            .par_iter()
            .map(|&p| this.collapse(p, usage))
            .collect();
        let mut local: Option<Usage> = None;
        let mut added: FastSet<u64> = FastSet::default();
        for (&p, mut c) in to_collapse.iter().zip(results) {
            let id = &self.anchors.id;
            let edges = |c: &Collapsed| -> Vec<u64> {
                c.tris
                    .iter()
                    .flat_map(|t| (0..3).map(move |i| (t[i], t[(i + 1) % 3])))
                    .filter_map(|(a, b)| {
                        let (a, b) = (id[a as usize], id[b as usize]);
                        (a != NONE && b != NONE).then(|| edge_key(a, b))
                    })
                    .collect()
            };
            let chords = &self.regions[p].chord_keys;
            if let Some(l) = &local {
                if edges(&c)
                    .iter()
                    .any(|k| added.contains(k) && !chords.contains(k))
                {
                    c = self.collapse(p, l);
                }
            }
            let l = local.get_or_insert_with(|| usage.clone());
            for t in &self.tris[p] {
                for i in 0..3 {
                    if let Some(n) = l.edges.get_mut(&edge_key(t[i], t[(i + 1) % 3])) {
                        *n = n.saturating_sub(1);
                    }
                }
            }
            for k in edges(&c) {
                *l.edges.entry(k).or_insert(0) += 1;
                added.insert(k);
            }
            for &v in &c.kept {
                self.pinned[v as usize] = true;
            }
            new_anchors.extend_from_slice(&c.kept);
            required.extend(c.kept.iter().copied());
            collapsed.push((p, c));
        }

        // pins (vertices that are no anchor yet are placed at their vertex when they become one)
        for v in pins {
            if !self.pinned[v as usize] {
                self.pinned[v as usize] = true;
                let a = self.anchors.id[v as usize];
                if a != NONE {
                    self.counts.pinned_anchors += 1;
                    if self.place(a) {
                        moved.push(a);
                    }
                }
            }
        }
        let on_arcs = self.insert_new(&mut new_anchors, &required, &mut reflood, &mut moved);
        fresh.extend(inserted);
        // the collapsed patches take their new triangulations as they are (rechecked)
        for (p, c) in collapsed {
            self.tris[p] = c
                .tris
                .iter()
                .map(|t| t.map(|v| self.anchors.id[v as usize]))
                .collect();
            self.dual[p] = vec![NONE; c.tris.len()];
            self.refs[p] = c.refs;
            reflood.push(p);
            fresh.push(p);
        }
        reflood.sort_unstable();
        reflood.dedup();
        fresh.sort_unstable();
        // chords and arc colours of the patches whose loops gained anchors
        if on_arcs {
            self.update_chords(&reflood);
        }
        reflood.retain(|p| fresh.binary_search(p).is_err());
        (reflood, moved, fresh)
    }

    /// Chooses the anchors to add (`new_anchors`, cut vertices) or pin (`pins`) for patch `p`
    /// failing with `failure` (see the module documentation).
    pub(super) fn fix_region(
        &self,
        p: usize,
        failure: &Failure,
        usage: &Usage,
        new_anchors: &mut Vec<u32>,
        pins: &mut Vec<u32>,
    ) {
        let before = new_anchors.len();
        if matches!(failure.defect, Defect::Degenerate | Defect::Flipped) {
            // displaced anchors to blame come first: pinning them adds nothing
            let n = pins.len();
            for &t in &failure.tris {
                self.pin_displaced(p, t as usize, pins);
            }
            if pins.len() > n {
                return;
            }
        }
        match failure.defect {
            Defect::Degenerate | Defect::Flipped => {
                for &t in &failure.tris {
                    self.fix_triangle(p, t as usize, new_anchors);
                }
            }
            Defect::Edge | Defect::Duplicate | Defect::Vertex => {
                new_anchors.extend(
                    failure
                        .tris
                        .iter()
                        .filter_map(|&t| self.dual_vertex(p, t as usize)),
                );
            }
            Defect::Conflict => {
                if let Some(&t) = failure.tris.first() {
                    self.fix_conflict(p, t as usize, usage, new_anchors);
                }
                return;
            }
            Defect::Topology => {
                if let Some(v) = self.link_components(p) {
                    new_anchors.push(v);
                }
            }
            Defect::Empty | Defect::Boundary => {}
        }
        if new_anchors.len() == before && pins.is_empty() {
            if self.fails[p] >= SAMPLE_AFTER {
                new_anchors.extend(self.cell_farthest(p));
            } else if let Some(v) = self.farthest(p) {
                new_anchors.push(v);
            }
        }
    }

    /// For every cell of patch `p` reaching at least half as far as the farthest one, its
    /// vertex farthest from its anchor (not an anchor, interior if possible): one step of
    /// farthest-point sampling for all large cells at once, which about halves the sampling
    /// radius of the region.
    pub(super) fn cell_farthest(&self, p: usize) -> Vec<u32> {
        let (surf, col) = (self.surf, &self.coloring);
        let mut best: FastMap<u32, (bool, f64, u32)> = FastMap::default();
        let mut top: f64 = 0.0;
        for &f in surf.faces_of(p) {
            for i in 0..3 {
                let v = surf.cv[3 * f as usize + i];
                let (c, d) = (col.color[v as usize], col.dist[v as usize]);
                if self.is_anchor[v as usize] || c == NONE || !d.is_finite() {
                    continue;
                }
                top = top.max(d);
                let key = (self.inner.is_interior(v), d, v);
                let e = best.entry(c).or_insert(key);
                if (key.0, key.1, std::cmp::Reverse(key.2)) > (e.0, e.1, std::cmp::Reverse(e.2)) {
                    *e = key;
                }
            }
        }
        let mut out: Vec<u32> = best
            .values()
            .filter(|b| b.1 >= 0.5 * top)
            .map(|b| b.2)
            .collect();
        out.sort_unstable();
        out
    }

    /// Pins the displaced anchors of triangle `t` of patch `p` if the triangle is fine at the
    /// anchors' input positions.
    pub(super) fn pin_displaced(&self, p: usize, t: usize, pins: &mut Vec<u32>) {
        let tri = self.tris[p][t];
        let input = tri.map(|a| self.surf.pos[self.anchors.cv[a as usize] as usize]);
        let displaced = tri
            .iter()
            .filter(|&&a| self.anchors.shift[a as usize] > 0.0);
        if face_state(&input, Some(self.refs[p][t])) == FaceState::Ok {
            pins.extend(displaced.map(|&a| self.anchors.cv[a as usize]));
        }
    }

    /// The fix for an inverted or zero-area triangle `t` of patch `p` that its anchors'
    /// displacement does not explain.
    pub(super) fn fix_triangle(&self, p: usize, t: usize, new_anchors: &mut Vec<u32>) {
        let tri = self.tris[p][t];
        // a chord whose arc strays from it
        let region = &self.regions[p];
        let mut best: Option<(f64, u32)> = None;
        let (surf, loops) = (self.surf, self.loops);
        let (l0, l1) = (loops.patch_off[p] as usize, loops.patch_off[p + 1] as usize);
        for i in 0..3 {
            let (a, b) = (tri[i], tri[(i + 1) % 3]);
            if !region.chord_keys.contains(&edge_key(a, b)) {
                continue;
            }
            for arc in self.arcs.loop_off[l0] as usize..self.arcs.loop_off[l1] as usize {
                let (u, w) = self.arcs.ends(surf, loops, arc);
                let (iu, iw) = (self.anchors.id[u as usize], self.anchors.id[w as usize]);
                if edge_key(iu, iw) != edge_key(a, b) {
                    continue;
                }
                if let Some(v) = chords::farthest(surf, loops, &self.arcs, arc) {
                    let (pu, pw) = (surf.pos[u as usize], surf.pos[w as usize]);
                    let d = chords::point_segment_distance(surf.pos[v as usize], pu, pw);
                    let l = geometry::distance(pu, pw).max(f64::MIN_POSITIVE);
                    if best.is_none_or(|(bd, _)| d / l > bd) {
                        best = Some((d / l, v));
                    }
                }
            }
        }
        if let Some((_, v)) = best {
            new_anchors.push(v);
            return;
        }
        if let Some(v) = self.dual_vertex(p, t) {
            new_anchors.push(v);
        }
    }

    /// The corner of the input face dual to triangle `t` of patch `p` that lies farthest from
    /// its anchor (the discrete Voronoi vertex), unless it is an anchor already.
    pub(super) fn dual_vertex(&self, p: usize, t: usize) -> Option<u32> {
        let f = *self.dual[p].get(t)?;
        if f == NONE {
            return None;
        }
        let mut best: Option<(f64, u32)> = None;
        for i in 0..3 {
            let v = self.surf.cv[3 * f as usize + i];
            let d = self.coloring.dist[v as usize];
            if !self.is_anchor[v as usize] && best.is_none_or(|(bd, _)| d > bd) {
                best = Some((d, v));
            }
        }
        best.map(|b| b.1)
    }

    /// The vertex of patch `p` farthest (in flooding distance) from every anchor: interior
    /// vertices first, boundary vertices if the patch has no interior vertex left.
    pub(super) fn farthest(&self, p: usize) -> Option<u32> {
        let mut best: Option<(bool, f64, u32)> = None;
        for &f in self.surf.faces_of(p) {
            for i in 0..3 {
                let v = self.surf.cv[3 * f as usize + i];
                if self.is_anchor[v as usize] {
                    continue;
                }
                let key = (self.inner.is_interior(v), self.coloring.dist[v as usize], v);
                if key.1.is_finite() && best.is_none_or(|b| (key.0, key.1) > (b.0, b.1)) {
                    best = Some(key);
                }
            }
        }
        best.map(|b| b.2)
    }

    /// Pins every anchor of patch `p` at its input vertex (those that move are pushed on
    /// `moved`).
    pub(super) fn pin_region(&mut self, p: usize, moved: &mut Vec<u32>) {
        for &f in self.surf.faces_of(p) {
            for i in 0..3 {
                let v = self.surf.cv[3 * f as usize + i];
                let a = self.anchors.id[v as usize];
                if a != NONE && !self.pinned[v as usize] {
                    self.pinned[v as usize] = true;
                    self.counts.pinned_anchors += 1;
                    if self.place(a) {
                        moved.push(a);
                    }
                }
            }
        }
    }

    /// Makes the cut vertices `new_anchors` anchors: interior ones re-flood their patch,
    /// boundary ones split their arcs (the arcs and the anchors' limits are then rebuilt, the
    /// anchors that moved pushed on `moved`). The refinement never anchors the middle vertex
    /// of a zero-area input face (that face could then only give a zero-area triangle), those
    /// in `required` (the simplification's leftovers) excepted. The patches to re-flood are
    /// pushed on `reflood`; returns whether an arc gained an anchor.
    pub(super) fn insert_new(
        &mut self,
        new_anchors: &mut Vec<u32>,
        required: &FastSet<u32>,
        reflood: &mut Vec<usize>,
        moved: &mut Vec<u32>,
    ) -> bool {
        new_anchors.retain(|&v| !self.flat_middle[v as usize] || required.contains(&v));
        new_anchors.sort_unstable();
        new_anchors.dedup();
        let mut on_arcs = false;
        for &v in new_anchors.iter() {
            if self.is_anchor[v as usize] {
                continue;
            }
            let interior = self.inner.is_interior(v);
            let limit = if interior {
                self.coloring.dist[v as usize]
            } else {
                f64::INFINITY
            };
            self.push_anchor(v, limit);
            for q in self.patches_at(v) {
                self.seeds[q].push(v);
                reflood.push(q);
            }
            if interior {
                self.counts.steiner_anchors += 1;
                let q = self.surf.patch[(self.surf.corners_of(v)[0] / 3) as usize] as usize;
                self.steiner[q] = true;
            } else {
                self.counts.arc_anchors += 1;
                on_arcs = true;
            }
        }
        if on_arcs {
            // (every new anchor on a loop has its patches in `reflood`)
            self.arcs = self
                .arcs
                .rebuilt(self.surf, self.loops, &self.is_anchor, reflood);
            for a in self.update_limits(Some(reflood)) {
                if self.place(a) {
                    moved.push(a);
                }
            }
        }
        on_arcs
    }

    /// Rebuilds the chord loops and the arc colours of the patches `ps` after their loops
    /// gained anchors (the vertices whose colour changed become seeds of their patches' next
    /// floods); a planar triangulation among them is void.
    pub(super) fn update_chords(&mut self, ps: &[usize]) {
        let (surf, loops) = (self.surf, self.loops);
        let (mut cum, mut changed) = (Vec::new(), Vec::new());
        for &p in ps {
            let e = self.regions[p].euler;
            self.regions[p] = self.region(p, e);
            let (l0, l1) = (loops.patch_off[p] as usize, loops.patch_off[p + 1] as usize);
            for a in self.arcs.loop_off[l0] as usize..self.arcs.loop_off[l1] as usize {
                self.coloring.color_arc(
                    surf,
                    loops,
                    &self.arcs,
                    a,
                    &self.anchors.id,
                    &mut cum,
                    &mut changed,
                );
            }
            for &x in &changed {
                for q in self.patches_at(x) {
                    self.seeds[q].push(x);
                }
            }
            changed.clear();
            if self.mode[p] == Mode::Planar {
                // its chords changed: the planar triangulation is void
                self.mode[p] = Mode::Flood;
            }
        }
    }
}
