//! Deviation refinement: once every region's triangulation is valid, anchors are added where
//! the output lies farther than a tolerance `τ` from the input, or the input from the output —
//! on the boundary arcs (a chord that cuts a corner, a border curve, an arc between nearly
//! parallel or antiparallel proxies) and inside curved regions alike — until both one-sided
//! distances are within `τ` or no anchor can be added.
//!
//! Both directions are measured locally, against what the flooding construction pairs up:
//! * *input → output*: every vertex `v` of a region against the output triangles around the
//!   anchor `v` is coloured by (its discrete Voronoi cell), and, if that is not within `τ`, also
//!   around the anchors of the cells next to `v`. Those triangles are a subset of the output, so
//!   the figure is an upper bound of `v`'s distance to the output; likewise every face's
//!   centroid, and on a face longer than `τ` (CAD parts have slivers a tenth of the diagonal
//!   long, whose vertices say nothing of their middle) a grid of points `τ` apart;
//! * *output → input*: the centroid, the edge midpoints and three inner points of every output
//!   triangle, or a grid of points `τ` apart on one longer than `2τ` (a long chord over a
//!   concave corner is farthest from the surface wherever the corner is, not at its middle),
//!   against the whole input (a BVH).
//!
//! The fix is farthest-point insertion: in each region, worst first, the worst violation of a
//! cell none of whose neighbouring cells took one this round
//! (a vertex too far from the output: that vertex; a sample too far from the input: the input
//! vertex nearest to it) becomes an anchor, pinned at its input position so that the output
//! passes through the surface there. A vertex on an arc splits the arc in both regions it
//! separates, exactly like a chord subdivision; an interior vertex is a Steiner point of the
//! region's triangulation. A violating vertex that is an anchor displaced by its projection
//! onto the proxies is pinned back to its vertex instead. An anchor that no output triangle
//! uses (its cell lies inside one other cell, or between two: the tip of a thin fold of a
//! scan) is not on the output: it is measured like any vertex and, when too far, two vertices
//! just outside its cell take anchors, so that it meets three cells and gets its triangles.
//! The round is then flooded and checked like any refinement round, so validity comes first
//! and is restored by the usual fixes before the next deviation round. A round whose fixes do not make every region valid
//! again within [`MAX_FIXES_AFTER_DEVIATION`](super::MAX_FIXES_AFTER_DEVIATION) rounds is
//! undone (the whole state before it is put back), and the regions still failing then, with
//! their neighbours, take no more deviation anchors: the refinement goes on elsewhere, and its
//! output is valid whenever the first triangulation was.
//!
//! Under [`ChordCriterion::Balanced`](crate::ChordCriterion::Balanced) the rounds run with
//! [`Measure::Interior`] and `τ` the partition's flatness `ε`: every input vertex of a region
//! (not an anchor) is measured against all of the region's output triangles — an exact upper
//! bound of its distance to the output, with no lateral miss on a flat region — and one
//! farther than `ε` becomes an anchor like above. The chords already keep `d · sin` within `ε`,
//! but a region bending away from the facets spanned by its boundary (a cap, a fin wrapped by
//! one region) is only reached this way; the output's vertices are then all within `ε` of it,
//! on the flat parts too (where nothing is added). Nothing is pinned but the new anchors, and
//! no BVH of the input is needed.
//!
//! A region simplified by collapses (the fallback of scan regions and handles) is measured on
//! its own: its input vertices and face samples against its own triangles, its triangles'
//! samples against the input; its new anchors are fixed vertices of the next collapse. Regions
//! triangulated in their plane or face by face are not refined here.
//!
//! Cost per round: O(V · fan) for the vertices plus O(T · cell faces) for the samples, over the
//! regions that changed since their last evaluation only, in parallel per region.

use super::{Mesher, Mode};
use crate::eval::bvh::Bvh;
use crate::eval::distance::TriangleQuery;
use crate::geometry::{self, Vec3};
use crate::meshing::surface::NONE;
use crate::meshing::FastSet;
use rayon::prelude::*;

/// Most deviation rounds.
pub const MAX_DEVIATION_ROUNDS: usize = 80;

