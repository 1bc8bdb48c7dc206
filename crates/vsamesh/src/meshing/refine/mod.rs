//! Local refinement: where the discrete triangulation of a region fails, add anchors there and
//! triangulate that region (and the neighbours sharing a changed arc) again — nothing else.
//!
//! The flooding construction of `cdt` is a discrete Voronoi dual. With anchors too
//! sparse for the region's shape it yields inverted triangles (a long arc bulging away from its
//! chord with another cell in between, a cell wrapping a bump), overlapping or duplicate
//! triangles (four cells meeting at a vertex) or the wrong topology (a cell that is not a disk).
//! Each region's triangles are checked (`check`) and, across regions, no edge may be
//! used by a region that does not own it as a chord and no anchor triple twice. Every failing
//! region gets, per round, the fix its first defect asks for:
//! * an inverted or zero-area triangle that is fine at the anchors' input positions: those
//!   anchors are *pinned* there (their projection onto the proxies caused it);
//! * an inverted or zero-area triangle with a chord whose arc strays from it: the arc is split
//!   at its farthest vertex (paper §4's chord refinement, driven by validity instead of the
//!   angle criterion);
//! * any other triangle at fault (inverted, overlapping, duplicate): an anchor at the vertex of
//!   its dual face farthest from the anchors — the discrete Voronoi vertex, as in Delaunay
//!   refinement (Chew 1989; Ruppert 1995);
//! * an edge `ab` that two regions both use inside (four faces at one edge): an anchor in the
//!   middle of the boundary between cells `a` and `b` in the region where it is shortest; an
//!   anchor triple used by two regions: at the dual vertex, in the higher-numbered region;
//! * a triangulation in several pieces: an anchor in the middle of the cheapest cell boundary
//!   between two pieces;
//! * any other defect of the whole region (topology, missing chord): an anchor at the region's
//!   vertex farthest from every anchor (farthest-point sampling, under which the geodesic
//!   Voronoi dual becomes a triangulation: Leibon & Letscher 2000), from round [`SAMPLE_AFTER`]
//!   on one in every large cell at once.
//!
//! A new anchor on an arc splits it in both regions it separates. The round then re-colours and
//! re-floods only the regions whose anchors or chords changed, and re-checks those plus the
//! regions around anchors that moved.
//!
//! The flood cannot always be made valid: on scans, regions with crumpled input (adjacent faces
//! folding over each other) keep ragged cells however many anchors are added. A region still
//! failing after [`PLANAR_AFTER`] rounds is therefore triangulated by ear clipping of its chord
//! polygon in the proxy plane where that polygon projects as a simple polygon (`planar`), and
//! otherwise by simplifying its own input faces with checked edge collapses down to its anchors
//! (`collapse`: valid by construction, a few dozen triangles for thousands of faces). Both are
//! redone when a neighbour changes the region's boundary; after [`EXPLODE_AFTER`] such redos the
//! region is meshed with its input faces unsimplified (every vertex an anchor at its input
//! position).
//!
//! Everything is deterministic: checks and floods run in parallel per region, decisions are
//! made in region order.
//!
//! Files: this one holds the state ([`Mesher`]) and the round loop (flood, extract, check);
//! `check` the per-region checks; `conflicts` the checks across regions and their fixes; `fix`
//! the decisions of one round; `fallback` the planar, collapse and face-by-face
//! triangulations, with the triangulators `planar` (ear clipping) and `collapse` (edge
//! collapses); `deviation` the rounds that follow validity under the deviation criterion
//! (anchors where the output strays from the input, up to `MAX_DEVIATION_ROUNDS`) and under
//! the balanced one (anchors where a region's input lies farther than the partition's
//! flatness from the region's triangles: curved regions get interior vertices). A deviation
//! round after which the fixes cannot make every region valid again is undone (the state
//! before it is kept, [`Mesher`] is cloned before each one), and the regions at fault and
//! their neighbours are refined no further: the refinement never turns a valid output into an
//! invalid one.

pub(super) mod check;
mod collapse;
mod conflicts;
mod deviation;
mod fallback;
mod fix;
pub(crate) mod placement;
mod planar;

use super::anchors::{self, Loops, SHIFT_LIMIT};
use super::cdt::{self, Coloring, Interiors};
use super::chords::{self, Arcs};
use super::surface::{Surface, NONE};
use super::validate::longest_edge;
use super::{edge_key, ChordCriterion, FastSet, MeshingOptions, RefineCounts};
use crate::eval::bvh::Bvh;
use crate::geometry::Plane;
use crate::geometry::{self, Vec3};
use crate::mesh::TriMesh;
use check::{check_region, Defect, Failure};
use conflicts::Usage;
use deviation::{Measure, TriangleKey, MAX_DEVIATION_ROUNDS};
use rayon::prelude::*;
use std::sync::OnceLock;

/// Most refinement rounds after the first triangulation.
pub const MAX_ROUNDS: usize = 48;

/// Failed rounds of a region after which a defect of the whole region (topology) gets an anchor
/// in every large cell at once instead of one at the farthest vertex.
pub const SAMPLE_AFTER: u8 = 3;

