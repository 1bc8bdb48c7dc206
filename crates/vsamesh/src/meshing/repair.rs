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

use super::anchors::{self, Loops, SHIFT_LIMIT};
use super::cdt::{self, Coloring, Interiors};
use super::check::{check_region, Defect, Failure};
use super::chords::{self, Arcs};
use super::collapse::{self, Collapsed};
use super::planar;
use super::split::Plane;
use super::surface::{Surface, NONE};
use super::validate::{face_state, longest_edge, FaceState};
use super::{edge_key, FastMap, FastSet, MeshingOptions, RepairCounts};
use crate::geometry::{self, Vec3};
use rayon::prelude::*;

/// Most refinement rounds after the first triangulation.
pub const MAX_ROUNDS: usize = 48;

/// Failed rounds of a region after which a defect of the whole region (topology) gets an anchor
/// in every large cell at once instead of one at the farthest vertex.
pub const SAMPLE_AFTER: u8 = 3;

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
#[derive(Debug, Clone)]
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

/// The anchors: cut vertex and position of each, and the inverse map.
#[derive(Debug, Clone, Default)]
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

/// The meshing state of every patch, refined in place.
pub(crate) struct Mesher<'a> {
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
    fails: Vec<u8>,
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
    /// Fallbacks used.
    pub counts: RepairCounts,
}

/// Global use counts of undirected edges and of anchor triples, and the anchors where the
/// regions' triangles meet in more than one fan.
#[derive(Default, Clone)]
struct Usage {
    edges: FastMap<u64, u32>,
    triples: FastMap<[u32; 3], u32>,
    /// Pinched anchor → the highest-numbered patch with a triangle there (the one refined).
    pinched: FastMap<u32, u32>,
}

fn sorted(t: &[u32; 3]) -> [u32; 3] {
    let mut s = *t;
    s.sort_unstable();
    s
}

impl Usage {
    fn new(tris: &[Vec<[u32; 3]>]) -> Self {
        let mut u = Usage::default();
        for t in tris.iter().flatten() {
            for i in 0..3 {
                *u.edges.entry(edge_key(t[i], t[(i + 1) % 3])).or_insert(0) += 1;
            }
            *u.triples.entry(sorted(t)).or_insert(0) += 1;
        }
        u.pinched = pinched(tris);
        u
    }

    /// The triangles of `tris` (patch `p`) at an anchor where the triangles of all regions
    /// form more than one fan, when `p` is the patch to refine there.
    fn pinch(&self, p: usize, tris: &[[u32; 3]]) -> Vec<u32> {
        if self.pinched.is_empty() {
            return Vec::new();
        }
        (0..tris.len() as u32)
            .filter(|&t| {
                tris[t as usize]
                    .iter()
                    .any(|v| self.pinched.get(v).is_some_and(|&q| q as usize == p))
            })
            .collect()
    }

    /// The first triangle of `tris` (region `r`) that clashes with another region's: a
    /// non-chord edge used elsewhere (an interior edge is used twice by its own region, a chord
    /// once by each side), or an anchor triple used twice.
    fn conflict(&self, tris: &[[u32; 3]], r: &Region) -> Option<u32> {
        tris.iter()
            .position(|t| {
                self.triples.get(&sorted(t)).copied().unwrap_or(0) > 1
                    || (0..3).any(|i| {
                        let k = edge_key(t[i], t[(i + 1) % 3]);
                        !r.chord_keys.contains(&k) && self.edges.get(&k).copied().unwrap_or(0) > 2
                    })
            })
            .map(|t| t as u32)
    }
}

