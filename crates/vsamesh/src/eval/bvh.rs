//! A bounding-volume hierarchy over the triangles of a mesh, for exact closest-point queries.
//!
//! Build: top-down binned SAH (I. Wald, "On fast construction of SAH-based bounding volume
//! hierarchies", 2007): at each node the triangle centroids are binned along the longest axis of
//! their bounding box and the split minimizing `area(L)·|L| + area(R)·|R|` is taken; a median
//! split replaces it where SAH cannot separate the centroids and below a depth limit, so the
//! tree depth stays bounded (≤ `MAX_DEPTH`) for any input. Nodes are one flat array, children
//! of a node adjacent; triangle corners are copied into leaf order so that a leaf's triangles
//! are contiguous in memory. Build cost O(F log F).
//!
//! Query: iterative depth-first traversal with a fixed-size stack, nearer child first, pruning
//! any box farther than the best distance found; an optional hint face (typically the previous
//! query's answer, for spatially coherent queries) primes the bound. The result does not depend
//! on the hint or the traversal order: it is the minimum over all triangles of the exact
//! point–triangle distance of [`super::distance`].
//!
//! Written by hand rather than taken from a crate: the crates that exist are built around ray
//! casting or generic shapes (and `f32`), while this needs `f64` exact distances to degenerate
//! triangles with a flat, allocation-free query.

use super::distance;
use crate::geometry::{self, Vec3};
use crate::mesh::TriMesh;

/// Triangles per leaf at most (except where the depth limit forces larger leaves — never in
/// practice, since a median split always halves the range).
const LEAF_SIZE: usize = 4;
/// SAH bins per split.
const BINS: usize = 16;
/// Below this depth splits are medians (which halve the range), so the depth is at most
/// `SAH_DEPTH + log2(F) ≤ MAX_DEPTH`.
const SAH_DEPTH: usize = 48;
/// Bound on the tree depth, and so on the traversal stack.
const MAX_DEPTH: usize = SAH_DEPTH + 32;

/// A node: its box and either two children (`count == 0`: children at `first` and `first + 1`)
/// or `count` triangles starting at leaf position `first`.
#[derive(Debug, Clone, Copy)]
struct Node {
    lo: Vec3,
    hi: Vec3,
    first: u32,
    count: u32,
}

/// The answer to a closest-point query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Closest {
    /// Squared distance from the query to the surface.
    pub distance2: f64,
    /// The closest point on the surface.
    pub point: Vec3,
    /// Index (input order) of a triangle attaining the distance.
    pub face: u32,
}

/// A BVH over a triangle mesh's faces (degenerate ones included).
#[derive(Debug, Clone)]
pub struct Bvh {
    nodes: Vec<Node>,
    /// Triangle corners in leaf order.
    tris: Vec<[Vec3; 3]>,
    /// Leaf position → input face index.
    face_of: Vec<u32>,
    /// Input face index → leaf position (for hints).
    slot_of: Vec<u32>,
}

impl Bvh {
    /// Builds the hierarchy over all faces of `mesh`. O(F log F) time, O(F) memory
    /// (≈ 120 bytes per face).
    pub fn new(mesh: &TriMesh) -> Self {
        Self::build(mesh.num_faces(), |f| mesh.corners(f))
    }

    /// Builds the hierarchy over triangles given by their corners (face `i` of the queries'
    /// answers is `triangles[i]`). Same costs as [`Bvh::new`].
    pub fn from_triangles(triangles: &[[Vec3; 3]]) -> Self {
        Self::build(triangles.len(), |f| triangles[f])
    }

