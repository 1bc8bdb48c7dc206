//! Conflicts between regions: the use counts of output edges and anchor triples across all
//! regions, the anchors where the regions' triangles form several fans, and the fixes for a
//! region that clashes with another one (an edge used inside by two regions, an anchor triple
//! used twice) or whose triangulation falls apart in pieces.

use super::{Mesher, Region};
use crate::geometry;
use crate::meshing::surface::NONE;
use crate::meshing::{edge_key, FastMap};
use crate::union_find::UnionFind;

/// Global use counts of undirected edges and of anchor triples, and the anchors where the
/// regions' triangles meet in more than one fan.
#[derive(Default)]
pub(super) struct Usage {
    pub(super) edges: FastMap<u64, u32>,
    pub(super) triples: FastMap<[u32; 3], u32>,
    /// Pinched anchor → the highest-numbered patch with a triangle there (the one refined).
    pinched: FastMap<u32, u32>,
    /// The triangles counted, per patch (what [`Usage::refresh`] compares against).
    counted: Vec<Vec<[u32; 3]>>,
}

clone_by_field!(Usage {
    edges,
    triples,
    pinched,
    counted
});

pub(super) fn sorted(t: &[u32; 3]) -> [u32; 3] {
    let mut s = *t;
    s.sort_unstable();
    s
}

impl Usage {
    pub(super) fn new(tris: &[Vec<[u32; 3]>]) -> Self {
        let mut u = Usage::default();
        for t in tris.iter().flatten() {
            u.count(t, 1);
        }
        u.pinched = pinched(tris);
        u.counted = tris.to_vec();
        u
    }

    /// Brings the counts up to date with `tris` (the same patches): only the patches whose
    /// triangles changed since the last count are counted again, and only the anchors of their
    /// old and new triangles are searched for pinches. The result equals [`Usage::new`]'s.
    /// Returns those anchors, ascending: no count or pinch at another anchor changed.
    pub(super) fn refresh(&mut self, tris: &[Vec<[u32; 3]>]) -> Vec<u32> {
        // anchor → whether a changed triangle has it
        let mut touched: Vec<bool> = Vec::new();
        let mut touch = |t: &[u32; 3]| {
            for &a in t {
                let a = a as usize;
                if a >= touched.len() {
                    touched.resize(a + 1, false);
                }
                touched[a] = true;
            }
        };
        let mut any = false;
        for (p, now) in tris.iter().enumerate() {
            if self.counted[p] == *now {
                continue;
            }
            any = true;
            let old = std::mem::replace(&mut self.counted[p], now.clone());
            for t in &old {
                self.count(t, -1);
                touch(t);
            }
            for t in now {
                self.count(t, 1);
                touch(t);
            }
        }
        if !any {
            return Vec::new();
        }
        let list = (0..touched.len() as u32)
            .filter(|&a| touched[a as usize])
            .collect();
        let touched = |a: u32| touched.get(a as usize).copied().unwrap_or(false);
        self.pinched.retain(|&a, _| !touched(a));
        let mut corners: Vec<(u32, u32, u32, u32)> = Vec::new();
        for (p, ts) in tris.iter().enumerate() {
            for t in ts {
                for i in 0..3 {
                    if touched(t[i]) {
                        corners.push((t[i], t[(i + 1) % 3], t[(i + 2) % 3], p as u32));
                    }
                }
            }
        }
        pinched_fans(corners, &mut self.pinched);
        list
    }

    /// Adds `by` (±1) to the counts of the edges and the anchor triple of `t` (a count that
    /// drops to 0 is removed).
    fn count(&mut self, t: &[u32; 3], by: i32) {
        let bump = |n: &mut u32| *n = n.wrapping_add_signed(by);
        for i in 0..3 {
            let k = edge_key(t[i], t[(i + 1) % 3]);
            bump(self.edges.entry(k).or_insert(0));
            if self.edges[&k] == 0 {
                self.edges.remove(&k);
            }
        }
        let k = sorted(t);
        bump(self.triples.entry(k).or_insert(0));
        if self.triples[&k] == 0 {
            self.triples.remove(&k);
        }
    }

