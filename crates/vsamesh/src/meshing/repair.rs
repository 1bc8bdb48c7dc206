//! Detection and repair of regions where the discrete triangulation fails.
//!
//! The flooding construction of [`super::cdt`] is a discrete Voronoi dual: on a region too thin
//! for its anchors, with four cells meeting at a vertex, or with a cell that is not connected,
//! it yields missing, overlapping, duplicate or flipped triangles. Each region's triangles are
//! therefore checked ([`super::check`]) and, across regions, no edge may be used by a region
//! that does not own it as a chord and no anchor triple twice. A failing region is repaired,
//! in order of preference:
//! 1. **Planar**: ear clipping of its chord polygon (holes bridged) in its proxy plane
//!    ([`super::planar`]), avoiding every edge used by another region.
//! 2. **Steiner**: interior anchors are added one at a time, each at the interior vertex
//!    farthest (in flooding distance) from the current anchors, and the region is re-flooded
//!    and re-extracted, until its triangulation passes; up to [`MAX_STEINER`] anchors.
//!
//! Regions are repaired one at a time in patch order (deterministic), each against the edges
//! of all the others as they stand; a region that still fails keeps its best attempt and is
//! counted in [`super::RepairCounts::failed_regions`] (the validator then reports the defect).

use super::anchors::{self, SHIFT_LIMIT};
use super::cdt::Coloring;
use super::check::{check_region, Defect};
use super::planar;
use super::surface::{Surface, NONE};
use super::{edge_key, FastMap, FastSet, RepairCounts};
use crate::geometry::Vec3;
use crate::proxy::Proxy;
use rayon::prelude::*;

/// Most interior anchors added to one region by the Steiner repair.
pub const MAX_STEINER: usize = 48;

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
    /// Proxy index.
    pub label: u32,
}

/// The anchors: cut vertex and position of each, and the inverse map.
#[derive(Debug, Clone)]
pub(crate) struct AnchorSet {
    /// Anchor → cut vertex.
    pub cv: Vec<u32>,
    /// Anchor → output position.
    pub pos: Vec<Vec3>,
    /// Anchor → displacement from its vertex.
    pub shift: Vec<f64>,
    /// Cut vertex → anchor ([`NONE`] if none).
    pub id: Vec<u32>,
}

/// Global use counts of undirected edges and of anchor triples.
struct Usage {
    edges: FastMap<u64, u32>,
    triples: FastMap<[u32; 3], u32>,
}

fn sorted(t: &[u32; 3]) -> [u32; 3] {
    let mut s = *t;
    s.sort_unstable();
    s
}

impl Usage {
    fn new(tris: &[Vec<[u32; 3]>]) -> Self {
        let mut u = Usage {
            edges: FastMap::default(),
            triples: FastMap::default(),
        };
        for t in tris {
            u.add(t, 1);
        }
        u
    }

    fn add(&mut self, tris: &[[u32; 3]], sign: i32) {
        for t in tris {
            for i in 0..3 {
                let e = self.edges.entry(edge_key(t[i], t[(i + 1) % 3])).or_insert(0);
                *e = e.wrapping_add_signed(sign);
            }
            let e = self.triples.entry(sorted(t)).or_insert(0);
            *e = e.wrapping_add_signed(sign);
        }
    }

    /// Whether region `r`'s triangles (already counted here) clash with another region's:
    /// a non-chord edge used elsewhere, or an anchor triple used twice.
    fn conflicts(&self, tris: &[[u32; 3]], region: &Region) -> bool {
        for t in tris {
            if self.triples.get(&sorted(t)).copied().unwrap_or(0) > 1 {
                return true;
            }
            for i in 0..3 {
                let k = edge_key(t[i], t[(i + 1) % 3]);
                // an interior edge is used twice by its own region, a chord once by each side
                if !region.chord_keys.contains(&k) && self.edges.get(&k).copied().unwrap_or(0) > 2 {
                    return true;
                }
            }
        }
        false
    }

    /// Whether `tris` (not counted here) would clash with the counted triangles.
    fn clashes(&self, tris: &[[u32; 3]], region: &Region) -> bool {
        tris.iter().any(|t| {
            self.triples.get(&sorted(t)).copied().unwrap_or(0) > 0
                || (0..3).any(|i| {
                    let k = edge_key(t[i], t[(i + 1) % 3]);
                    !region.chord_keys.contains(&k) && self.edges.get(&k).copied().unwrap_or(0) > 0
                })
        })
    }
}