    /// The hierarchy over the `nf` triangles whose corners `corners` gives.
    fn build(nf: usize, corners: impl Fn(usize) -> [Vec3; 3]) -> Self {
        // items are partitioned in place, so every pass over a node's range is contiguous
        let mut items: Vec<Item> = (0..nf)
            .map(|f| {
                let [a, b, c] = corners(f);
                let mut lo = a;
                let mut hi = a;
                for p in [b, c] {
                    for d in 0..3 {
                        lo[d] = lo[d].min(p[d]);
                        hi[d] = hi[d].max(p[d]);
                    }
                }
                Item {
                    lo,
                    hi,
                    centroid: geometry::scale(geometry::add(lo, hi), 0.5),
                    face: f as u32,
                }
            })
            .collect();
        let empty = Node {
            lo: [0.0; 3],
            hi: [0.0; 3],
            first: 0,
            count: 0,
        };
        let mut nodes = Vec::with_capacity(2 * nf.div_ceil(LEAF_SIZE).max(1));
        nodes.push(empty);
        // (node, begin, end, depth)
        let bounds = union_box(items.iter().map(|it| (it.lo, it.hi)));
        let cbounds = union_box(items.iter().map(|it| (it.centroid, it.centroid)));
        let mut todo = vec![Pending {
            node: 0,
            begin: 0,
            end: nf,
            depth: 0,
            bounds,
            cbounds,
        }];
        while let Some(job) = todo.pop() {
            let range = &mut items[job.begin..job.end];
            nodes[job.node].lo = job.bounds.0;
            nodes[job.node].hi = job.bounds.1;
            if range.len() <= LEAF_SIZE {
                nodes[job.node].first = job.begin as u32;
                nodes[job.node].count = range.len() as u32;
                continue;
            }
            let (mid, bounds, cbounds) = split(range, job.cbounds, job.depth >= SAH_DEPTH);
            let left = nodes.len();
            nodes.push(empty);
            nodes.push(empty);
            nodes[job.node].first = left as u32;
            nodes[job.node].count = 0;
            let mid = job.begin + mid;
            todo.push(Pending {
                node: left + 1,
                begin: mid,
                end: job.end,
                depth: job.depth + 1,
                bounds: bounds[1],
                cbounds: cbounds[1],
            });
            todo.push(Pending {
                node: left,
                begin: job.begin,
                end: mid,
                depth: job.depth + 1,
                bounds: bounds[0],
                cbounds: cbounds[0],
            });
        }
        let tris = items.iter().map(|it| corners(it.face as usize)).collect();
        let mut slot_of = vec![0u32; nf];
        for (slot, it) in items.iter().enumerate() {
            slot_of[it.face as usize] = slot as u32;
        }
        Self {
            nodes,
            tris,
            face_of: items.iter().map(|it| it.face).collect(),
            slot_of,
        }
    }

    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.tris.len()
    }

    /// Whether there are no triangles (never, for a [`TriMesh`]).
    pub fn is_empty(&self) -> bool {
        self.tris.is_empty()
    }

    /// The closest point of the surface to `p`. `hint` (an input face index, ignored when out of
    /// range) only speeds the search up. Allocation-free; O(log F) for typical meshes.
    pub fn closest(&self, p: Vec3, hint: Option<u32>) -> Closest {
        self.closest_or_within(p, hint, -1.0)
    }

    /// Like [`Bvh::closest`], but the search stops at the first triangle found within squared
    /// distance `stop2` of `p` (inclusive), which is then returned: the answer is the exact
    /// closest point when its squared distance exceeds `stop2`, and else some point within
    /// `stop2`. For a running maximum of distances (Hausdorff), where a point no farther than
    /// the maximum so far cannot change it, this skips most of the search: with a coherent
    /// `hint` the first triangle visited usually settles it.
    pub fn closest_or_within(&self, p: Vec3, hint: Option<u32>, stop2: f64) -> Closest {
        self.search::<false>(p, hint, stop2)
    }

    /// The closest point of the surface to `p` on the lowest-numbered face among those at the
    /// least distance (what a scan of the faces in order keeping the first strict minimum
    /// finds; [`Bvh::closest`] returns any of them).
    pub fn closest_lowest(&self, p: Vec3) -> Closest {
        self.search::<true>(p, None, -1.0)
    }

    /// The traversal of [`Bvh::closest_or_within`] and, with `LOWEST`, of
    /// [`Bvh::closest_lowest`] (ties go to the lower face, and boxes at the best distance so
    /// far are still searched for one).
    fn search<const LOWEST: bool>(&self, p: Vec3, hint: Option<u32>, stop2: f64) -> Closest {
        // whether a box at squared distance `d2` may hold a better answer than `best`
        let open = |d2: f64, best: f64| if LOWEST { d2 <= best } else { d2 < best };
        let mut best = Closest {
            distance2: f64::INFINITY,
            point: p,
            face: 0,
        };
        if let Some(slot) = hint.and_then(|f| self.slot_of.get(f as usize)) {
            self.visit::<LOWEST>(p, *slot as usize, &mut best);
            if best.distance2 <= stop2 {
                return best;
            }
        }
        let mut stack = [(0u32, 0.0f64); MAX_DEPTH + 2];
        let mut top = 0usize;
        let root = &self.nodes[0];
        stack[0] = (0, box_distance2(p, root.lo, root.hi));
        top += 1;
        while top > 0 {
            top -= 1;
            let (id, d2) = stack[top];
            if !open(d2, best.distance2) {
                continue;
            }
            let node = &self.nodes[id as usize];
            if node.count > 0 {
                let first = node.first as usize;
                for slot in first..first + node.count as usize {
                    self.visit::<LOWEST>(p, slot, &mut best);
                }
                if best.distance2 <= stop2 {
                    return best;
                }
                continue;
            }
            let l = node.first as usize;
            let (nl, nr) = (&self.nodes[l], &self.nodes[l + 1]);
            let dl = box_distance2(p, nl.lo, nl.hi);
            let dr = box_distance2(p, nr.lo, nr.hi);
            // push the farther child first so the nearer one is searched first
            let (near, dn, far, df) = if dl <= dr {
                (l, dl, l + 1, dr)
            } else {
                (l + 1, dr, l, dl)
            };
            if open(df, best.distance2) {
                stack[top] = (far as u32, df);
                top += 1;
            }
            if open(dn, best.distance2) {
                stack[top] = (near as u32, dn);
                top += 1;
            }
        }
        best
    }

    /// Squared distance from `p` to the input face `face` (`+∞` when out of range).
    pub fn face_distance2(&self, p: Vec3, face: u32) -> f64 {
        match self.slot_of.get(face as usize) {
            Some(&slot) => {
                let [a, b, c] = self.tris[slot as usize];
                distance::point_triangle_distance2(p, a, b, c)
            }
            None => f64::INFINITY,
        }
    }

    #[inline]
    fn visit<const LOWEST: bool>(&self, p: Vec3, slot: usize, best: &mut Closest) {
        let [a, b, c] = self.tris[slot];
        let q = distance::closest_point_on_triangle(p, a, b, c);
        let d2 = geometry::norm2(geometry::sub(p, q));
        let face = self.face_of[slot];
        if d2 < best.distance2 || (LOWEST && d2 == best.distance2 && face < best.face) {
            *best = Closest {
                distance2: d2,
                point: q,
                face,
            };
        }
    }
}

