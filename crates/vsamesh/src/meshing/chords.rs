//! Chords (paper §4, "Edge Extraction"): the boundary arcs between consecutive anchors, split
//! recursively until each arc is close enough to its straight chord.
//!
//! An *arc* is a stretch of a boundary loop from one anchor to the next; it separates its patch
//! from one other side (a patch, or the mesh boundary). Every arc between two patches exists
//! twice, once in each patch's loop, running opposite ways over the same vertices; it is
//! subdivided once, from the side of the lower patch, so both copies get the same anchors.
//!
//! Subdivision: with `a`, `b` the arc's end anchors and `d` the largest distance of an arc vertex
//! to the segment `ab` (input positions), the arc is split at that vertex while
//! * [`ChordCriterion::Paper`]: `d · sin(N_i, N_j) / |ab|` exceeds the threshold, with `N_i`,
//!   `N_j` the normals of the proxies on both sides. An arc on the mesh boundary has no second
//!   proxy; it uses `sin = 1`, i.e. the boundary curve is treated like a sharp crease, because
//!   it is a silhouette of the output whose shape matters as much as any feature line;
//! * [`ChordCriterion::Balanced`]: `d · sin(N_i, N_j)` exceeds the partition's flatness `ε`
//!   (the largest distance of an input vertex to its region's proxy plane, over all regions;
//!   at least [`FLATNESS_FLOOR`] · diagonal, so that rounding noise on an exactly planar part
//!   splits nothing), or it exceeds [`POST_GAP`] · `ε` and the paper's test holds. An arc that
//!   strays farther than the regions themselves gets more anchors (a border's corner, a
//!   crease's kink between flat regions); one within a quarter of `ε` — as close to its chord
//!   as an output polygon may be to flat — gets none, whatever its shape, for an anchor there
//!   would cost a vertex and bring the output no closer than the regions already are;
//! * [`ChordCriterion::Distance`]: `d / diagonal` exceeds the threshold (diagonal of the input's
//!   bounding box).
//!
//! The subdivision uses an explicit stack of sub-arcs (no recursion).
//!
//! Validity fix-up: two chords over different arcs may join the same two anchors (two regions
//! sharing two anchors through two separate arcs), and an arc may start and end at the same
//! anchor (a loop pinched at an anchor). Either would make a degenerate polygon edge, so such
//! arcs are split at their arc-length midpoint until no pair repeats.

use super::anchors::{self, Loops};
use super::surface::{Surface, NONE};
use super::{ChordCriterion, FastMap, POST_GAP};
use crate::geometry::Plane;
use crate::geometry::{self, Vec3};
use rayon::prelude::*;

/// Smallest flatness bound of [`ChordCriterion::Balanced`], relative to the diagonal (well
/// above the rounding of single-precision coordinates, far below any visible deviation).
const FLATNESS_FLOOR: f64 = 1e-6;

/// The arcs of all loops between consecutive anchor occurrences.
#[derive(Debug, Default)]
pub(crate) struct Arcs {
    /// Arc → loop.
    pub lp: Vec<u32>,
    /// Arc → loop position of its first half-edge.
    pub start: Vec<u32>,
    /// Arc → number of half-edges.
    pub len: Vec<u32>,
    /// Loop → arcs, CSR offsets (`#loops + 1`).
    pub loop_off: Vec<u32>,
}

clone_by_field!(Arcs {
    lp,
    start,
    len,
    loop_off
});

impl Arcs {
    /// Builds the arcs of `loops` given the anchor marks. A loop without anchors gets no arc.
    pub fn new(surf: &Surface, loops: &Loops, is_anchor: &[bool]) -> Self {
        let mut arcs = Arcs {
            loop_off: vec![0],
            ..Default::default()
        };
        let mut at = Vec::new();
        for l in 0..loops.len() {
            arcs.push_loop(surf, loops, is_anchor, l, &mut at);
        }
        arcs
    }