/// What a deviation round measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Measure {
    /// Both one-sided distances, locally (the deviation criterion's).
    BothWays,
    /// The input vertices of each flooded region against the region's own triangles (the
    /// balanced criterion's).
    Interior,
}

/// CSR lists keyed by anchor id.
struct ByAnchor {
    off: Vec<u32>,
    items: Vec<u32>,
}

impl ByAnchor {
    /// Groups `(anchor, item)` pairs by anchor (`n` anchors), items in the order given.
    fn new(n: usize, pairs: &[(u32, u32)]) -> Self {
        let mut off = vec![0u32; n + 1];
        for &(a, _) in pairs {
            off[a as usize + 1] += 1;
        }
        for i in 0..n {
            off[i + 1] += off[i];
        }
        let mut at = off.clone();
        let mut items = vec![0u32; pairs.len()];
        for &(a, x) in pairs {
            items[at[a as usize] as usize] = x;
            at[a as usize] += 1;
        }
        ByAnchor { off, items }
    }

    fn of(&self, a: u32) -> &[u32] {
        &self.items[self.off[a as usize] as usize..self.off[a as usize + 1] as usize]
    }
}

/// What the evaluation of one round shares across regions: every output triangle, prepared,
/// by anchor; every input face by the cells it touches.
struct Frame {
    tris: Vec<TriangleQuery>,
    corners: Vec<[u32; 3]>,
    tris_at: ByAnchor,
    faces_in: ByAnchor,
}

impl Frame {
    /// Whether some output triangle uses anchor `a` (one whose cell meets fewer than three
    /// others has none, and is not on the output).
    fn uses(&self, a: u32) -> bool {
        !self.tris_at.of(a).is_empty()
    }
}