/// Squared distance from `p` to the box `[lo, hi]` (0 inside).
#[inline]
fn box_distance2(p: Vec3, lo: Vec3, hi: Vec3) -> f64 {
    let mut s = 0.0;
    for d in 0..3 {
        let e = (lo[d] - p[d]).max(p[d] - hi[d]).max(0.0);
        s += e * e;
    }
    s
}

/// An axis-aligned box `(min, max)`.
type Aabb = (Vec3, Vec3);

/// The empty box (the identity of [`grow`]).
const EMPTY: Aabb = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);

fn grow(acc: &mut Aabb, b: &Aabb) {
    for d in 0..3 {
        acc.0[d] = acc.0[d].min(b.0[d]);
        acc.1[d] = acc.1[d].max(b.1[d]);
    }
}

fn union_box(boxes: impl Iterator<Item = Aabb>) -> Aabb {
    let mut acc = EMPTY;
    for b in boxes {
        grow(&mut acc, &b);
    }
    acc
}

/// Half the surface area of a box (the SAH weight).
fn half_area((lo, hi): Aabb) -> f64 {
    let e = geometry::sub(hi, lo);
    e[0] * e[1] + e[1] * e[2] + e[2] * e[0]
}

/// A triangle during the build: its box, the box center (its position for splitting), its id.
#[derive(Debug, Clone, Copy)]
struct Item {
    lo: Vec3,
    hi: Vec3,
    centroid: Vec3,
    face: u32,
}