    /// The arcs after anchors were added on the loops of patches `ps` only (any order,
    /// repeats allowed): those loops' arcs are built again, the others' copied. Equal to
    /// [`Arcs::new`] with the new marks.
    pub fn rebuilt(&self, surf: &Surface, loops: &Loops, is_anchor: &[bool], ps: &[usize]) -> Self {
        let mut changed = vec![false; loops.len()];
        for &p in ps {
            changed[loops.patch_off[p] as usize..loops.patch_off[p + 1] as usize].fill(true);
        }
        let mut arcs = Arcs {
            loop_off: vec![0],
            ..Default::default()
        };
        let mut at = Vec::new();
        for (l, &c) in changed.iter().enumerate() {
            if c {
                arcs.push_loop(surf, loops, is_anchor, l, &mut at);
            } else {
                let r = self.loop_off[l] as usize..self.loop_off[l + 1] as usize;
                arcs.lp.extend_from_slice(&self.lp[r.clone()]);
                arcs.start.extend_from_slice(&self.start[r.clone()]);
                arcs.len.extend_from_slice(&self.len[r]);
                arcs.loop_off.push(arcs.lp.len() as u32);
            }
        }
        arcs
    }

    /// Appends the arcs of loop `l` (`at`: scratch).
    fn push_loop(
        &mut self,
        surf: &Surface,
        loops: &Loops,
        is_anchor: &[bool],
        l: usize,
        at: &mut Vec<usize>,
    ) {
        let hes = loops.of(l);
        let n = hes.len();
        at.clear();
        at.extend((0..n).filter(|&i| is_anchor[surf.from(hes[i]) as usize]));
        for (j, &a) in at.iter().enumerate() {
            let b = at[(j + 1) % at.len()];
            let len = if b > a { b - a } else { b + n - a };
            self.lp.push(l as u32);
            self.start.push(a as u32);
            self.len.push(len as u32);
        }
        self.loop_off.push(self.lp.len() as u32);
    }

    /// Number of arcs.
    pub fn count(&self) -> usize {
        self.lp.len()
    }

    /// Half-edge `t` (`0 ≤ t < len`) of arc `a`.
    #[inline]
    pub fn he(&self, loops: &Loops, a: usize, t: usize) -> u32 {
        let hes = loops.of(self.lp[a] as usize);
        hes[(self.start[a] as usize + t) % hes.len()]
    }

    /// Vertex `t` (`0 ≤ t ≤ len`) of arc `a`.
    #[inline]
    pub fn vertex(&self, surf: &Surface, loops: &Loops, a: usize, t: usize) -> u32 {
        if t == self.len[a] as usize {
            surf.to(self.he(loops, a, t - 1))
        } else {
            surf.from(self.he(loops, a, t))
        }
    }

    /// The end anchors (cut vertices) of arc `a`.
    pub fn ends(&self, surf: &Surface, loops: &Loops, a: usize) -> (u32, u32) {
        (
            self.vertex(surf, loops, a, 0),
            self.vertex(surf, loops, a, self.len[a] as usize),
        )
    }

    /// Patch across arc `a` ([`NONE`] for the mesh boundary).
    pub fn across(&self, surf: &Surface, loops: &Loops, a: usize) -> u32 {
        surf.across(self.he(loops, a, 0))
    }

    /// Whether arc `a` is the copy that is processed: on the mesh boundary, or in the lower of
    /// its two patches.
    pub fn is_canonical(&self, surf: &Surface, loops: &Loops, a: usize) -> bool {
        let other = self.across(surf, loops, a);
        other == NONE || loops.patch[self.lp[a] as usize] < other
    }
}