impl Mesher<'_> {
    /// One round of deviation refinement at absolute tolerance `tol`: anchors added and pinned
    /// where the output strays from the input. Returns the patches to re-flood and the anchors
    /// that moved (both empty: nothing left to refine, or nothing that can be).
    pub(super) fn refine_deviation(
        &mut self,
        tol: f64,
        measure: Measure,
    ) -> (Vec<usize>, Vec<u32>) {
        let (mut new_anchors, pins) = self.deviation_round(tol, measure);
        let mut moved = Vec::new();
        let mut reflood = Vec::new();
        for v in pins {
            self.pinned[v as usize] = true;
            let a = self.anchors.id[v as usize];
            self.counts.pinned_anchors += 1;
            if self.place(a) {
                moved.push(a);
            }
        }
        // the new anchors stay at their input vertex, on the surface, and under the deviation
        // criterion so do the anchors of the regions they refine: a region that needs them is
        // curved, where the projection onto its plane only moves its corners off the surface
        // (and next to a pinned anchor can fold a triangle). Inside the flatness bound the
        // projections are within it already, and pinning them was measured to cost more than
        // it gains (fandisk k = 50: 0.66 → 0.92 % of the diagonal)
        let mut refined: Vec<usize> = Vec::new();
        for &v in &new_anchors {
            self.pinned[v as usize] = true;
            refined.extend(self.patches_at(v));
        }
        if measure == Measure::BothWays {
            refined.sort_unstable();
            refined.dedup();
            for p in refined {
                self.pin_region(p, &mut moved);
            }
        }
        let before = self.anchors.cv.len();
        let on_arcs = self.insert_new(
            &mut new_anchors,
            &FastSet::default(),
            &mut reflood,
            &mut moved,
        );
        self.counts.deviation_anchors += self.anchors.cv.len() - before;
        reflood.sort_unstable();
        reflood.dedup();
        if on_arcs {
            self.update_chords(&reflood);
        }
        (reflood, moved)
    }

    /// One deviation round at absolute tolerance `tol` over the regions not known to be within
    /// it: the anchors to add (cut vertices) and the anchors to pin back, or nothing when every
    /// evaluated region is within `tol`. Regions found within `tol` are remembered as clean
    /// until they change.
    pub(super) fn deviation_round(&mut self, tol: f64, measure: Measure) -> (Vec<u32>, Vec<u32>) {
        let frame = self.frame(measure);
        let input = (measure == Measure::BothWays).then(|| self.input_bvh());
        let this = &*self;
        let todo: Vec<usize> = (0..self.surf.num_patches())
            .filter(|&p| {
                !self.dev_clean[p]
                    && !self.frozen[p]
                    && matches!(
                        (measure, self.mode[p]),
                        (_, Mode::Flood) | (Measure::BothWays, Mode::Collapsed)
                    )
            })
            .collect();
        // per region: its violations (distance, vertex) and the triangles found within
        type Found = (usize, Vec<(f64, u32)>, Vec<TriangleKey>);
        let found: Vec<Found> = todo
            .par_iter()
            .map(|&p| {
                let mut clean = Vec::new();
                let v = match (input, this.mode[p]) {
                    (None, _) => this.interior_violations(p, tol, &frame),
                    (Some(input), Mode::Flood) => {
                        this.violations(p, tol, &frame, input, &mut clean)
                    }
                    (Some(input), _) => this.collapsed_violations(p, tol, input, &mut clean),
                };
                (p, v, clean)
            })
            .collect();
        let mut new_anchors = Vec::new();
        let mut pins = Vec::new();
        let any_frozen = self.frozen.contains(&true);
        for (p, v, clean) in found {
            self.clean_tris.extend(clean);
            if v.is_empty() {
                self.dev_clean[p] = true;
                continue;
            }
            for (_, x) in v {
                // (on the boundary of a frozen region: not there either)
                if any_frozen && self.patches_at(x).iter().any(|&q| self.frozen[q]) {
                    continue;
                }
                let a = self.anchors.id[x as usize];
                if a == NONE {
                    new_anchors.push(x);
                } else if !self.pinned[x as usize] && self.anchors.shift[a as usize] > 0.0 {
                    pins.push(x);
                }
            }
        }
        new_anchors.sort_unstable();
        new_anchors.dedup();
        pins.sort_unstable();
        pins.dedup();
        (new_anchors, pins)
    }

    /// The BVH of the input surface, built on first use.
    pub(super) fn input_bvh(&self) -> &Bvh {
        self.input.get_or_init(|| Bvh::new(self.mesh))
    }

    /// The shared lookup structures of a round (under [`Measure::Interior`] only the triangles
    /// around each anchor: the distance queries and the cells' faces are not needed).
    fn frame(&self, measure: Measure) -> Frame {
        let (surf, pos) = (self.surf, &self.anchors.pos);
        let all: Vec<[u32; 3]> = self.tris.iter().flatten().copied().collect();
        let full = measure == Measure::BothWays;
        let tris: Vec<TriangleQuery> = all
            .par_iter()
            .filter(|_| full)
            .map(|t| {
                let [a, b, c] = t.map(|x| pos[x as usize]);
                TriangleQuery::new(a, b, c)
            })
            .collect();
        let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(3 * all.len());
        for (i, t) in all.iter().enumerate() {
            for &a in t {
                pairs.push((a, i as u32));
            }
        }
        let tris_at = ByAnchor::new(pos.len(), &pairs);
        let nf = if full { surf.patch.len() } else { 0 };
        pairs.clear();
        let color = &self.coloring.color;
        for f in 0..nf {
            if surf.patch[f] == NONE {
                continue;
            }
            let c = [0, 1, 2].map(|i| color[surf.cv[3 * f + i] as usize]);
            for i in 0..3 {
                if c[i] != NONE && !c[..i].contains(&c[i]) {
                    pairs.push((c[i], f as u32));
                }
            }
        }
        let faces_in = ByAnchor::new(pos.len(), &pairs);
        Frame {
            tris,
            corners: all,
            tris_at,
            faces_in,
        }
    }

    /// The worst violations of `tol` in patch `p`: `(distance, cut vertex to anchor)`, worst
    /// first, at most one per cell and none in a cell next to a cell that has one.
    /// Output triangles found within `tol` of the input are added to `clean` (and those in
    /// `self.clean_tris` are not sampled again).
    fn violations(
        &self,
        p: usize,
        tol: f64,
        frame: &Frame,
        input: &Bvh,
        clean: &mut Vec<TriangleKey>,
    ) -> Vec<(f64, u32)> {
        let (surf, color) = (self.surf, &self.coloring.color);
        let tol2 = tol * tol;
        let mut found: Vec<(f64, u32, u32)> = Vec::new(); // (d², vertex, cell)
                                                          // squared distance from `q` to the output triangles around anchor `cell`, or, when
                                                          // some is within `stop2`, the first such found (a triangle of the same cell that was
                                                          // within for the previous query is tried first: consecutive queries are neighbours)
        let mut last = (NONE, 0u32);
        let mut near_output = |q: Vec3, cell: u32, stop2: f64| -> f64 {
            if last.0 == cell {
                let d2 = frame.tris[last.1 as usize].distance2(q);
                if d2 <= stop2 {
                    return d2;
                }
            }
            let mut best = f64::INFINITY;
            for &t in frame.tris_at.of(cell) {
                let d2 = frame.tris[t as usize].distance2(q);
                best = best.min(d2);
                if d2 <= stop2 {
                    last = (cell, t);
                    break;
                }
            }
            best
        };
        // input → output, at the patch's vertices (each once: from its first corner) and face
        // centroids
        for &f in surf.faces_of(p) {
            let f = f as usize;
            let cv = [0, 1, 2].map(|i| surf.cv[3 * f + i]);
            let cells = cv.map(|v| color[v as usize]);
            if cells.contains(&NONE) {
                continue;
            }
            for (i, &v) in cv.iter().enumerate() {
                if surf.corners_of(v)[0] as usize / 3 != f {
                    continue;
                }
                let c = cells[i];
                let a = self.anchors.id[v as usize];
                if a != NONE && frame.uses(a) {
                    // an anchor: how far its projection moved it
                    let shift = self.anchors.shift[a as usize];
                    if shift > tol {
                        found.push((shift * shift, v, c));
                    }
                    continue;
                }
                // (an anchor no triangle uses is not on the output: measured like any vertex)
                let q = surf.pos[v as usize];
                let mut d2 = near_output(q, c, tol2);
                if d2 > tol2 {
                    'around: for &k in surf.corners_of(v) {
                        let g = (k / 3) as usize;
                        for j in 0..3 {
                            let cw = color[surf.cv[3 * g + j] as usize];
                            if cw != NONE && cw != c {
                                d2 = d2.min(near_output(q, cw, tol2));
                                if d2 <= tol2 {
                                    break 'around;
                                }
                            }
                        }
                    }
                }
                if d2.is_infinite() {
                    // no triangle around its cell nor the cells next to it: the region's own
                    // triangles bound its distance
                    d2 = self.region_distance2(p, q);
                }
                if d2 > tol2 && d2.is_finite() {
                    found.push((d2, v, c));
                }
            }
            let q = cv.map(|v| surf.pos[v as usize]);
            // the centroid, and on a face longer than `tol` (CAD parts: slivers as long as a
            // tenth of the diagonal) points `tol` apart over the face
            let mut d2: f64 = 0.0;
            for s in samples(q, tol, true) {
                let mut e2 = f64::INFINITY;
                for (i, &c) in cells.iter().enumerate() {
                    if !cells[..i].contains(&c) {
                        e2 = e2.min(near_output(s, c, tol2));
                        if e2 <= tol2 {
                            break;
                        }
                    }
                }
                d2 = d2.max(e2);
            }
            if d2 > tol2 && d2.is_finite() {
                // its corner farthest from the output takes the anchor
                let far = (0..3)
                    .filter(|&i| self.anchors.id[cv[i] as usize] == NONE)
                    .map(|i| (near_output(q[i], cells[i], -1.0), cv[i], cells[i]))
                    .max_by(|x, y| x.0.total_cmp(&y.0).then(y.1.cmp(&x.1)));
                if let Some((_, v, c)) = far {
                    found.push((d2, v, c));
                }
            }
        }
        // output → input, at samples of the patch's triangles, against the whole input
        let pos = &self.anchors.pos;
        for (t, tri) in self.tris[p].iter().enumerate() {
            let corners = tri.map(|x| pos[x as usize]);
            let hint = self.dual[p].get(t).copied().filter(|&f| f != NONE);
            let Some((d2, foot, face)) = self.worst_unless_clean(corners, tol, hint, input, clean)
            else {
                continue;
            };
            // the input vertex nearest to the foot of the worst sample, not an anchor: a corner
            // of the face it falls on, else any vertex of the triangle's cells
            let best = self.free_corner_nearest(face, foot).or_else(|| {
                let mut best: Option<(f64, u32)> = None;
                for &cell in tri {
                    for &f in frame.faces_in.of(cell) {
                        for i in 0..3 {
                            let w = surf.cv[3 * f as usize + i];
                            if self.is_anchor[w as usize] {
                                continue;
                            }
                            let e = geometry::norm2(geometry::sub(surf.pos[w as usize], foot));
                            if best.is_none_or(|b| (e, w) < b) {
                                best = Some((e, w));
                            }
                        }
                    }
                }
                best
            });
            if let Some((_, w)) = best {
                found.push((d2, w, color[w as usize]));
            }
        }
        self.worst_per_neighbourhood(found, frame)
    }

    /// The input vertices of flooded patch `p` (anchors excepted) farther than `tol` from every
    /// output triangle of `p`, as [`Mesher::violations`] reports them ([`Measure::Interior`]).
    /// Cost: O(vertices · triangles of `p`) at worst; a vertex is usually found within at the
    /// triangle its predecessor was.
    fn interior_violations(&self, p: usize, tol: f64, frame: &Frame) -> Vec<(f64, u32)> {
        let (surf, color, pos) = (self.surf, &self.coloring.color, &self.anchors.pos);
        let tris: Vec<TriangleQuery> = self.tris[p]
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|x| pos[x as usize]);
                TriangleQuery::new(a, b, c)
            })
            .collect();
        if tris.is_empty() {
            return Vec::new();
        }
        let tol2 = tol * tol;
        let mut last = 0;
        let mut found: Vec<(f64, u32, u32)> = Vec::new();
        for &f in surf.faces_of(p) {
            for &v in &surf.cv[3 * f as usize..3 * f as usize + 3] {
                // each vertex once (from its first corner), anchors excepted (but those no
                // triangle uses: they are not on the output)
                let c = color[v as usize];
                if surf.corners_of(v)[0] / 3 != f || c == NONE {
                    continue;
                }
                let a = self.anchors.id[v as usize];
                if a != NONE && frame.uses(a) {
                    continue;
                }
                let q = surf.pos[v as usize];
                let mut d2 = tris[last].distance2(q);
                if d2 > tol2 {
                    for (t, tri) in tris.iter().enumerate() {
                        let e2 = tri.distance2(q);
                        if e2 < d2 {
                            d2 = e2;
                            if e2 <= tol2 {
                                last = t;
                                break;
                            }
                        }
                    }
                }
                if d2 > tol2 {
                    found.push((d2, v, c));
                }
            }
        }
        self.worst_per_neighbourhood(found, frame)
    }

    /// Squared distance from `q` to the nearest output triangle of patch `p` (infinite when it
    /// has none).
    fn region_distance2(&self, p: usize, q: Vec3) -> f64 {
        let pos = &self.anchors.pos;
        self.tris[p]
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|x| pos[x as usize]);
                TriangleQuery::new(a, b, c).distance2(q)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// What takes the anchors for a violation at anchor vertex `v` that no output triangle
    /// uses: its cell meets fewer than three others (an island in one cell, e.g. at the tip of
    /// a thin fold), so no input face sees three colours there. Two vertices just outside the
    /// cell, no anchors, far apart (the one farthest from `v`, then the one farthest from it;
    /// ties by id), split what surrounds it so that the cell meets three.
    fn stand_ins(&self, v: u32) -> Vec<u32> {
        let (surf, color) = (self.surf, &self.coloring.color);
        let cell = color[v as usize];
        // the cell, by a walk from its anchor over the vertices of its colour
        let mut inside = vec![v];
        let mut outside: Vec<u32> = Vec::new();
        let mut seen: FastSet<u32> = FastSet::default();
        seen.insert(v);
        let mut i = 0;
        while i < inside.len() {
            let u = inside[i];
            i += 1;
            for &k in surf.corners_of(u) {
                let f = (k / 3) as usize;
                for j in 0..3 {
                    let w = surf.cv[3 * f + j];
                    if w == NONE || !seen.insert(w) {
                        continue;
                    }
                    if color[w as usize] == cell {
                        inside.push(w);
                    } else if !self.is_anchor[w as usize] && !self.flat_middle[w as usize] {
                        outside.push(w);
                    }
                }
            }
        }
        let farthest = |from: Vec3, not: Option<u32>| {
            outside
                .iter()
                .filter(|&&w| Some(w) != not)
                .map(|&w| {
                    (
                        geometry::norm2(geometry::sub(surf.pos[w as usize], from)),
                        w,
                    )
                })
                .max_by(|x, y| x.0.total_cmp(&y.0).then(y.1.cmp(&x.1)))
                .map(|b| b.1)
        };
        let Some(a) = farthest(surf.pos[v as usize], None) else {
            return Vec::new();
        };
        let mut out = vec![a];
        out.extend(farthest(surf.pos[a as usize], Some(a)));
        out
    }

    /// The violations `(d², vertex, cell)` to act on, `(distance, vertex)`: worst first (ties by
    /// vertex id: deterministic), at most one per neighbourhood — a cell that takes an anchor
    /// blocks the cells it shares a triangle with for this round (the violations of a
    /// neighbourhood usually have one cause, which one anchor fixes — a chord too far from the
    /// surface is reported by every cell along it).
    fn worst_per_neighbourhood(
        &self,
        mut found: Vec<(f64, u32, u32)>,
        frame: &Frame,
    ) -> Vec<(f64, u32)> {
        found.sort_unstable_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
        let mut blocked: FastSet<u32> = FastSet::default();
        let mut out = Vec::new();
        for (d2, v, c) in found {
            let a = self.anchors.id[v as usize];
            if a != NONE && !frame.uses(a) {
                // an anchor no triangle uses: others around it make its cell count
                if blocked.insert(c) {
                    out.extend(self.stand_ins(v).into_iter().map(|w| (d2.sqrt(), w)));
                }
                continue;
            }
            // a violation no anchor can fix (the middle vertex of a zero-area face, an anchor
            // already at its vertex) must not shadow its neighbours round after round
            if !self.actionable(v) {
                continue;
            }
            if blocked.insert(c) {
                out.push((d2.sqrt(), v));
                for &t in frame.tris_at.of(c) {
                    blocked.extend(frame.corners[t as usize]);
                }
            }
        }
        out
    }

    /// The corner of input face `face` nearest `foot` that is no anchor: `(d², vertex)`, ties
    /// by vertex id.
    fn free_corner_nearest(&self, face: u32, foot: Vec3) -> Option<(f64, u32)> {
        let surf = self.surf;
        (0..3)
            .map(|i| surf.cv[3 * face as usize + i])
            .filter(|&w| w != NONE && !self.is_anchor[w as usize])
            .map(|w| {
                (
                    geometry::norm2(geometry::sub(surf.pos[w as usize], foot)),
                    w,
                )
            })
            .min_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)))
    }

    /// Whether a deviation round can act on cut vertex `v`: make it an anchor, or pin it back
    /// to its input position.
    fn actionable(&self, v: u32) -> bool {
        let a = self.anchors.id[v as usize];
        if a == NONE {
            !self.flat_middle[v as usize]
        } else {
            !self.pinned[v as usize] && self.anchors.shift[a as usize] > 0.0
        }
    }

    /// [`Self::violations`] for a region simplified by collapses (its triangles do not follow
    /// the flooding's cells): its input vertices and face samples against its own triangles,
    /// its triangles' samples against the whole input; the worst violation nearest each of its
    /// triangles, worst first. A sample too far from the input gives the input vertex nearest
    /// its foot that is no anchor; a face too far from the output its corner farthest from it.
    fn collapsed_violations(
        &self,
        p: usize,
        tol: f64,
        input: &Bvh,
        clean: &mut Vec<TriangleKey>,
    ) -> Vec<(f64, u32)> {
        let (surf, pos) = (self.surf, &self.anchors.pos);
        let tol2 = tol * tol;
        let corners: Vec<[Vec3; 3]> = self.tris[p]
            .iter()
            .map(|t| t.map(|x| pos[x as usize]))
            .collect();
        let tris: Vec<TriangleQuery> = corners
            .iter()
            .map(|&[a, b, c]| TriangleQuery::new(a, b, c))
            .collect();
        if tris.is_empty() {
            return Vec::new();
        }
        // (d², the nearest triangle), stopping at the first triangle within `tol`
        let near = |q: Vec3| -> (f64, usize) {
            let mut best = (f64::INFINITY, 0);
            for (i, t) in tris.iter().enumerate() {
                let d2 = t.distance2(q);
                if d2 < best.0 {
                    best = (d2, i);
                    if d2 <= tol2 {
                        break;
                    }
                }
            }
            best
        };
        // `near`'s answer for a point farther than `tol` from every triangle, else `None` (no
        // violation), through a BVH of the region's triangles: hinted with the previous query's
        // answer (consecutive queries are neighbours), and for a violation the lowest of the
        // nearest triangles, as `near`'s scan finds it
        let bvh = Bvh::from_triangles(&corners);
        let mut last = None;
        let mut within = |q: Vec3| -> Option<(f64, usize)> {
            let c = bvh.closest_or_within(q, last, tol2);
            last = Some(c.face);
            if c.distance2 <= tol2 {
                return None;
            }
            let c = bvh.closest_lowest(q);
            Some((c.distance2, c.face as usize))
        };
        let mut found: Vec<(f64, u32, usize)> = Vec::new(); // (d², vertex, triangle)
        for &f in surf.faces_of(p) {
            let f = f as usize;
            let cv = [0, 1, 2].map(|i| surf.cv[3 * f + i]);
            let q = cv.map(|v| surf.pos[v as usize]);
            for (i, &v) in cv.iter().enumerate() {
                if surf.corners_of(v)[0] as usize / 3 != f {
                    continue;
                }
                let a = self.anchors.id[v as usize];
                if a != NONE {
                    let shift = self.anchors.shift[a as usize];
                    if shift > tol {
                        found.push((shift * shift, v, usize::MAX));
                    }
                    continue;
                }
                if let Some((d2, t)) = within(q[i]) {
                    if d2.is_finite() {
                        found.push((d2, v, t));
                    }
                }
            }
            let mut worst: Option<(f64, usize)> = None;
            for s in samples(q, tol, true) {
                if let Some((d2, t)) = within(s) {
                    if d2.is_finite() && worst.is_none_or(|w| d2 > w.0) {
                        worst = Some((d2, t));
                    }
                }
            }
            if let Some((d2, t)) = worst {
                let far = (0..3)
                    .filter(|&i| self.anchors.id[cv[i] as usize] == NONE)
                    .map(|i| (near(q[i]).0, cv[i]))
                    .max_by(|x, y| x.0.total_cmp(&y.0).then(y.1.cmp(&x.1)));
                if let Some((_, v)) = far {
                    found.push((d2, v, t));
                }
            }
        }
        for (t, &corners) in corners.iter().enumerate() {
            let Some((d2, foot, face)) = self.worst_unless_clean(corners, tol, None, input, clean)
            else {
                continue;
            };
            // a foot on another region's face: this region's own vertex nearest the foot
            let own = self
                .free_corner_nearest(face, foot)
                .filter(|&(_, w)| self.patches_at(w).contains(&p))
                .or_else(|| {
                    surf.faces_of(p)
                        .iter()
                        .flat_map(|&f| (0..3).map(move |i| surf.cv[3 * f as usize + i]))
                        .filter(|&w| !self.is_anchor[w as usize])
                        .map(|w| {
                            (
                                geometry::norm2(geometry::sub(surf.pos[w as usize], foot)),
                                w,
                            )
                        })
                        .min_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)))
                });
            if let Some((_, w)) = own {
                found.push((d2, w, t));
            }
        }
        found.sort_unstable_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
        let mut taken: FastSet<usize> = FastSet::default();
        let mut out = Vec::new();
        for (d2, v, t) in found {
            if !self.actionable(v) {
                continue;
            }
            if t == usize::MAX || taken.insert(t) {
                out.push((d2.sqrt(), v));
            }
        }
        out
    }
}

