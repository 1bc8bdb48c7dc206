//! Proximity adjacency: extra neighbour pairs ([`crate::graph::Neighbours`]) between faces of
//! different connected components, so that one region may span several components (loose
//! parts of a CAD export, pieces of a scan split by the non-manifold edges cut on load).
//!
//! Two kinds of links, both between face centroids:
//!
//! * **Local links** — faces `f`, `g` of different components whose centroids are at most
//!   [`LINK_RADIUS`] × `max(h_f, h_g)` apart, `h` being a face's longest edge (the local edge
//!   length): faces that touch or nearly touch across a crack, a cut non-manifold edge or an
//!   interpenetration. Each face keeps its [`MAX_LOCAL_LINKS`] nearest such faces (ties by face
//!   id), so coincident duplicated surfaces do not blow the graph up.
//! * **Bridges** — if components remain unlinked, the closest pair of faces between each of
//!   them and any other is added, round after round (Borůvka's minimum spanning forest over
//!   centroid distances), until the whole mesh is one component of the extended graph. So any
//!   `k ≥ 1` can be asked, and parts far apart are joined through their closest faces.
//!
//! The spatial index is a kd-tree over face centroids (built here: median splits, leaves of
//! `LEAF` faces, each node knowing the single component of its faces if it has one, so a
//! search for faces of *another* component skips whole subtrees of its own). Searches are
//! exact, ties are broken by face ids, and the work is split by component in parallel: the
//! links do not depend on the number of threads.

use crate::geometry::{self, Vec3};
use crate::union_find::UnionFind;
use rayon::prelude::*;

/// Local links join faces whose centroids are at most this many times the longer of the two
/// faces' longest edges apart.
pub const LINK_RADIUS: f64 = 1.0;

/// Local links kept per face (its nearest ones).
pub const MAX_LOCAL_LINKS: usize = 4;

/// Faces per kd-tree leaf.
const LEAF: usize = 8;

/// A point found by a search: `(distance², id)`.
type Near = (f64, u32);
/// A candidate bridge: `(distance², lower face, higher face)`.
type Bridge = (f64, u32, u32);
/// A component's best bridge and the lower bounds its search learnt: `(face, distance²)`.
type Round = (Option<Bridge>, Vec<(u32, f64)>);

/// "Several components" in a node's component field.
const MIXED: u32 = u32::MAX;

#[derive(Debug, Clone, Copy)]
struct Node {
    lo: Vec3,
    hi: Vec3,
    /// Range of `KdTree::items`.
    start: u32,
    end: u32,
    /// Children (0: a leaf).
    left: u32,
    right: u32,
    /// The component of all faces below, or [`MIXED`].
    comp: u32,
}

/// A kd-tree over points (face centroids).
struct KdTree<'a> {
    points: &'a [Vec3],
    items: Vec<u32>,
    nodes: Vec<Node>,
}

impl<'a> KdTree<'a> {
    fn new(points: &'a [Vec3]) -> Self {
        let mut tree = KdTree {
            points,
            items: (0..points.len() as u32).collect(),
            nodes: Vec::new(),
        };
        if !points.is_empty() {
            tree.build(0, points.len());
        }
        tree
    }