/// A node still to build: its item range, depth, and the bounds of its items' boxes and of
/// their centroids (known from the parent's split, so no pass is spent recomputing them).
struct Pending {
    node: usize,
    begin: usize,
    end: usize,
    depth: usize,
    bounds: Aabb,
    cbounds: Aabb,
}

/// Reorders `range` (> `LEAF_SIZE` items, centroid bounds `cbounds`) into two non-empty parts;
/// returns the size of the first and both parts' box and centroid bounds. The split is the
/// binned-SAH one along the longest centroid axis, or the median along it when `median` is set
/// or SAH cannot separate the items.
fn split(range: &mut [Item], cbounds: Aabb, median: bool) -> (usize, [Aabb; 2], [Aabb; 2]) {
    let (clo, chi) = cbounds;
    let ext = geometry::sub(chi, clo);
    let axis = if ext[0] >= ext[1] && ext[0] >= ext[2] {
        0
    } else if ext[1] >= ext[2] {
        1
    } else {
        2
    };
    let n = range.len();
    if !median && ext[axis] > 0.0 {
        let scale = BINS as f64 / ext[axis];
        let bin_of = |it: &Item| -> usize {
            (((it.centroid[axis] - clo[axis]) * scale) as usize).min(BINS - 1)
        };
        let mut count = [0usize; BINS];
        let mut bbox = [EMPTY; BINS];
        let mut cbox = [EMPTY; BINS];
        for it in range.iter() {
            let b = bin_of(it);
            count[b] += 1;
            grow(&mut bbox[b], &(it.lo, it.hi));
            grow(&mut cbox[b], &(it.centroid, it.centroid));
        }
        // sweep from the right for suffix costs, then from the left for the total
        let mut right_cost = [0.0f64; BINS];
        let (mut acc, mut cnt) = (EMPTY, 0usize);
        for b in (1..BINS).rev() {
            grow(&mut acc, &bbox[b]);
            cnt += count[b];
            right_cost[b] = if cnt > 0 {
                half_area(acc) * cnt as f64
            } else {
                0.0
            };
        }
        let (mut acc, mut cnt) = (EMPTY, 0usize);
        let mut best = (f64::INFINITY, 0usize);
        for b in 0..BINS - 1 {
            grow(&mut acc, &bbox[b]);
            cnt += count[b];
            if cnt == 0 || cnt == n {
                continue;
            }
            let cost = half_area(acc) * cnt as f64 + right_cost[b + 1];
            if cost < best.0 {
                best = (cost, b);
            }
        }
        if best.0.is_finite() {
            let cut = best.1;
            let mid = partition_in_place(range, |it| bin_of(it) <= cut);
            if mid > 0 && mid < n {
                let mut bounds = [EMPTY; 2];
                let mut cb = [EMPTY; 2];
                for b in 0..BINS {
                    let side = usize::from(b > cut);
                    grow(&mut bounds[side], &bbox[b]);
                    grow(&mut cb[side], &cbox[b]);
                }
                return (mid, bounds, cb);
            }
        }
    }
    let mid = n / 2;
    range.select_nth_unstable_by(mid, |x, y| x.centroid[axis].total_cmp(&y.centroid[axis]));
    let (l, r) = range.split_at(mid);
    let boxes = |part: &[Item]| union_box(part.iter().map(|it| (it.lo, it.hi)));
    let centers = |part: &[Item]| union_box(part.iter().map(|it| (it.centroid, it.centroid)));
    (mid, [boxes(l), boxes(r)], [centers(l), centers(r)])
}