/// An output triangle by the bits of its corner positions, in order.
pub(super) type TriangleKey = [u64; 9];

fn triangle_key(corners: [Vec3; 3]) -> TriangleKey {
    let mut key = [0u64; 9];
    for (i, c) in corners.iter().flatten().enumerate() {
        key[i] = c.to_bits();
    }
    key
}

impl Mesher<'_> {
    /// [`worst_sample`] of an output triangle, skipped (`None`) for one already found within
    /// `tol` with the same corners; a triangle found within is added to `clean`. The answer is
    /// the same either way: whether a triangle is within does not depend on `hint`.
    fn worst_unless_clean(
        &self,
        corners: [Vec3; 3],
        tol: f64,
        hint: Option<u32>,
        input: &Bvh,
        clean: &mut Vec<TriangleKey>,
    ) -> Option<(f64, Vec3, u32)> {
        let key = triangle_key(corners);
        if self.clean_tris.contains(&key) {
            return None;
        }
        let worst = worst_sample(corners, tol, hint, input);
        if worst.is_none() {
            clean.push(key);
        }
        worst
    }
}

/// The sample of output triangle `corners` ([`samples`] at `tol`) farthest from the input,
/// if farther than `tol`: `(d², its foot on the input, the input face of the foot)`; the first
/// of equally far samples. `hint`: an input face near the triangle, to start the search.
fn worst_sample(
    corners: [Vec3; 3],
    tol: f64,
    hint: Option<u32>,
    input: &Bvh,
) -> Option<(f64, Vec3, u32)> {
    let tol2 = tol * tol;
    let mut worst: Option<(f64, Vec3, u32)> = None;
    let mut last: Option<u32> = None;
    for s in samples(corners, tol, false) {
        // a sample within `tol` or no farther than the worst so far changes nothing: its
        // search may stop at the first input face within that (a farther one is searched in
        // full, as by `closest`)
        let stop2 = worst.map_or(tol2, |w| w.0);
        // the previous sample's nearest face usually settles it at once
        if let Some(f) = last {
            if input.face_distance2(s, f) <= stop2 {
                continue;
            }
        }
        let near = input.closest_or_within(s, hint, stop2);
        last = Some(near.face);
        if near.distance2 > tol2
            && near.distance2.is_finite()
            && worst.is_none_or(|w| near.distance2 > w.0)
        {
            worst = Some((near.distance2, near.point, near.face));
        }
    }
    worst
}