    /// The triangles of `tris` (patch `p`) at an anchor where the triangles of all regions
    /// form more than one fan, when `p` is the patch to refine there.
    pub(super) fn pinch(&self, p: usize, tris: &[[u32; 3]]) -> Vec<u32> {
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
    pub(super) fn conflict(&self, tris: &[[u32; 3]], r: &Region) -> Option<u32> {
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
pub(super) fn pinched(tris: &[Vec<[u32; 3]>]) -> FastMap<u32, u32> {
    // (anchor, link edge, patch)
    let corners: Vec<(u32, u32, u32, u32)> = tris
        .iter()
        .enumerate()
        .flat_map(|(p, ts)| {
            ts.iter().flat_map(move |t| {
                (0..3).map(move |i| (t[i], t[(i + 1) % 3], t[(i + 2) % 3], p as u32))
            })
        })
        .collect();
    let mut out = FastMap::default();
    pinched_fans(corners, &mut out);
    out
}

/// Inserts into `out` the pinched anchors among those of `corners` (every corner `(anchor,
/// link edge, patch)` of those anchors), as [`pinched`] defines them.
fn pinched_fans(mut corners: Vec<(u32, u32, u32, u32)>, out: &mut FastMap<u32, u32>) {
    // grouped by anchor (the order within a group changes nothing below)
    corners.sort_unstable_by_key(|c| c.0);
    let (mut local, mut sets): (Vec<u32>, UnionFind) = (Vec::new(), UnionFind::default());
    for fan in corners.chunk_by(|a, b| a.0 == b.0) {
        if one_walk(fan) {
            continue;
        }
        local.clear();
        local.extend(fan.iter().flat_map(|c| [c.1, c.2]));
        local.sort_unstable();
        local.dedup();
        sets.reset(local.len());
        let mut components = local.len();
        for c in fan {
            let (Ok(a), Ok(b)) = (local.binary_search(&c.1), local.binary_search(&c.2)) else {
                continue;
            };
            if sets.union(a as u32, b as u32) {
                components -= 1;
            }
        }
        if components > 1 {
            let top = fan.iter().map(|c| c.3).max().unwrap_or(0);
            out.insert(fan[0].0, top);
        }
    }
}

/// Whether the link edges `(_, b, c, _)` of one anchor's corners form a single directed path
/// or cycle, walked from a corner whose `b` no edge ends at (or from the first): then the link
/// is connected, which is all [`pinched_fans`] asks (the common case, without its search).
/// False when the walk does not meet every corner; the union–find then decides.
fn one_walk(fan: &[(u32, u32, u32, u32)]) -> bool {
    const SMALL: usize = 16;
    let k = fan.len();
    if k > SMALL {
        return false;
    }
    let start = (0..k)
        .find(|&i| !fan.iter().any(|c| c.2 == fan[i].1))
        .unwrap_or(0);
    let (mut at, mut walked) = (start, 1);
    loop {
        let to = fan[at].2;
        let mut next = fan.iter().enumerate().filter(|(_, c)| c.1 == to);
        let Some((n, _)) = next.next() else {
            break;
        };
        if next.next().is_some() || n == start {
            break;
        }
        at = n;
        walked += 1;
        if walked > k {
            return false;
        }
    }
    walked == k
}

impl Mesher<'_> {
    /// The fix for triangle `t` of patch `p` clashing with another region: an edge `ab` that
    /// both use inside (the output would have four faces at it) is broken in the region where
    /// cells `a` and `b` share the shortest boundary, by an anchor in the middle of that
    /// boundary; an anchor triple used twice, in the higher-numbered region, at the triangle's
    /// dual vertex. Both regions come to the same decision, so whichever fails first applies it.
    pub(super) fn fix_conflict(
        &self,
        p: usize,
        t: usize,
        usage: &Usage,
        new_anchors: &mut Vec<u32>,
    ) {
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
    pub(super) fn crossings(&self, p: usize, a: u32, b: u32) -> (usize, Option<u32>) {
        self.cheapest_cell_edge(p, |cx, cy| (cx == a && cy == b) || (cx == b && cy == a))
    }

    /// Over the input edges of patch `p` whose end colours `(cx, cy)` pass `accept`: their
    /// number, and the end (not an anchor) farthest from its anchor of the cheapest one — the
    /// edge the shortest path between the two cells crosses (cost: distance of one end to its
    /// anchor + edge length + distance of the other end; ties by vertex ids).
    pub(super) fn cheapest_cell_edge(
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
    pub(super) fn link_components(&self, p: usize) -> Option<u32> {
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
}

#[cfg(test)]
mod tests {
    use super::*;

    fn same(a: &Usage, b: &Usage) -> bool {
        let sorted_pairs = |m: &FastMap<u32, u32>| {
            let mut v: Vec<_> = m.iter().map(|(&k, &x)| (k, x)).collect();
            v.sort_unstable();
            v
        };
        a.edges == b.edges
            && a.triples == b.triples
            && sorted_pairs(&a.pinched) == sorted_pairs(&b.pinched)
    }

    #[test]
    fn refreshed_counts_equal_counts_made_afresh() {
        // patches change one at a time and together, a pinch appears and goes away again,
        // a patch empties: after each change the refreshed counts equal a full count
        let mut tris = vec![
            vec![[0, 1, 2], [0, 2, 3]],
            vec![[0, 3, 4], [0, 4, 1]],
            vec![[5, 6, 7]],
        ];
        let mut usage = Usage::new(&tris);
        type Step = Box<dyn Fn(&mut Vec<Vec<[u32; 3]>>)>;
        let steps: Vec<Step> = vec![
            Box::new(|t| t[2] = vec![[0, 6, 7]]),
            Box::new(|t| t[1] = vec![[0, 3, 4]]),
            Box::new(|t| {
                t[0].push([2, 1, 8]);
                t[2].clear();
            }),
            Box::new(|t| t[1] = vec![[0, 3, 4], [0, 4, 1], [0, 3, 4]]),
            Box::new(|_| {}),
            Box::new(|t| t[0].clear()),
        ];
        for (i, step) in steps.iter().enumerate() {
            step(&mut tris);
            usage.refresh(&tris);
            assert!(same(&usage, &Usage::new(&tris)), "step {i}");
        }
        assert!(!Usage::new(&[vec![[0, 1, 2]], vec![[0, 3, 4]]])
            .pinched
            .is_empty());
    }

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
        // link edges joined against their direction (no directed walk meets both): still one
        // component, found by the union-find
        let opposed = vec![vec![[0, 1, 2], [0, 3, 2]]];
        assert!(pinched(&opposed).is_empty());
        // two open fans of two triangles each at 0: pinched
        let two = vec![vec![[0, 1, 2], [0, 2, 3]], vec![[0, 4, 5], [0, 5, 6]]];
        assert_eq!(pinched(&two).get(&0), Some(&1));
    }
}