/// Splits arcs by the chord criterion (marking new anchors), then applies the validity fix-up.
/// `bound`: the [`flatness_bound`] under [`ChordCriterion::Balanced`] (`None` otherwise).
/// Returns the final arcs and the numbers of anchors added by subdivision and by the fix-up.
pub(crate) fn subdivide(
    surf: &Surface,
    loops: &Loops,
    is_anchor: &mut [bool],
    planes: &[Plane],
    criterion: ChordCriterion,
    diagonal: f64,
    bound: Option<f64>,
) -> (Arcs, usize, usize) {
    let arcs = Arcs::new(surf, loops, is_anchor);
    let bound = bound.unwrap_or(f64::INFINITY);
    let new: Vec<Vec<u32>> = (0..arcs.count())
        .into_par_iter()
        .map(|a| {
            if !arcs.is_canonical(surf, loops, a)
                || matches!(criterion, ChordCriterion::Deviation { .. })
            {
                // (the deviation criterion splits arcs later, by the output's deviation)
                return Vec::new();
            }
            let other = arcs.across(surf, loops, a);
            let sin = if other == NONE {
                1.0
            } else {
                let ni = planes
                    [surf.patch_label[loops.patch[arcs.lp[a] as usize] as usize] as usize]
                    .normal;
                let nj = planes[surf.patch_label[other as usize] as usize].normal;
                geometry::norm(geometry::cross(ni, nj)).min(1.0)
            };
            split_arc(surf, loops, &arcs, a, criterion, sin, diagonal, bound)
        })
        .collect();
    let mut by_criterion = 0;
    for v in new.into_iter().flatten() {
        if !is_anchor[v as usize] {
            is_anchor[v as usize] = true;
            by_criterion += 1;
        }
    }

    // validity fix-up: no arc from an anchor to itself, no two arcs over one anchor pair
    let mut by_fixup = 0;
    let mut cum = Vec::new();
    for _round in 0..64 {
        let arcs = Arcs::new(surf, loops, is_anchor);
        let mut pairs: FastMap<u64, u32> = FastMap::default();
        let mut split: Vec<u32> = Vec::new();
        for a in 0..arcs.count() {
            if !arcs.is_canonical(surf, loops, a) {
                continue;
            }
            let (u, v) = arcs.ends(surf, loops, a);
            if u == v {
                split.push(a as u32);
                continue;
            }
            let key = super::edge_key(u, v);
            if let Some(&b) = pairs.get(&key) {
                split.push(a as u32);
                split.push(b);
            } else {
                pairs.insert(key, a as u32);
            }
        }
        let mut changed = false;
        split.sort_unstable();
        split.dedup();
        for &a in &split {
            let a = a as usize;
            let l = arcs.lp[a] as usize;
            anchors::arc_lengths(surf, loops, l, &mut cum);
            if let Some(m) = anchors::midpoint(&cum, arcs.start[a] as usize, arcs.len[a] as usize) {
                let v = surf.from(loops.of(l)[m]) as usize;
                if !is_anchor[v] {
                    is_anchor[v] = true;
                    by_fixup += 1;
                    changed = true;
                }
            }
        }
        if !changed {
            return (arcs, by_criterion, by_fixup);
        }
    }
    (Arcs::new(surf, loops, is_anchor), by_criterion, by_fixup)
}

/// The bound of [`ChordCriterion::Balanced`]: the partition's [`flatness`], at least
/// [`FLATNESS_FLOOR`] · `diagonal`.
pub(crate) fn flatness_bound(surf: &Surface, planes: &[Plane], diagonal: f64) -> f64 {
    flatness(surf, planes).max(FLATNESS_FLOOR * diagonal)
}

/// The partition's flatness: the largest distance of a vertex of a patch's faces to the plane
/// of the patch's proxy (input positions). O(F), parallel over patches.
fn flatness(surf: &Surface, planes: &[Plane]) -> f64 {
    (0..surf.num_patches())
        .into_par_iter()
        .map(|p| {
            let plane = &planes[surf.patch_label[p] as usize];
            surf.patch_faces[surf.patch_off[p] as usize..surf.patch_off[p + 1] as usize]
                .iter()
                .flat_map(|&f| &surf.cv[3 * f as usize..3 * f as usize + 3])
                .map(|&v| plane.signed_distance(surf.pos[v as usize]).abs())
                .fold(0.0, f64::max)
        })
        .reduce(|| 0.0, f64::max)
}