/// Most samples per edge of [`samples`]: a triangle gets at most `(n + 1)(n + 2) / 2`.
const MAX_SAMPLES_PER_EDGE: usize = 12;

/// Sample points of triangle `q` for a deviation check at tolerance `tol`: the points of a
/// barycentric grid whose spacing is at most `tol` along the longest edge (at most
/// [`MAX_SAMPLES_PER_EDGE`] per edge), corners excluded. A triangle shorter than `tol` gets its
/// centroid only when `small_centroid_only` (input faces: their vertices are checked on their
/// own), else the centroid, the edge midpoints and three inner points (output triangles).
pub(super) fn samples(q: [Vec3; 3], tol: f64, small_centroid_only: bool) -> Vec<Vec3> {
    let at = |wa: f64, wb: f64, wc: f64| {
        geometry::add(
            geometry::add(geometry::scale(q[0], wa), geometry::scale(q[1], wb)),
            geometry::scale(q[2], wc),
        )
    };
    let longest = (0..3)
        .map(|i| geometry::norm2(geometry::sub(q[i], q[(i + 1) % 3])))
        .fold(0.0, f64::max)
        .sqrt();
    let n = if tol > 0.0 && longest.is_finite() {
        ((longest / tol).ceil() as usize).min(MAX_SAMPLES_PER_EDGE)
    } else {
        1
    };
    let third = 1.0 / 3.0;
    if n <= 2 {
        if small_centroid_only && n <= 1 {
            return vec![at(third, third, third)];
        }
        return vec![
            at(third, third, third),
            at(0.5, 0.5, 0.0),
            at(0.0, 0.5, 0.5),
            at(0.5, 0.0, 0.5),
            at(2.0 / 3.0, 1.0 / 6.0, 1.0 / 6.0),
            at(1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0),
            at(1.0 / 6.0, 1.0 / 6.0, 2.0 / 3.0),
        ];
    }
    let step = 1.0 / n as f64;
    let mut out = Vec::with_capacity((n + 1) * (n + 2) / 2);
    out.push(at(third, third, third));
    for i in 0..=n {
        for j in 0..=n - i {
            let k = n - i - j;
            if i == n || j == n || k == n {
                continue;
            }
            out.push(at(i as f64 * step, j as f64 * step, k as f64 * step));
        }
    }
    out
}