/// Fix rounds after a deviation round within which every region must be valid again; else the
/// deviation round is undone (see [`Mesher::run`]).
pub const MAX_FIXES_AFTER_DEVIATION: usize = 16;

/// Deviation rounds undone after which the deviation refinement stops (the regions at fault
/// are refined no further after each, but on scans the fixes elsewhere can make them fail
/// again).
pub const MAX_UNDONE_ROUNDS: usize = 4;

/// Failed rounds of a region before its chord polygon is triangulated in its plane, or where
/// it does not project cleanly, its input faces are simplified (`collapse`).
pub const PLANAR_AFTER: u8 = 5;

/// Simplifications of a region (each after its neighbours changed its boundary) before it is
/// meshed face by face.
pub const EXPLODE_AFTER: u8 = 8;

/// A patch flooded afresh, or the updates of a flood.
enum Flood {
    Full(cdt::PatchFlood),
    Updates(Vec<(u32, u32, f64, u32)>),
}

/// A patch's triangles (anchor ids), their references and dual faces.
type Triangulation = (Vec<[u32; 3]>, Vec<Vec3>, Vec<u32>);

/// What the checks and repairs need to know about one patch.
#[derive(Debug)]
pub(crate) struct Region {
    /// Chord loops, as anchor ids in the patch's orientation.
    pub loops: Vec<Vec<u32>>,
    /// Directed chords of all loops.
    pub chords: Vec<(u32, u32)>,
    /// Undirected keys of the chords.
    pub chord_keys: FastSet<u64>,
    /// Euler characteristic of the input patch.
    pub euler: i64,
    /// Proxy normal.
    pub normal: Vec3,
}

clone_by_field!(Region {
    loops,
    chords,
    chord_keys,
    euler,
    normal
});

/// The anchors: cut vertex and position of each, and the inverse map.
#[derive(Debug, Default)]
pub(crate) struct AnchorSet {
    /// Anchor → cut vertex.
    pub cv: Vec<u32>,
    /// Anchor → output position.
    pub pos: Vec<Vec3>,
    /// Anchor → displacement from its vertex.
    pub shift: Vec<f64>,
    /// Anchor → largest displacement allowed.
    pub limit: Vec<f64>,
    /// Cut vertex → anchor ([`NONE`] if none).
    pub id: Vec<u32>,
}

clone_by_field!(AnchorSet {
    cv,
    pos,
    shift,
    limit,
    id
});

/// How a region is triangulated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// Discrete CDT by flooding.
    Flood,
    /// Ear clipping in the proxy plane.
    Planar,
    /// The input faces simplified by edge collapses (`collapse`).
    Collapsed,
    /// Every vertex an anchor: the input faces.
    Exploded,
}

/// The meshing state of every patch, refined in place (cloned before each deviation round, to
/// be put back if the round cannot be made valid).
pub(crate) struct Mesher<'a> {
    /// The input mesh (for the deviation refinement's distances).
    mesh: &'a TriMesh,
    /// Its BVH, built when the deviation refinement first needs it (shared by the attempts of
    /// a deviation target).
    input: &'a OnceLock<Bvh>,
    surf: &'a Surface,
    loops: &'a Loops,
    planes: &'a [Plane],
    inner: Interiors,
    is_anchor: Vec<bool>,
    pinned: Vec<bool>,
    /// The arcs between consecutive anchors of every loop.
    pub arcs: Arcs,
    /// The anchors.
    pub anchors: AnchorSet,
    /// Chord loops of every patch.
    pub regions: Vec<Region>,
    coloring: Coloring,
    /// Triangles (anchor ids) of every patch.
    pub tris: Vec<Vec<[u32; 3]>>,
    /// Reference area vector of every triangle.
    pub refs: Vec<Vec<Vec3>>,
    /// One input face dual to every triangle ([`NONE`] for planar triangles).
    dual: Vec<Vec<u32>>,
    mode: Vec<Mode>,
    /// Failed rounds of each patch in a row (since the last deviation round).
    fails: Vec<u8>,
    /// Whether each patch failed at least once.
    refined: Vec<bool>,
    collapses: Vec<u8>,
    /// Whether each patch got interior anchors from the refinement.
    steiner: Vec<bool>,
    /// Whether each patch was flooded once (later floods are incremental).
    flooded: Vec<bool>,
    /// Vertices of each patch whose colour changed since its last flood.
    seeds: Vec<Vec<u32>>,
    /// Cut vertex → whether it lies in the middle of a zero-area input face.
    flat_middle: Vec<bool>,
    status: Vec<Option<Failure>>,
    /// Handles of each patch closed by its triangulation.
    handles: Vec<u32>,
    /// Absolute tolerance and measure of the deviation refinement, if it runs: the deviation
    /// criterion's threshold both ways, or the flatness bound inside the regions.
    deviation: Option<(f64, Measure)>,
    /// The partition's flatness bound under [`ChordCriterion::Balanced`]
    /// ([`chords::flatness_bound`]; `None` under the other criteria).
    pub flatness: Option<f64>,
    /// Whether each patch was found within the deviation tolerance since it last changed.
    dev_clean: Vec<bool>,
    /// Whether each patch takes no more deviation anchors (nor its boundary): a deviation
    /// round that refined it or a neighbour could not be made valid and was undone.
    frozen: Vec<bool>,
    /// Fix rounds allowed after a deviation round ([`MAX_FIXES_AFTER_DEVIATION`]; tests lower
    /// it).
    fix_budget: usize,
    /// Output triangles (their corner positions' bits) whose samples were all found within the
    /// deviation tolerance of the input: a triangle that comes back unchanged is not sampled
    /// again.
    clean_tris: FastSet<TriangleKey>,
    /// Fallbacks used.
    pub counts: RefineCounts,
}