/// Checks every region and repairs the failing ones (see the module documentation).
#[allow(clippy::too_many_arguments)]
pub(crate) fn repair(
    surf: &Surface,
    regions: &[Region],
    tris: &mut [Vec<[u32; 3]>],
    coloring: &mut Coloring,
    anchors: &mut AnchorSet,
    proxies: &[Proxy],
    counts: &mut RepairCounts,
) {
    let status: Vec<Result<(), Defect>> = (0..regions.len())
        .into_par_iter()
        .map(|p| {
            let r = &regions[p];
            check_region(&tris[p], &r.chords, r.euler, &anchors.pos, r.normal)
        })
        .collect();
    let mut usage = Usage::new(tris);
    let mut failing: Vec<usize> = Vec::new();
    for (p, s) in status.iter().enumerate() {
        match s {
            Err(d) => {
                counts.count_defect(*d);
                failing.push(p);
            }
            Ok(()) => {
                if usage.conflicts(&tris[p], &regions[p]) {
                    counts.count_defect(Defect::Conflict);
                    failing.push(p);
                }
            }
        }
    }
    for p in failing {
        let r = &regions[p];
        // the region may have become valid through its neighbours' repairs
        if check_region(&tris[p], &r.chords, r.euler, &anchors.pos, r.normal).is_ok()
            && !usage.conflicts(&tris[p], r)
        {
            continue;
        }
        usage.add(&tris[p], -1);
        let fixed = repair_region(surf, p, r, &usage, coloring, anchors, proxies, counts);
        match fixed {
            Some(t) => tris[p] = t,
            None => counts.failed_regions += 1,
        }
        usage.add(&tris[p], 1);
    }
}

/// Planar, then Steiner repair of region `p`; `usage` counts every other region.
#[allow(clippy::too_many_arguments)]
fn repair_region(
    surf: &Surface,
    p: usize,
    r: &Region,
    usage: &Usage,
    coloring: &mut Coloring,
    anchors: &mut AnchorSet,
    proxies: &[Proxy],
    counts: &mut RepairCounts,
) -> Option<Vec<[u32; 3]>> {
    let accept = |t: &[[u32; 3]], pos: &[Vec3]| {
        check_region(t, &r.chords, r.euler, pos, r.normal).is_ok() && !usage.clashes(t, r)
    };
    let forbidden = |a: u32, b: u32| {
        let k = edge_key(a, b);
        !r.chord_keys.contains(&k) && usage.edges.get(&k).copied().unwrap_or(0) > 0
    };
    let loops: Vec<&[u32]> = r.loops.iter().map(|l| l.as_slice()).collect();
    if let Some(t) = planar::triangulate(&loops, &anchors.pos, r.normal, &forbidden) {
        if accept(&t, &anchors.pos) {
            counts.planar += 1;
            return Some(t);
        }
    }

    // Steiner: add the farthest interior vertex as an anchor, re-flood, re-extract
    let faces = surf.faces_of(p);
    let mut out = Vec::new();
    for added in 1..=MAX_STEINER {
        let mut far = NONE;
        let mut far_d = -1.0;
        for &f in faces {
            for i in 0..3 {
                let v = surf.cv[3 * f as usize + i];
                let d = coloring.dist[v as usize];
                if coloring.free[v as usize] && d.is_finite() && d > far_d {
                    far_d = d;
                    far = v;
                }
            }
        }
        if far == NONE {
            return None;
        }
        let id = anchors.pos.len() as u32;
        let (q, shift) = anchors::project(
            surf.pos[far as usize],
            &[r.label],
            proxies,
            SHIFT_LIMIT * far_d,
        );
        anchors.cv.push(far);
        anchors.pos.push(q);
        anchors.shift.push(shift);
        anchors.id[far as usize] = id;
        coloring.free[far as usize] = false;
        coloring.color[far as usize] = id;
        coloring.dist[far as usize] = 0.0;
        counts.steiner_anchors += 1;
        coloring.flood(surf, faces);
        coloring.extract(surf, faces, &mut out);
        if accept(&out, &anchors.pos) {
            counts.steiner_regions += 1;
            let _ = added;
            return Some(out);
        }
    }
    None
}