/// Anchors around which the triangles of all patches (`tris[p]`) form more than one fan (their
/// link has several components: a pinched, non-manifold vertex of the output), each with the
/// highest-numbered patch that has a triangle there.
fn pinched(tris: &[Vec<[u32; 3]>]) -> FastMap<u32, u32> {
    // (anchor, link edge, patch)
    let mut corners: Vec<(u32, u32, u32, u32)> = tris
        .iter()
        .enumerate()
        .flat_map(|(p, ts)| {
            ts.iter().flat_map(move |t| {
                (0..3).map(move |i| (t[i], t[(i + 1) % 3], t[(i + 2) % 3], p as u32))
            })
        })
        .collect();
    corners.sort_unstable();
    let mut out = FastMap::default();
    let (mut local, mut parent): (Vec<u32>, Vec<usize>) = (Vec::new(), Vec::new());
    fn root(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    for fan in corners.chunk_by(|a, b| a.0 == b.0) {
        local.clear();
        local.extend(fan.iter().flat_map(|c| [c.1, c.2]));
        local.sort_unstable();
        local.dedup();
        parent.clear();
        parent.extend(0..local.len());
        let mut components = local.len();
        for c in fan {
            let (Ok(a), Ok(b)) = (local.binary_search(&c.1), local.binary_search(&c.2)) else {
                continue;
            };
            let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
            if ra != rb {
                parent[ra] = rb;
                components -= 1;
            }
        }
        if components > 1 {
            let top = fan.iter().map(|c| c.3).max().unwrap_or(0);
            out.insert(fan[0].0, top);
        }
    }
    out
}

impl<'a> Mesher<'a> {
    /// Anchors, chords, anchor positions and regions of the patches of `surf`, not yet
    /// triangulated.
    pub fn new(
        surf: &'a Surface,
        loops: &'a Loops,
        planes: &'a [Plane],
        options: &MeshingOptions,
        diagonal: f64,
    ) -> Self {
        let mut counts = RepairCounts::default();
        let mut is_anchor = anchors::junctions(surf, loops);
        counts.loop_anchors = anchors::ensure_loop_anchors(surf, loops, &mut is_anchor);
        // the chords and the interior vertices of the patches are independent
        let ((arcs, by_chord, by_fixup), inner) = rayon::join(
            || chords::subdivide(surf, loops, &mut is_anchor, planes, options.chord, diagonal),
            || cdt::interiors(surf, loops),
        );
        counts.chord_anchors = by_chord;
        counts.fixup_anchors = by_fixup;
        let nv = surf.num_vertices();
        let np = surf.num_patches();
        let mut m = Mesher {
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
            collapses: vec![0; np],
            steiner: vec![false; np],
            flooded: vec![false; np],
            seeds: vec![Vec::new(); np],
            flat_middle: flat_middles(surf),
            status: vec![None; np],
            handles: vec![0; np],
            counts,
        };
        for v in 0..nv {
            if m.is_anchor[v] {
                m.push_anchor(v as u32, f64::INFINITY);
            }
        }
        m.update_limits();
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

    /// Sets the limit of every boundary anchor to its shortest chord (input positions); returns
    /// the anchors whose limit shrank.
    fn update_limits(&mut self) -> Vec<u32> {
        let (surf, loops) = (self.surf, self.loops);
        let mut shortest = vec![f64::INFINITY; self.anchors.cv.len()];
        for a in 0..self.arcs.count() {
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
    /// patch passes or [`MAX_ROUNDS`] rounds were made. Returns the patches that still fail.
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
        let mut round = 0;
        loop {
            let failing = self.failing(&usage);
            if failing.is_empty() || round >= MAX_ROUNDS {
                self.counts.rounds = round;
                self.counts.refined_regions = self.fails.iter().filter(|&&f| f > 0).count();
                self.counts.steiner_regions = self.steiner.iter().filter(|&&s| s).count();
                self.counts.closed_handles = self.handles.iter().map(|&h| h as usize).sum();
                return failing;
            }
            round += 1;
            let (reflood, moved, fresh) = self.fix(&failing, &usage);
            // regions around moved anchors: geometry only
            let mut check: Vec<usize> = reflood.clone();
            check.extend(fresh);
            for &a in &moved {
                check.extend(self.patches_at(self.anchors.cv[a as usize]));
            }
            check.sort_unstable();
            check.dedup();
            self.retriangulate(&reflood, &usage);
            self.recheck(&check);
            usage = Usage::new(&self.tris);
        }
    }

    /// The failing patches, in order: their own check failed, or they clash with another
    /// region (recorded in `status`).
    fn failing(&mut self, usage: &Usage) -> Vec<usize> {
        let mut out = Vec::new();
        for p in 0..self.surf.num_patches() {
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
            if self.status[p].is_some() {
                out.push(p);
            }
        }
        out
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
            match s {
                Ok(h) => {
                    self.handles[p] = h;
                    self.status[p] = None;
                }
                Err(f) => self.status[p] = Some(f),
            }
        }
    }

    /// Use counts of the edges of patch `p`'s current triangles.
    fn own_edges(&self, p: usize) -> FastMap<u64, u32> {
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
    fn planar(&self, p: usize, usage: &Usage) -> Option<Triangulation> {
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
    fn collapse(&self, p: usize, usage: &Usage) -> Collapsed {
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
    fn insert_anchors(&self, p: usize) -> Option<Triangulation> {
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

    /// Decides and applies the fixes of one round for the `failing` patches (ascending).
    /// Returns the patches to re-triangulate, the anchors that moved, and the patches just
    /// collapsed (triangulated already: to check only).
    fn fix(&mut self, failing: &[usize], usage: &Usage) -> (Vec<usize>, Vec<u32>, Vec<usize>) {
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
        self.counts.planar += planar_done.len();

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
        // new anchors: interior ones re-flood their patch, boundary ones split their arcs; the
        // refinement never anchors the middle vertex of a zero-area input face (that face could
        // then only give a zero-area triangle), the simplification's leftovers excepted
        new_anchors.retain(|&v| !self.flat_middle[v as usize] || required.contains(&v));
        new_anchors.sort_unstable();
        new_anchors.dedup();
        let mut on_arcs = false;
        for &v in &new_anchors {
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
            self.arcs = Arcs::new(self.surf, self.loops, &self.is_anchor);
            for a in self.update_limits() {
                if self.place(a) {
                    moved.push(a);
                }
            }
        }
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
            let (surf, loops) = (self.surf, self.loops);
            let (mut cum, mut changed) = (Vec::new(), Vec::new());
            for &p in &reflood {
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
        reflood.retain(|p| fresh.binary_search(p).is_err());
        (reflood, moved, fresh)
    }

    /// Chooses the anchors to add (`new_anchors`, cut vertices) or pin (`pins`) for patch `p`
    /// failing with `failure` (see the module documentation).
    fn fix_region(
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
    fn cell_farthest(&self, p: usize) -> Vec<u32> {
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

    /// The fix for triangle `t` of patch `p` clashing with another region: an edge `ab` that
    /// both use inside (the output would have four faces at it) is broken in the region where
    /// cells `a` and `b` share the shortest boundary, by an anchor in the middle of that
    /// boundary; an anchor triple used twice, in the higher-numbered region, at the triangle's
    /// dual vertex. Both regions come to the same decision, so whichever fails first applies it.
    fn fix_conflict(&self, p: usize, t: usize, usage: &Usage, new_anchors: &mut Vec<u32>) {
        let tri = self.tris[p][t];
        let region = &self.regions[p];
        for i in 0..3 {
            let (a, b) = (tri[i], tri[(i + 1) % 3]);
            let k = edge_key(a, b);
            if region.chord_keys.contains(&k) || usage.edges.get(&k).copied().unwrap_or(0) <= 2 {
                continue;
            }
            // the regions using ab inside that can break it, and the a|b boundary length there
            let mut best: Option<(usize, std::cmp::Reverse<usize>, u32)> = None;
            for q in self.patches_at(self.anchors.cv[a as usize]) {
                let uses = self.tris[q]
                    .iter()
                    .any(|u| (0..3).any(|j| edge_key(u[j], u[(j + 1) % 3]) == k));
                if !uses || self.regions[q].chord_keys.contains(&k) {
                    continue;
                }
                if let (n, Some(v)) = self.crossings(q, a, b) {
                    let key = (n, std::cmp::Reverse(q), v);
                    if best.is_none_or(|b| key < b) {
                        best = Some(key);
                    }
                }
            }
            // the decision is the same whichever of the regions makes it
            if let Some((_, _, v)) = best {
                new_anchors.push(v);
                return;
            }
        }
        // an anchor triple used twice: the highest region that can break it gives way
        let key = sorted(&tri);
        let last = self
            .patches_at(self.anchors.cv[tri[0] as usize])
            .into_iter()
            .filter_map(|q| {
                let u = self.tris[q].iter().position(|u| sorted(u) == key)?;
                self.dual_vertex(q, u).map(|v| (q, v))
            })
            .max();
        if let Some((_, v)) = last {
            new_anchors.push(v);
        }
    }

    /// The number of input edges of patch `p` joining cells `a` and `b`, and the vertex to
    /// anchor in the middle of their boundary: the end, not an anchor, farthest from its anchor,
    /// of the cheapest such edge (the one the shortest path from `a` to `b` crosses).
    fn crossings(&self, p: usize, a: u32, b: u32) -> (usize, Option<u32>) {
        self.cheapest_cell_edge(p, |cx, cy| (cx == a && cy == b) || (cx == b && cy == a))
    }

    /// Over the input edges of patch `p` whose end colours `(cx, cy)` pass `accept`: their
    /// number, and the end (not an anchor) farthest from its anchor of the cheapest one — the
    /// edge the shortest path between the two cells crosses (cost: distance of one end to its
    /// anchor + edge length + distance of the other end; ties by vertex ids).
    fn cheapest_cell_edge(
        &self,
        p: usize,
        accept: impl Fn(u32, u32) -> bool,
    ) -> (usize, Option<u32>) {
        let (surf, col) = (self.surf, &self.coloring);
        let mut n = 0;
        let mut best: Option<(f64, u32, u32)> = None;
        for &f in surf.faces_of(p) {
            for i in 0..3 {
                let (x, y) = (
                    surf.cv[3 * f as usize + i],
                    surf.cv[3 * f as usize + (i + 1) % 3],
                );
                if !accept(col.color[x as usize], col.color[y as usize]) {
                    continue;
                }
                n += 1;
                let cost = col.dist[x as usize]
                    + geometry::distance(surf.pos[x as usize], surf.pos[y as usize])
                    + col.dist[y as usize];
                if best.is_none_or(|b| (cost, x.min(y), x.max(y)) < b) {
                    best = Some((cost, x.min(y), x.max(y)));
                }
            }
        }
        let v = best.and_then(|(_, x, y)| {
            [x, y]
                .into_iter()
                .filter(|&v| !self.is_anchor[v as usize])
                .max_by(|&u, &v| col.dist[u as usize].total_cmp(&col.dist[v as usize]))
        });
        (n, v)
    }

    /// For a triangulation of patch `p` in several pieces: the vertex to anchor in the middle of
    /// the cheapest cell boundary between two pieces (a new cell there joins them).
    fn link_components(&self, p: usize) -> Option<u32> {
        let tris = &self.tris[p];
        if tris.is_empty() {
            return None;
        }
        let mut by_edge: FastMap<u64, u32> = FastMap::default();
        for (i, t) in tris.iter().enumerate() {
            for j in 0..3 {
                by_edge.insert(
                    (u64::from(t[j]) << 32) | u64::from(t[(j + 1) % 3]),
                    i as u32,
                );
            }
        }
        let mut comp = vec![NONE; tris.len()];
        let mut stack = Vec::new();
        let mut pieces = 0;
        for s in 0..tris.len() {
            if comp[s] != NONE {
                continue;
            }
            comp[s] = pieces;
            stack.push(s);
            while let Some(x) = stack.pop() {
                let t = tris[x];
                for j in 0..3 {
                    let twin = (u64::from(t[(j + 1) % 3]) << 32) | u64::from(t[j]);
                    if let Some(&y) = by_edge.get(&twin) {
                        if comp[y as usize] == NONE {
                            comp[y as usize] = pieces;
                            stack.push(y as usize);
                        }
                    }
                }
            }
            pieces += 1;
        }
        if pieces < 2 {
            return None;
        }
        // anchor → piece (anchors in no triangle form their own piece)
        let mut piece: FastMap<u32, u32> = FastMap::default();
        for (t, &c) in tris.iter().zip(&comp) {
            for &a in t {
                piece.entry(a).or_insert(c);
            }
        }
        let of = |a: u32| piece.get(&a).copied().unwrap_or(NONE);
        self.cheapest_cell_edge(p, |cx, cy| {
            cx != cy && cx != NONE && cy != NONE && of(cx) != of(cy)
        })
        .1
    }

    /// The fix for an inverted or zero-area triangle `t` of patch `p`.
    /// Pins the displaced anchors of triangle `t` of patch `p` if the triangle is fine at the
    /// anchors' input positions.
    fn pin_displaced(&self, p: usize, t: usize, pins: &mut Vec<u32>) {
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
    fn fix_triangle(&self, p: usize, t: usize, new_anchors: &mut Vec<u32>) {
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
    fn dual_vertex(&self, p: usize, t: usize) -> Option<u32> {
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
    fn farthest(&self, p: usize) -> Option<u32> {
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

    /// Makes every vertex of patch `p` an anchor pinned at its input position (the last
    /// resort: the input faces are then their own triangulation). A vertex in the middle of a
    /// zero-area face (inside the region or on its boundary) stays out unless it is an anchor
    /// already, so that face collapses instead of giving a zero-area triangle.
    /// Returns the anchors already there that moved back to their vertex.
    fn explode(&mut self, p: usize, new_anchors: &mut Vec<u32>) -> Vec<u32> {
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
            if !surf.face_ok[f] {
                return None;
            }
            let c = [0, 1, 2].map(|i| surf.cv[3 * f + i]);
            let q = c.map(|v| surf.pos[v as usize]);
            (face_state(&q, None) == FaceState::Degenerate).then(|| c[(longest_edge(&q) + 2) % 3])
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

    #[test]
    fn pinched_anchors_are_found_across_patches() {
        // a closed fan around 0 (four triangles, two patches): manifold
        let fan = vec![vec![[0, 1, 2], [0, 2, 3]], vec![[0, 3, 4], [0, 4, 1]]];
        assert!(pinched(&fan).is_empty());
        // two fans touching only at 0 (a bow tie across patches 0 and 2): pinched, patch 2
        let bowtie = vec![vec![[0, 1, 2]], vec![], vec![[0, 3, 4]]];
        let p = pinched(&bowtie);
        assert_eq!(p.len(), 1);
        assert_eq!(p.get(&0), Some(&2));
        let usage = Usage::new(&bowtie);
        assert_eq!(usage.pinch(2, &bowtie[2]), vec![0]);
        assert!(usage.pinch(0, &bowtie[0]).is_empty());
        // an open fan (a boundary vertex) is one component
        let open = vec![vec![[0, 1, 2], [0, 2, 3], [0, 3, 4]]];
        assert!(pinched(&open).is_empty());
    }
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
        let planes = p
            .proxies
            .iter()
            .map(|q| Plane {
                center: q.center,
                normal: q.normal,
            })
            .collect();
        (surf, planes)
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
            let mut m = Mesher::new(&surf, &loops, &planes, &MeshingOptions::default(), 1.0);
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
            center: [0.5, 0.5, 0.0],
            normal: [0.0, 0.0, 1.0],
        }];
        let mut m = Mesher::new(&surf, &loops, &planes, &MeshingOptions::default(), 1.0);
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