    /// Builds the node over `items[start..end]`; returns its index.
    fn build(&mut self, start: usize, end: usize) -> u32 {
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for &i in &self.items[start..end] {
            let p = self.points[i as usize];
            for d in 0..3 {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
        let id = self.nodes.len() as u32;
        self.nodes.push(Node {
            lo,
            hi,
            start: start as u32,
            end: end as u32,
            left: 0,
            right: 0,
            comp: MIXED,
        });
        if end - start > LEAF {
            let axis = (0..3)
                .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
                .unwrap_or(0);
            let mid = (start + end) / 2;
            let points = self.points;
            self.items[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
                points[a as usize][axis]
                    .total_cmp(&points[b as usize][axis])
                    .then(a.cmp(&b))
            });
            let left = self.build(start, mid);
            let right = self.build(mid, end);
            self.nodes[id as usize].left = left;
            self.nodes[id as usize].right = right;
        }
        id
    }

    /// Sets every node's component field from the points' components `comp`.
    fn set_components(&mut self, comp: &[u32]) {
        // children come after their parent: a reverse sweep sees them first
        for i in (0..self.nodes.len()).rev() {
            let n = self.nodes[i];
            self.nodes[i].comp = if n.left == 0 {
                let items = &self.items[n.start as usize..n.end as usize];
                let c = comp[items[0] as usize];
                if items.iter().all(|&j| comp[j as usize] == c) {
                    c
                } else {
                    MIXED
                }
            } else {
                let (a, b) = (
                    self.nodes[n.left as usize].comp,
                    self.nodes[n.right as usize].comp,
                );
                if a == b {
                    a
                } else {
                    MIXED
                }
            };
        }
    }

    /// The points of components other than `own` within squared distance `r2` of `p`, the
    /// `m` nearest by `(distance², id)`, into `out` (sorted).
    fn nearest_others(
        &self,
        p: Vec3,
        own: u32,
        comp: &[u32],
        r2: f64,
        m: usize,
        out: &mut Vec<(f64, u32)>,
    ) {
        out.clear();
        if self.nodes.is_empty() || m == 0 {
            return;
        }
        let mut stack = vec![0u32];
        while let Some(i) = stack.pop() {
            let n = &self.nodes[i as usize];
            let bound = if out.len() == m { out[m - 1].0 } else { r2 };
            if n.comp == own || box_distance2(p, n.lo, n.hi) > bound {
                continue;
            }
            if n.left == 0 {
                for &j in &self.items[n.start as usize..n.end as usize] {
                    if comp[j as usize] == own {
                        continue;
                    }
                    let d2 = geometry::norm2(geometry::sub(self.points[j as usize], p));
                    let bound = if out.len() == m { out[m - 1].0 } else { r2 };
                    if d2 > bound || (out.len() == m && (d2, j) >= out[m - 1]) {
                        continue;
                    }
                    let at = out.partition_point(|&e| e < (d2, j));
                    out.insert(at, (d2, j));
                    out.truncate(m);
                }
            } else {
                // nearer child last, so it is searched first
                let (l, r) = (n.left, n.right);
                let dl = box_distance2(p, self.nodes[l as usize].lo, self.nodes[l as usize].hi);
                let dr = box_distance2(p, self.nodes[r as usize].lo, self.nodes[r as usize].hi);
                if dl <= dr {
                    stack.push(r);
                    stack.push(l);
                } else {
                    stack.push(l);
                    stack.push(r);
                }
            }
        }
    }
}

fn box_distance2(p: Vec3, lo: Vec3, hi: Vec3) -> f64 {
    let mut s = 0.0;
    for d in 0..3 {
        let e = (lo[d] - p[d]).max(p[d] - hi[d]).max(0.0);
        s += e * e;
    }
    s
}

/// The proximity pairs `(f, g)`, `f < g`, of faces with centroids `centroid`, longest edges
/// `size` and components `component` (`0..num_components`): local links, then bridges until
/// the extended graph is connected (see the module documentation). Sorted, no repeats.
pub fn proximity_pairs(
    centroid: &[Vec3],
    size: &[f64],
    component: &[u32],
    num_components: usize,
) -> Vec<(u32, u32)> {
    let n = centroid.len();
    if num_components < 2 || n < 2 {
        return Vec::new();
    }
    let mut tree = KdTree::new(centroid);
    tree.set_components(component);
    // local links, from every face (chunks in order: independent of threads)
    let mut pairs: Vec<(u32, u32)> = (0..n)
        .into_par_iter()
        .fold(
            || (Vec::new(), Vec::new()),
            |(mut acc, mut scratch): (Vec<(u32, u32)>, Vec<Near>), f| {
                let r = LINK_RADIUS * size[f];
                let own = component[f];
                let p = centroid[f];
                tree.nearest_others(p, own, component, r * r, MAX_LOCAL_LINKS, &mut scratch);
                let f = f as u32;
                acc.extend(scratch.iter().map(|&(_, g)| (f.min(g), f.max(g))));
                (acc, scratch)
            },
        )
        .map(|(acc, _)| acc)
        .flatten_iter()
        .collect();
    pairs.par_sort_unstable();
    pairs.dedup();
    // bridges: Borůvka rounds over the components the local links left
    let mut sets = UnionFind::new(num_components);
    for &(a, b) in &pairs {
        sets.union(component[a as usize], component[b as usize]);
    }
    // a face's distance to the nearest face of another component only grows as components
    // merge: the last round's is a lower bound, and a component's faces are searched in
    // increasing order of it, stopping once it exceeds the best pair found
    let mut lower = vec![0.0f64; n];
    loop {
        let current: Vec<u32> = component.iter().map(|&c| sets.find(c)).collect();
        // faces by current component, by lower bound, then id
        let mut order: Vec<u32> = (0..n as u32).collect();
        order.sort_by(|&a, &b| {
            (current[a as usize], lower[a as usize], a)
                .partial_cmp(&(current[b as usize], lower[b as usize], b))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        let mut groups: Vec<&[u32]> = Vec::new();
        let mut s = 0;
        for i in 1..=n {
            if i == n || current[order[i] as usize] != current[order[s] as usize] {
                groups.push(&order[s..i]);
                s = i;
            }
        }
        if groups.len() < 2 {
            break;
        }
        tree.set_components(&current);
        let found: Vec<Round> = groups
            .par_iter()
            .map(|faces| {
                let mut best: Option<Bridge> = None;
                let mut scratch = Vec::with_capacity(1);
                let mut bounds = Vec::new();
                for &f in faces.iter() {
                    let bound = best.map_or(f64::INFINITY, |b| b.0);
                    if lower[f as usize] > bound {
                        break;
                    }
                    let own = current[f as usize];
                    let p = centroid[f as usize];
                    tree.nearest_others(p, own, &current, bound, 1, &mut scratch);
                    match scratch.first() {
                        Some(&(d2, g)) => {
                            bounds.push((f, d2));
                            let cand = (d2, f.min(g), f.max(g));
                            if best.is_none_or(|b| cand < b) {
                                best = Some(cand);
                            }
                        }
                        // nothing within the bound: the bound is a lower bound
                        None => bounds.push((f, bound)),
                    }
                }
                (best, bounds)
            })
            .collect();
        let mut added = false;
        for (best, bounds) in found {
            for (f, d2) in bounds {
                lower[f as usize] = lower[f as usize].max(d2);
            }
            if let Some((_, a, b)) = best {
                if sets.union(component[a as usize], component[b as usize]) {
                    pairs.push((a, b));
                    added = true;
                }
            }
        }
        if !added {
            break;
        }
    }
    pairs.sort_unstable();
    pairs.dedup();
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force of the local links.
    fn brute_local(c: &[Vec3], size: &[f64], comp: &[u32]) -> Vec<(u32, u32)> {
        let n = c.len();
        let mut pairs = Vec::new();
        for f in 0..n {
            let mut near: Vec<(f64, u32)> = (0..n)
                .filter(|&g| comp[g] != comp[f])
                .map(|g| (geometry::norm2(geometry::sub(c[g], c[f])), g as u32))
                .filter(|&(d2, _)| d2 <= (LINK_RADIUS * size[f]).powi(2))
                .collect();
            near.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
            near.truncate(MAX_LOCAL_LINKS);
            pairs.extend(
                near.iter()
                    .map(|&(_, g)| ((f as u32).min(g), (f as u32).max(g))),
            );
        }
        pairs.sort_unstable();
        pairs.dedup();
        pairs
    }

    #[test]
    fn local_links_match_brute_force_and_bridges_connect() {
        // points on a jittered lattice in 7 "components" by x slab, some far apart
        let mut c = Vec::new();
        let mut comp = Vec::new();
        let mut s = 5u64;
        for i in 0..700u32 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let j = (s >> 40) as f64 / (1u64 << 24) as f64;
            let slab = i / 100;
            let gap = if slab >= 4 { 30.0 } else { 0.0 };
            c.push([
                slab as f64 * 3.0 + gap + (i % 10) as f64 * 0.3 + j * 0.1,
                ((i / 10) % 10) as f64 * 0.3,
                j,
            ]);
            comp.push(slab);
        }
        let size = vec![0.4; c.len()];
        let pairs = proximity_pairs(&c, &size, &comp, 7);
        // every local link is there
        let local = brute_local(&c, &size, &comp);
        for p in &local {
            assert!(pairs.contains(p), "{p:?}");
        }
        // and the extended graph is connected
        let mut sets = UnionFind::new(7);
        for &(a, b) in &pairs {
            sets.union(comp[a as usize], comp[b as usize]);
        }
        assert!((0..7).all(|x| sets.find(x) == 0));
        // bridges are few: at most #components - 1 beyond the local links
        assert!(
            pairs.len() <= local.len() + 6,
            "{} {}",
            pairs.len(),
            local.len()
        );
        // one component: nothing to link
        assert!(proximity_pairs(&c, &size, &vec![0; c.len()], 1).is_empty());
    }
}