/// Moves the elements satisfying `pred` to the front; returns their count.
fn partition_in_place(v: &mut [Item], pred: impl Fn(&Item) -> bool) -> usize {
    let mut i = 0;
    for j in 0..v.len() {
        if pred(&v[j]) {
            v.swap(i, j);
            i += 1;
        }
    }
    i
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::shapes;

    /// The least squared distance from `p` to a face of `mesh`, and the first face (in order)
    /// at it.
    fn first_nearest(mesh: &TriMesh, p: Vec3) -> (f64, u32) {
        let mut first = (f64::INFINITY, 0u32);
        for f in 0..mesh.num_faces() {
            let [a, b, c] = mesh.corners(f);
            let d2 = distance::point_triangle_distance2(p, a, b, c);
            if d2 < first.0 {
                first = (d2, f as u32);
            }
        }
        first
    }

    fn brute(mesh: &TriMesh, p: Vec3) -> f64 {
        first_nearest(mesh, p).0
    }

    #[test]
    fn matches_brute_force_on_a_sphere_and_a_single_triangle() {
        let mesh = shapes::icosphere(3);
        let bvh = Bvh::new(&mesh);
        assert_eq!(bvh.len(), mesh.num_faces());
        for i in 0..200 {
            let t = i as f64 * 0.37;
            let p = [1.7 * t.sin(), 0.9 * (1.3 * t).cos(), 0.1 * t - 1.0];
            let c = bvh.closest(p, None);
            assert_eq!(c.distance2, brute(&mesh, p));
            let hinted = bvh.closest(p, Some(i));
            assert_eq!(hinted.distance2, c.distance2);
        }
        let one = TriMesh::new(
            vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            vec![[0, 1, 2]],
        )
        .unwrap();
        let bvh = Bvh::new(&one);
        assert_eq!(bvh.closest([0.2, 0.2, 1.0], None).distance2, 1.0);
        assert_eq!(bvh.closest([0.2, 0.2, 1.0], Some(7)).face, 0);
    }

    #[test]
    fn an_early_stop_is_exact_beyond_its_radius_and_within_it_otherwise() {
        let mesh = shapes::icosphere(3);
        let bvh = Bvh::new(&mesh);
        for i in 0..300 {
            let t = i as f64 * 0.29;
            let p = [1.5 * t.sin(), 1.1 * (0.7 * t).cos(), 0.05 * t - 0.8];
            let exact = brute(&mesh, p);
            for stop2 in [0.0, 0.5 * exact, exact, 2.0 * exact, 0.01] {
                let q = bvh.closest_or_within(p, Some(i % 40), stop2);
                let [a, b, c] = mesh.corners(q.face as usize);
                assert_eq!(q.distance2, distance::point_triangle_distance2(p, a, b, c));
                if exact > stop2 {
                    assert_eq!(q.distance2, exact, "beyond the radius: the exact distance");
                } else {
                    assert!(q.distance2 <= stop2, "within the radius: a point within it");
                }
            }
        }
    }

    #[test]
    fn the_lowest_face_wins_ties_as_in_a_scan() {
        // points nearest a shared vertex or edge: several faces at the same distance
        let mesh = shapes::cube(3);
        let bvh = Bvh::new(&mesh);
        for i in 0..400 {
            let t = i as f64 * 0.61;
            let p = [1.6 * t.sin(), 1.4 * (0.9 * t).cos(), 1.2 * (0.3 * t).sin()];
            let q = bvh.closest_lowest(p);
            assert_eq!((q.distance2, q.face), first_nearest(&mesh, p));
        }
        for corner in [[2.0, 2.0, 2.0], [-1.0, -1.0, -1.0], [0.5, -1.0, 2.0]] {
            let q = bvh.closest_lowest(corner);
            assert_eq!((q.distance2, q.face), first_nearest(&mesh, corner));
        }
    }

    #[test]
    fn identical_centroids_fall_back_to_median_splits() {
        // 100 copies of the same triangle: SAH cannot separate them
        let p = vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let mesh = TriMesh::new(p, vec![[0, 1, 2]; 100]).unwrap();
        let bvh = Bvh::new(&mesh);
        assert!(bvh.nodes.iter().all(|n| n.count as usize <= LEAF_SIZE));
        assert_eq!(bvh.closest([0.0, 0.0, -2.0], None).distance2, 4.0);
    }
}