clone_by_field!(Mesher<'a> { mesh, input, surf, loops, planes, inner, is_anchor, pinned, arcs, anchors, regions, coloring, tris, refs, dual, mode, fails, refined, collapses, steiner, flooded, seeds, flat_middle, status, handles, deviation, flatness, dev_clean, frozen, fix_budget, clean_tris, counts });

impl<'a> Mesher<'a> {
    /// Anchors, chords, anchor positions and regions of the patches of `surf`, not yet
    /// triangulated.
    pub fn new(
        mesh: &'a TriMesh,
        input: &'a OnceLock<Bvh>,
        surf: &'a Surface,
        loops: &'a Loops,
        planes: &'a [Plane],
        options: &MeshingOptions,
        diagonal: f64,
    ) -> Self {
        let mut counts = RefineCounts::default();
        let mut is_anchor = anchors::junctions(surf, loops);
        counts.loop_anchors = anchors::ensure_loop_anchors(surf, loops, &mut is_anchor);
        let flatness = matches!(options.chord, ChordCriterion::Balanced { .. })
            .then(|| chords::flatness_bound(surf, planes, diagonal));
        // the chords and the interior vertices of the patches are independent
        let ((arcs, by_chord, by_fixup), inner) = rayon::join(
            || {
                chords::subdivide(
                    surf,
                    loops,
                    &mut is_anchor,
                    planes,
                    options.chord,
                    diagonal,
                    flatness,
                )
            },
            || cdt::interiors(surf, loops),
        );
        counts.chord_anchors = by_chord;
        counts.fixup_anchors = by_fixup;
        let nv = surf.num_vertices();
        let np = surf.num_patches();
        let mut m = Mesher {
            mesh,
            input,
            surf,
            loops,
            planes,
            inner,
            is_anchor,
            pinned: vec![false; nv],
            arcs,
            anchors: AnchorSet {
                id: vec![NONE; nv],
                ..Default::default()
            },
            regions: Vec::new(),
            coloring: Coloring::new(nv),
            tris: vec![Vec::new(); np],
            refs: vec![Vec::new(); np],
            dual: vec![Vec::new(); np],
            mode: vec![Mode::Flood; np],
            fails: vec![0; np],
            refined: vec![false; np],
            collapses: vec![0; np],
            steiner: vec![false; np],
            flooded: vec![false; np],
            seeds: vec![Vec::new(); np],
            flat_middle: flat_middles(surf),
            status: vec![None; np],
            handles: vec![0; np],
            deviation: match options.chord {
                ChordCriterion::Deviation { threshold } => {
                    Some((threshold * diagonal, Measure::BothWays))
                }
                _ => flatness.map(|e| (e, Measure::Interior)),
            },
            flatness,
            dev_clean: vec![false; np],
            frozen: vec![false; np],
            fix_budget: MAX_FIXES_AFTER_DEVIATION,
            clean_tris: FastSet::default(),
            counts,
        };
        for v in 0..nv {
            if m.is_anchor[v] {
                m.push_anchor(v as u32, f64::INFINITY);
            }
        }
        m.update_limits(None);
        for a in 0..m.anchors.cv.len() as u32 {
            m.place(a);
        }
        let verts = surf.patch_vertex_counts();
        let regions = (0..np)
            .into_par_iter()
            .map(|p| m.region(p, euler(surf, loops, p, verts[p])))
            .collect();
        m.regions = regions;
        let (mut cum, mut changed) = (Vec::new(), Vec::new());
        for a in 0..m.arcs.count() {
            if m.arcs.is_canonical(surf, loops, a) {
                m.coloring.color_arc(
                    surf,
                    loops,
                    &m.arcs,
                    a,
                    &m.anchors.id,
                    &mut cum,
                    &mut changed,
                );
            }
        }
        m
    }

    /// Registers the anchor at cut vertex `v` (displacement limit `limit`, placed at once).
    fn push_anchor(&mut self, v: u32, limit: f64) -> u32 {
        let id = self.anchors.cv.len() as u32;
        self.anchors.cv.push(v);
        self.anchors.pos.push(self.surf.pos[v as usize]);
        self.anchors.shift.push(0.0);
        self.anchors.limit.push(limit);
        self.anchors.id[v as usize] = id;
        self.is_anchor[v as usize] = true;
        self.coloring.set_anchor(v, id);
        self.place(id);
        id
    }

    /// Moves anchor `a` to the average of its projections onto its incident proxies, within its
    /// limit ([`anchors::project`]); pinned anchors stay at their vertex. Whether it moved.
    fn place(&mut self, a: u32) -> bool {
        let v = self.anchors.cv[a as usize];
        let mut labels: Vec<u32> = Vec::new();
        for &c in self.surf.corners_of(v) {
            let l = self.surf.patch_label[self.surf.patch[(c / 3) as usize] as usize];
            if !labels.contains(&l) {
                labels.push(l);
            }
        }
        let limit = if self.pinned[v as usize] {
            0.0
        } else {
            SHIFT_LIMIT * self.anchors.limit[a as usize]
        };
        let (q, shift) = anchors::project(self.surf.pos[v as usize], &labels, self.planes, limit);
        let moved = q != self.anchors.pos[a as usize];
        self.anchors.pos[a as usize] = q;
        self.anchors.shift[a as usize] = shift;
        moved
    }

    /// Sets the limit of every boundary anchor to its shortest chord (input positions), over
    /// the arcs of the loops of `patches` (all arcs: `None`); returns the anchors whose limit
    /// shrank, ascending. Limits only shrink, so after a change of some loops' anchors only
    /// those loops' arcs can lower one.
    fn update_limits(&mut self, patches: Option<&[usize]>) -> Vec<u32> {
        let (surf, loops) = (self.surf, self.loops);
        let mut shortest = vec![f64::INFINITY; self.anchors.cv.len()];
        let arcs_of = |p: usize| {
            let (l0, l1) = (loops.patch_off[p] as usize, loops.patch_off[p + 1] as usize);
            self.arcs.loop_off[l0] as usize..self.arcs.loop_off[l1] as usize
        };
        let arcs: Vec<usize> = match patches {
            None => (0..self.arcs.count()).collect(),
            Some(ps) => ps.iter().flat_map(|&p| arcs_of(p)).collect(),
        };
        for a in arcs {
            let (u, v) = self.arcs.ends(surf, loops, a);
            let l = geometry::distance(surf.pos[u as usize], surf.pos[v as usize]);
            for w in [u, v] {
                let s = &mut shortest[self.anchors.id[w as usize] as usize];
                *s = s.min(l);
            }
        }
        let mut changed = Vec::new();
        for (a, &s) in shortest.iter().enumerate() {
            if s.is_finite() && s < self.anchors.limit[a] {
                self.anchors.limit[a] = s;
                changed.push(a as u32);
            }
        }
        changed
    }

    /// The chord loops of patch `p` over the current arcs.
    fn region(&self, p: usize, euler: i64) -> Region {
        let (surf, loops, arcs) = (self.surf, self.loops, &self.arcs);
        let (l0, l1) = (loops.patch_off[p] as usize, loops.patch_off[p + 1] as usize);
        let mut rl = Vec::with_capacity(l1 - l0);
        let mut chords = Vec::new();
        for l in l0..l1 {
            let (a0, a1) = (arcs.loop_off[l] as usize, arcs.loop_off[l + 1] as usize);
            let ids: Vec<u32> = (a0..a1)
                .map(|a| self.anchors.id[arcs.vertex(surf, loops, a, 0) as usize])
                .collect();
            for i in 0..ids.len() {
                chords.push((ids[i], ids[(i + 1) % ids.len()]));
            }
            rl.push(ids);
        }
        Region {
            chord_keys: chords.iter().map(|&(a, b)| edge_key(a, b)).collect(),
            loops: rl,
            chords,
            euler,
            normal: self.planes[surf.patch_label[p] as usize].normal,
        }
    }

    /// Floods, triangulates and checks every patch, then refines the failing ones until every
    /// patch passes or [`MAX_ROUNDS`] rounds were made; once every patch passes, runs the
    /// deviation rounds (if any), each followed by at most [`MAX_FIXES_AFTER_DEVIATION`]
    /// rounds of fixes, else undone (and after [`MAX_UNDONE_ROUNDS`] such, no more). Returns
    /// the patches that still fail (none once the deviation rounds started).
    pub fn run(&mut self) -> Vec<usize> {
        let np = self.surf.num_patches();
        let all: Vec<usize> = (0..np).collect();
        self.retriangulate(&all, &Usage::default());
        self.recheck(&all);
        for p in 0..np {
            if let Some(f) = &self.status[p] {
                self.counts.count_defect(f.defect);
            }
        }
        let mut usage = Usage::new(&self.tris);
        // the patches whose clashes may have changed since the last look (all: `None`)
        let mut changed: Option<Vec<usize>> = None;
        let mut round = 0;
        // deviation rounds made (those undone too), and fix rounds since the last one
        let mut deviation_rounds = 0;
        let mut since = 0;
        // the state before the last deviation round, every region valid; and a state no longer
        // needed, whose buffers the next snapshot reuses
        let mut valid: Option<(Self, Usage)> = None;
        let mut spare: Option<(Self, Usage)> = None;
        loop {
            let mut failing = self.failing(&usage, changed.as_deref());
            // the first triangulation may take MAX_ROUNDS rounds of fixes, each deviation round
            // MAX_FIXES_AFTER_DEVIATION more
            let exhausted = if deviation_rounds == 0 {
                round >= MAX_ROUNDS
            } else {
                since >= self.fix_budget
            };
            if !failing.is_empty() && exhausted {
                if let Some((before, u)) = valid.take() {
                    // the last deviation round cannot be made valid: undo it, and add no more
                    // deviation anchors to the regions failing now nor to their neighbours
                    let mut frozen = std::mem::take(&mut self.frozen);
                    for &p in &failing {
                        for &a in self.regions[p].loops.iter().flatten() {
                            for q in self.patches_at(self.anchors.cv[a as usize]) {
                                frozen[q] = true;
                            }
                        }
                    }
                    let undone = self.counts.undone_deviation_rounds + 1;
                    let failed = (
                        std::mem::replace(self, before),
                        std::mem::replace(&mut usage, u),
                    );
                    spare = Some(failed);
                    self.frozen = frozen;
                    self.counts.undone_deviation_rounds = undone;
                    failing.clear();
                }
            }
            if failing.is_empty()
                && deviation_rounds < MAX_DEVIATION_ROUNDS
                && self.counts.undone_deviation_rounds < MAX_UNDONE_ROUNDS
            {
                // valid: refine where the output strays from the input
                if let Some((tol, measure)) = self.deviation {
                    // (valid now: the last snapshot is not needed any more, its buffers are
                    // reused)
                    let before = match valid.take().or_else(|| spare.take()) {
                        Some((mut m, mut u)) => {
                            m.clone_from(self);
                            u.clone_from(&usage);
                            (m, u)
                        }
                        None => (self.clone(), usage.clone()),
                    };
                    let (reflood, moved) = self.refine_deviation(tol, measure);
                    if reflood.is_empty() && moved.is_empty() {
                        spare = Some(before);
                    } else {
                        valid = Some(before);
                        deviation_rounds += 1;
                        since = 0;
                        // every region was valid: the fallbacks count failures afresh
                        self.fails.fill(0);
                        self.counts.deviation_rounds += 1;
                        let check = self.around(&reflood, &[], &moved);
                        self.retriangulate(&reflood, &usage);
                        self.recheck(&check);
                        let touched = usage.refresh(&self.tris);
                        changed = Some(self.changed(&check, &touched));
                        continue;
                    }
                }
            }
            if failing.is_empty() || exhausted {
                self.counts.rounds = round;
                self.counts.refined_regions = self.refined.iter().filter(|&&f| f).count();
                self.counts.steiner_regions = self.steiner.iter().filter(|&&s| s).count();
                self.counts.closed_handles = self.handles.iter().map(|&h| h as usize).sum();
                return failing;
            }
            round += 1;
            since += 1;
            let (reflood, moved, fresh) = self.fix(&failing, &usage);
            let check = self.around(&reflood, &fresh, &moved);
            self.retriangulate(&reflood, &usage);
            self.recheck(&check);
            let touched = usage.refresh(&self.tris);
            changed = Some(self.changed(&check, &touched));
        }
    }

    /// The patches to re-check after a round: those re-flooded, those given a fresh
    /// triangulation, and the regions around anchors that moved (geometry only); ascending.
    fn around(&self, reflood: &[usize], fresh: &[usize], moved: &[u32]) -> Vec<usize> {
        let mut check: Vec<usize> = reflood.to_vec();
        check.extend_from_slice(fresh);
        for &a in moved {
            check.extend(self.patches_at(self.anchors.cv[a as usize]));
        }
        check.sort_unstable();
        check.dedup();
        check
    }

    /// The failing patches, in order: their own check failed, or they clash with another
    /// region (recorded in `status`). The clashes are looked for again in the patches
    /// `changed` (ascending; all: `None`), those re-checked or with a triangle at an anchor
    /// whose use counts changed ([`Mesher::changed`]); elsewhere nothing they depend on
    /// changed, so they are what they were.
    fn failing(&mut self, usage: &Usage, changed: Option<&[usize]>) -> Vec<usize> {
        match changed {
            None => (0..self.surf.num_patches()).for_each(|p| self.clash(usage, p)),
            Some(ps) => ps.iter().for_each(|&p| self.clash(usage, p)),
        }
        (0..self.surf.num_patches())
            .filter(|&p| self.status[p].is_some())
            .collect()
    }

    /// The patches whose clashes [`Mesher::failing`] looks for after a round: those
    /// re-checked (`check`) and those around the anchors `touched` ([`Usage::refresh`]).
    fn changed(&self, check: &[usize], touched: &[u32]) -> Vec<usize> {
        let surf = self.surf;
        let mut mark = vec![false; surf.num_patches()];
        for &p in check {
            mark[p] = true;
        }
        for &a in touched {
            for &c in surf.corners_of(self.anchors.cv[a as usize]) {
                mark[surf.patch[(c / 3) as usize] as usize] = true;
            }
        }
        (0..mark.len()).filter(|&p| mark[p]).collect()
    }

    /// Records in `status` whether patch `p`, unless its own check failed, clashes with
    /// another region.
    fn clash(&mut self, usage: &Usage, p: usize) {
        if self.status[p]
            .as_ref()
            .is_some_and(|f| f.defect == Defect::Conflict)
        {
            self.status[p] = None;
        }
        if self.status[p].is_none() {
            if let Some(t) = usage.conflict(&self.tris[p], &self.regions[p]) {
                self.status[p] = Some(Failure {
                    defect: Defect::Conflict,
                    tris: vec![t],
                });
            }
        }
        if self.status[p].is_none() {
            let tris = usage.pinch(p, &self.tris[p]);
            if !tris.is_empty() {
                self.status[p] = Some(Failure {
                    defect: Defect::Vertex,
                    tris,
                });
            }
        }
    }

    /// Patches with a face at cut vertex `v`.
    fn patches_at(&self, v: u32) -> Vec<usize> {
        let mut out: Vec<usize> = self
            .surf
            .corners_of(v)
            .iter()
            .map(|&c| self.surf.patch[(c / 3) as usize] as usize)
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Re-floods and re-extracts the patches `ps` (ascending), or re-triangulates them in
    /// their plane.
    fn retriangulate(&mut self, ps: &[usize], usage: &Usage) {
        let (surf, loops) = (self.surf, self.loops);
        // patches flooded before only move the cells around their new anchors
        let flood: Vec<(usize, Flood)> = ps
            .par_iter()
            .filter(|&&p| matches!(self.mode[p], Mode::Flood | Mode::Exploded))
            .map(|&p| {
                let (c, id) = (&self.coloring, &self.anchors.id);
                let f = if self.flooded[p] {
                    Flood::Updates(c.reflood_patch(surf, &self.inner, id, p, &self.seeds[p]))
                } else {
                    Flood::Full(c.flood_patch(surf, loops, &self.inner, id, p))
                };
                (p, f)
            })
            .collect();
        for (p, f) in flood {
            match f {
                Flood::Full(f) => self.coloring.store(&self.inner, p, f),
                Flood::Updates(u) => self.coloring.store_updates(&u),
            }
            self.flooded[p] = true;
        }
        for &p in ps {
            self.seeds[p].clear();
        }
        let this = &*self;
        let out: Vec<Triangulation> = ps
            .par_iter()
            .map(|&p| match this.mode[p] {
                Mode::Planar => this.planar(p, usage).unwrap_or_default(),
                Mode::Collapsed => {
                    if let Some(t) = this.insert_anchors(p) {
                        return t;
                    }
                    let c = this.collapse(p, usage);
                    if c.kept.is_empty() {
                        let tris = c
                            .tris
                            .iter()
                            .map(|t| t.map(|v| this.anchors.id[v as usize]));
                        let n = c.tris.len();
                        (tris.collect(), c.refs, vec![NONE; n])
                    } else {
                        // more anchors needed first (the next round adds them)
                        Default::default()
                    }
                }
                Mode::Flood | Mode::Exploded => {
                    let mut t = Vec::new();
                    let dual = this.coloring.extract(surf, surf.faces_of(p), &mut t);
                    let r = cdt::references(
                        surf,
                        loops,
                        &this.arcs,
                        &this.coloring,
                        &this.anchors.id,
                        &this.anchors.cv,
                        p,
                        &t,
                    );
                    (t, r, dual)
                }
            })
            .collect();
        for (&p, (t, r, d)) in ps.iter().zip(out) {
            self.tris[p] = t;
            self.refs[p] = r;
            self.dual[p] = d;
        }
    }

    /// Checks the patches `ps` on their own (not against each other).
    fn recheck(&mut self, ps: &[usize]) {
        let this = &*self;
        let status: Vec<Result<u32, Failure>> = ps
            .par_iter()
            .map(|&p| {
                let r = &this.regions[p];
                check_region(
                    &this.tris[p],
                    &this.refs[p],
                    &r.chords,
                    r.euler,
                    &this.anchors.pos,
                )
            })
            .collect();
        for (&p, s) in ps.iter().zip(status) {
            self.dev_clean[p] = false;
            match s {
                Ok(h) => {
                    self.handles[p] = h;
                    self.status[p] = None;
                }
                Err(f) => self.status[p] = Some(f),
            }
        }
    }
}

/// Euler characteristic of patch `p`, which has `verts` vertices.
fn euler(surf: &Surface, loops: &Loops, p: usize, verts: usize) -> i64 {
    let faces = surf.faces_of(p);
    let boundary_he: usize = (loops.patch_off[p] as usize..loops.patch_off[p + 1] as usize)
        .map(|l| loops.of(l).len())
        .sum();
    let edges = (3 * faces.len() + boundary_he) / 2;
    verts as i64 - edges as i64 + faces.len() as i64
}

/// Cut vertex → whether it is the corner opposite the longest edge of a zero-area face.
fn flat_middles(surf: &Surface) -> Vec<bool> {
    let mut out = vec![false; surf.num_vertices()];
    let middles: Vec<u32> = (0..surf.face_ok.len())
        .into_par_iter()
        .filter_map(|f| {
            if !surf.flat[f] {
                return None;
            }
            let c = [0, 1, 2].map(|i| surf.cv[3 * f + i]);
            let q = c.map(|v| surf.pos[v as usize]);
            Some(c[(longest_edge(&q) + 2) % 3])
        })
        .collect();
    for v in middles {
        out[v as usize] = true;
    }
    out
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    use crate::meshing::anchors::boundary_loops;
    use crate::meshing::surface::Surface;
    use crate::{shapes, MetricKind, ModelOptions, PartitionOptions};

    fn mesher_for(mesh: &crate::TriMesh, k: usize) -> (Surface, Vec<Plane>) {
        let options = PartitionOptions {
            k: Some(k),
            model: ModelOptions {
                metric: MetricKind::L21,
                ..Default::default()
            },
            ..Default::default()
        };
        let (p, _) = crate::partition(mesh, &options).unwrap();
        let surf = Surface::new(mesh, &p.labels);
        let planes = p.proxies.iter().map(crate::proxy::Proxy::plane).collect();
        (surf, planes)
    }

    /// Arcs rebuilt for the patches around new loop anchors equal arcs built from scratch.
    #[test]
    fn arcs_rebuilt_locally_equal_arcs_built_whole() {
        let mesh = shapes::torus(2.0, 0.6, 32, 16);
        let (surf, planes) = mesher_for(&mesh, 20);
        let loops = boundary_loops(&surf).unwrap();
        let input = OnceLock::new();
        let m = Mesher::new(
            &mesh,
            &input,
            &surf,
            &loops,
            &planes,
            &MeshingOptions::default(),
            1.0,
        );
        let mut is_anchor = m.is_anchor.clone();
        let mut around = Vec::new();
        // every 3rd vertex of the first loop not yet an anchor becomes one
        for &h in loops.of(0).iter().step_by(3) {
            let v = surf.from(h);
            if !is_anchor[v as usize] {
                is_anchor[v as usize] = true;
                around.extend(m.patches_at(v));
            }
        }
        around.sort_unstable();
        around.dedup();
        // some patches' arcs are copied, not rebuilt
        assert!(!around.is_empty() && around.len() < surf.num_patches());
        let local = m.arcs.rebuilt(&surf, &loops, &is_anchor, &around);
        let whole = Arcs::new(&surf, &loops, &is_anchor);
        assert!(whole.count() > m.arcs.count());
        assert_eq!(local.lp, whole.lp);
        assert_eq!(local.start, whole.start);
        assert_eq!(local.len, whole.len);
        assert_eq!(local.loop_off, whole.loop_off);
    }

    /// Stokes: the references of a flooded region's triangles add up to the region's own area
    /// vector (interior paths cancel pairwise, chords are the region boundary).
    #[test]
    fn references_add_up_to_the_region_area_vector() {
        for (mesh, k) in [
            (shapes::icosphere(3), 12),
            (shapes::torus(2.0, 0.6, 32, 16), 20),
        ] {
            let (surf, planes) = mesher_for(&mesh, k);
            let loops = boundary_loops(&surf).unwrap();
            let input = OnceLock::new();
            let mut m = Mesher::new(
                &mesh,
                &input,
                &surf,
                &loops,
                &planes,
                &MeshingOptions::default(),
                1.0,
            );
            assert!(m.run().is_empty());
            for p in 0..surf.num_patches() {
                if m.mode[p] != Mode::Flood {
                    continue;
                }
                let area = surf.faces_of(p).iter().fold([0.0; 3], |s, &f| {
                    let q = [0, 1, 2].map(|i| surf.pos[surf.cv[3 * f as usize + i] as usize]);
                    geometry::add(s, geometry::triangle_area_vector(q[0], q[1], q[2]))
                });
                let sum = m.refs[p].iter().fold([0.0; 3], |s, &r| geometry::add(s, r));
                let err = geometry::distance(area, sum);
                assert!(
                    err < 1e-9 * geometry::norm(area).max(1e-3),
                    "patch {p}: {err:e}"
                );
            }
        }
    }

    /// An anchor whose cell lies inside one other cell gets no triangle (the tip of a needle,
    /// anchored after a vertex at its foot, whose cell takes the whole ring): the deviation
    /// round measures it like any vertex and anchors two vertices around its cell, after which
    /// its cell meets three and it is a vertex of the output.
    #[test]
    fn an_anchor_no_triangle_uses_is_measured_and_split_around() {
        let flat = shapes::grid(16);
        let mut pos = flat.positions().to_vec();
        let centre = (0..pos.len())
            .min_by(|&a, &b| {
                let d = |v: usize| geometry::distance(pos[v], [0.5, 0.5, 0.0]);
                d(a).total_cmp(&d(b))
            })
            .unwrap();
        // a needle 8 grid steps tall
        pos[centre][2] = 0.5;
        let mesh = crate::TriMesh::new(pos, flat.triangles().to_vec()).unwrap();
        let (surf, planes) = mesher_for(&mesh, 1);
        let loops = boundary_loops(&surf).unwrap();
        let input = OnceLock::new();
        let options = MeshingOptions {
            chord: ChordCriterion::Deviation { threshold: 0.01 },
            ..Default::default()
        };
        let diagonal = mesh.diagonal();
        let mut m = Mesher::new(&mesh, &input, &surf, &loops, &planes, &options, diagonal);
        let all: Vec<usize> = (0..surf.num_patches()).collect();
        m.retriangulate(&all, &Usage::default());
        let tip = (0..surf.pos.len() as u32)
            .find(|&v| surf.pos[v as usize][2] > 0.4)
            .unwrap();
        let ring: Vec<u32> = {
            let cv = &surf.cv;
            let mut r: Vec<u32> = surf
                .corners_of(tip)
                .iter()
                .flat_map(|&c| (0..3).map(move |i| cv[3 * (c / 3) as usize + i]))
                .filter(|&w| w != tip)
                .collect();
            r.sort_unstable();
            r.dedup();
            r
        };
        let used = |m: &Mesher, v: u32| {
            let a = m.anchors.id[v as usize];
            a != NONE && m.tris.iter().flatten().any(|t| t.contains(&a))
        };
        let insert = |m: &mut Mesher, mut new: Vec<u32>| {
            let (mut reflood, mut moved) = (Vec::new(), Vec::new());
            m.insert_new(&mut new, &FastSet::default(), &mut reflood, &mut moved);
            reflood.sort_unstable();
            reflood.dedup();
            let usage = Usage::new(&m.tris);
            m.retriangulate(&reflood, &usage);
        };
        insert(&mut m, vec![ring[0], tip]);
        assert!(!used(&m, tip), "the tip's cell is an island: no triangle");
        let (new, _) = m.deviation_round(0.01 * diagonal, Measure::BothWays);
        let around: Vec<u32> = new.iter().copied().filter(|v| ring.contains(v)).collect();
        assert!(around.len() >= 2, "{new:?} around {ring:?}");
        insert(&mut m, new);
        assert!(used(&m, tip), "the tip is a vertex of the output");
    }

    /// A deviation round whose fixes do not make every region valid within the budget is
    /// undone: with no fix round allowed, every round that broke a region is, and the output
    /// stays valid.
    #[test]
    fn deviation_rounds_that_break_a_region_are_undone() {
        let mesh = shapes::torus(2.0, 0.6, 48, 24);
        let (surf, planes) = mesher_for(&mesh, 12);
        let loops = boundary_loops(&surf).unwrap();
        let input = OnceLock::new();
        let options = MeshingOptions {
            chord: ChordCriterion::Deviation { threshold: 0.002 },
            ..Default::default()
        };
        let diagonal = mesh.diagonal();
        let mesher = || Mesher::new(&mesh, &input, &surf, &loops, &planes, &options, diagonal);
        let mut m = mesher();
        m.fix_budget = 0;
        assert!(m.run().is_empty());
        assert!(m.counts.undone_deviation_rounds > 0, "{:?}", m.counts);
        assert!(m.counts.deviation_rounds > 0, "{:?}", m.counts);
        // valid: every region passes its own checks and the checks across regions
        let all: Vec<usize> = (0..surf.num_patches()).collect();
        m.recheck(&all);
        assert!(m.failing(&Usage::new(&m.tris), None).is_empty());
        // the default budget needs no undo here, and refines at least as far
        let mut free = mesher();
        assert!(free.run().is_empty());
        assert_eq!(free.counts.undone_deviation_rounds, 0);
        assert!(free.counts.deviation_anchors >= m.counts.deviation_anchors);
    }

    /// Adding an anchor and updating the flood incrementally gives the flood from scratch.
    #[test]
    fn incremental_flood_equals_a_full_flood() {
        // a jittered grid, one region: no distance ties
        let g = shapes::grid(24);
        let mut state = 12345u64;
        let mut jitter = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 0.01
        };
        let positions: Vec<Vec3> = g
            .positions()
            .iter()
            .map(|p| {
                let inner = p[0] > 0.0 && p[0] < 1.0 && p[1] > 0.0 && p[1] < 1.0;
                if inner {
                    [p[0] + jitter(), p[1] + jitter(), jitter()]
                } else {
                    *p
                }
            })
            .collect();
        let mesh = crate::TriMesh::new(positions, g.triangles().to_vec()).unwrap();
        let surf = Surface::new(&mesh, &vec![0; mesh.num_faces()]);
        let loops = boundary_loops(&surf).unwrap();
        let planes = vec![Plane {
            point: [0.5, 0.5, 0.0],
            normal: [0.0, 0.0, 1.0],
        }];
        let input = OnceLock::new();
        let mut m = Mesher::new(
            &mesh,
            &input,
            &surf,
            &loops,
            &planes,
            &MeshingOptions::default(),
            1.0,
        );
        m.retriangulate(&[0], &Usage::default());
        // two interior anchors, one at a time, incrementally
        for v in [m.inner.of(0)[100], m.inner.of(0)[333]] {
            m.push_anchor(v, 1.0);
            m.seeds[0].push(v);
            m.retriangulate(&[0], &Usage::default());
        }
        let fresh = m
            .coloring
            .flood_patch(&surf, &loops, &m.inner, &m.anchors.id, 0);
        let mut full = m.coloring.clone();
        full.store(&m.inner, 0, fresh);
        for &v in m.inner.of(0) {
            let v = v as usize;
            assert_eq!(m.coloring.color[v], full.color[v], "vertex {v}");
            assert!((m.coloring.dist[v] - full.dist[v]).abs() < 1e-12);
        }
    }
}