/// Recursive chord subdivision of one arc by an explicit stack; returns the vertices to anchor.
/// `bound`: the absolute bound on `d · sin` of [`ChordCriterion::Balanced`] (infinite for the
/// other criteria).
#[allow(clippy::too_many_arguments)]
fn split_arc(
    surf: &Surface,
    loops: &Loops,
    arcs: &Arcs,
    a: usize,
    criterion: ChordCriterion,
    sin: f64,
    diagonal: f64,
    bound: f64,
) -> Vec<u32> {
    let len = arcs.len[a] as usize;
    if len < 2 {
        return Vec::new();
    }
    let verts: Vec<u32> = (0..=len).map(|t| arcs.vertex(surf, loops, a, t)).collect();
    let mut out = Vec::new();
    let mut stack = vec![(0usize, len)];
    while let Some((s, e)) = stack.pop() {
        if e - s < 2 {
            continue;
        }
        let (pa, pb) = (surf.pos[verts[s] as usize], surf.pos[verts[e] as usize]);
        let (mut far, mut d) = (s + 1, -1.0);
        for (t, &v) in verts.iter().enumerate().take(e).skip(s + 1) {
            let dt = point_segment_distance(surf.pos[v as usize], pa, pb);
            if dt > d {
                d = dt;
                far = t;
            }
        }
        let value = match criterion {
            ChordCriterion::Balanced { .. } if d * sin > bound => f64::INFINITY,
            ChordCriterion::Balanced { .. } if d * sin <= POST_GAP * bound => 0.0,
            ChordCriterion::Paper { .. } | ChordCriterion::Balanced { .. } => {
                let ab = geometry::distance(pa, pb);
                if ab > 0.0 {
                    d * sin / ab
                } else if d > 0.0 {
                    f64::INFINITY
                } else {
                    0.0
                }
            }
            ChordCriterion::Deviation { .. } => 0.0,
            ChordCriterion::Distance { .. } => {
                if diagonal > 0.0 {
                    d / diagonal
                } else {
                    0.0
                }
            }
        };
        if value > criterion.threshold() {
            out.push(verts[far]);
            stack.push((s, far));
            stack.push((far, e));
        }
    }
    out
}

/// The vertex of arc `a` farthest from its chord (input positions), or `None` for an arc of a
/// single edge.
pub(crate) fn farthest(surf: &Surface, loops: &Loops, arcs: &Arcs, a: usize) -> Option<u32> {
    let len = arcs.len[a] as usize;
    if len < 2 {
        return None;
    }
    let (u, w) = arcs.ends(surf, loops, a);
    let (pa, pb) = (surf.pos[u as usize], surf.pos[w as usize]);
    let mut best = (f64::NEG_INFINITY, None);
    for t in 1..len {
        let v = arcs.vertex(surf, loops, a, t);
        let d = point_segment_distance(surf.pos[v as usize], pa, pb);
        if d > best.0 {
            best = (d, Some(v));
        }
    }
    best.1
}

/// Distance from `p` to the segment `ab`.
pub(crate) fn point_segment_distance(p: Vec3, a: Vec3, b: Vec3) -> f64 {
    let ab = geometry::sub(b, a);
    let l2 = geometry::norm2(ab);
    let ap = geometry::sub(p, a);
    if l2 <= 0.0 {
        return geometry::norm(ap);
    }
    let t = (geometry::dot(ap, ab) / l2).clamp(0.0, 1.0);
    geometry::distance(p, geometry::add(a, geometry::scale(ab, t)))
}
