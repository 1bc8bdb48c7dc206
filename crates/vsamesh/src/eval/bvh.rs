//! A bounding-volume hierarchy over the triangles of a mesh, for exact closest-point queries.
//!
//! Build: top-down binned SAH (I. Wald, "On fast construction of SAH-based bounding volume
//! hierarchies", 2007): at each node the triangle centroids are binned along the longest axis of
//! their bounding box and the split minimizing `area(L)·|L| + area(R)·|R|` is taken; a median
//! split replaces it where SAH cannot separate the centroids and below a depth limit, so the
//! tree depth stays bounded (≤ [`MAX_DEPTH`]) for any input. Nodes are one flat array, children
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
        let nf = mesh.num_faces();
        let mut boxes = Vec::with_capacity(nf);
        let mut centroids = Vec::with_capacity(nf);
        for f in 0..nf {
            let [a, b, c] = mesh.corners(f);
            let mut lo = a;
            let mut hi = a;
            for p in [b, c] {
                for d in 0..3 {
                    lo[d] = lo[d].min(p[d]);
                    hi[d] = hi[d].max(p[d]);
                }
            }
            boxes.push((lo, hi));
            centroids.push(geometry::scale(geometry::add(lo, hi), 0.5));
        }
        let mut order: Vec<u32> = (0..nf as u32).collect();
        let mut nodes = Vec::with_capacity(2 * nf.div_ceil(LEAF_SIZE).max(1));
        nodes.push(Node {
            lo: [0.0; 3],
            hi: [0.0; 3],
            first: 0,
            count: 0,
        });
        // (node, begin, end, depth)
        let mut todo = vec![(0usize, 0usize, nf, 0usize)];
        while let Some((node, begin, end, depth)) = todo.pop() {
            let range = &mut order[begin..end];
            let (lo, hi) = union_box(range.iter().map(|&f| boxes[f as usize]));
            nodes[node].lo = lo;
            nodes[node].hi = hi;
            if range.len() <= LEAF_SIZE {
                nodes[node].first = begin as u32;
                nodes[node].count = range.len() as u32;
                continue;
            }
            let mid = begin + split(range, &boxes, &centroids, depth >= SAH_DEPTH);
            let left = nodes.len();
            for _ in 0..2 {
                nodes.push(Node {
                    lo: [0.0; 3],
                    hi: [0.0; 3],
                    first: 0,
                    count: 0,
                });
            }
            nodes[node].first = left as u32;
            nodes[node].count = 0;
            todo.push((left + 1, mid, end, depth + 1));
            todo.push((left, begin, mid, depth + 1));
        }
        let tris = order.iter().map(|&f| mesh.corners(f as usize)).collect();
        let mut slot_of = vec![0u32; nf];
        for (slot, &f) in order.iter().enumerate() {
            slot_of[f as usize] = slot as u32;
        }
        Self {
            nodes,
            tris,
            face_of: order,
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
        let mut best = Closest {
            distance2: f64::INFINITY,
            point: p,
            face: 0,
        };
        if let Some(slot) = hint.and_then(|f| self.slot_of.get(f as usize)) {
            self.visit(p, *slot as usize, &mut best);
        }
        let mut stack = [(0u32, 0.0f64); MAX_DEPTH + 2];
        let mut top = 0usize;
        let root = &self.nodes[0];
        stack[0] = (0, box_distance2(p, root.lo, root.hi));
        top += 1;
        while top > 0 {
            top -= 1;
            let (id, d2) = stack[top];
            if d2 >= best.distance2 {
                continue;
            }
            let node = &self.nodes[id as usize];
            if node.count > 0 {
                let first = node.first as usize;
                for slot in first..first + node.count as usize {
                    self.visit(p, slot, &mut best);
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
            if df < best.distance2 {
                stack[top] = (far as u32, df);
                top += 1;
            }
            if dn < best.distance2 {
                stack[top] = (near as u32, dn);
                top += 1;
            }
        }
        best
    }

    #[inline]
    fn visit(&self, p: Vec3, slot: usize, best: &mut Closest) {
        let [a, b, c] = self.tris[slot];
        let q = distance::closest_point_on_triangle(p, a, b, c);
        let d2 = geometry::norm2(geometry::sub(p, q));
        if d2 < best.distance2 {
            *best = Closest {
                distance2: d2,
                point: q,
                face: self.face_of[slot],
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

fn union_box(boxes: impl Iterator<Item = (Vec3, Vec3)>) -> (Vec3, Vec3) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for (l, h) in boxes {
        for d in 0..3 {
            lo[d] = lo[d].min(l[d]);
            hi[d] = hi[d].max(h[d]);
        }
    }
    (lo, hi)
}

fn half_area(lo: Vec3, hi: Vec3) -> f64 {
    let e = geometry::sub(hi, lo);
    e[0] * e[1] + e[1] * e[2] + e[2] * e[0]
}

/// Reorders `range` (> `LEAF_SIZE` faces) into two non-empty parts and returns the size of the
/// first: the binned-SAH split along the longest centroid axis, or the median along it when
/// `median` is set or SAH leaves a side empty.
fn split(range: &mut [u32], boxes: &[(Vec3, Vec3)], centroids: &[Vec3], median: bool) -> usize {
    let (clo, chi) = union_box(range.iter().map(|&f| {
        let c = centroids[f as usize];
        (c, c)
    }));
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
        let bin_of = |f: u32| -> usize {
            (((centroids[f as usize][axis] - clo[axis]) * scale) as usize).min(BINS - 1)
        };
        let mut count = [0usize; BINS];
        let mut bbox = [([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]); BINS];
        for &f in range.iter() {
            let b = bin_of(f);
            count[b] += 1;
            let (l, h) = boxes[f as usize];
            for d in 0..3 {
                bbox[b].0[d] = bbox[b].0[d].min(l[d]);
                bbox[b].1[d] = bbox[b].1[d].max(h[d]);
            }
        }
        // sweep from the right for suffix areas, then from the left for the cost
        let mut right_cost = [0.0f64; BINS];
        let (mut lo, mut hi, mut cnt) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3], 0usize);
        for b in (1..BINS).rev() {
            for d in 0..3 {
                lo[d] = lo[d].min(bbox[b].0[d]);
                hi[d] = hi[d].max(bbox[b].1[d]);
            }
            cnt += count[b];
            right_cost[b] = if cnt > 0 {
                half_area(lo, hi) * cnt as f64
            } else {
                0.0
            };
        }
        let (mut lo, mut hi, mut cnt) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3], 0usize);
        let mut best = (f64::INFINITY, 0usize);
        for b in 0..BINS - 1 {
            for d in 0..3 {
                lo[d] = lo[d].min(bbox[b].0[d]);
                hi[d] = hi[d].max(bbox[b].1[d]);
            }
            cnt += count[b];
            if cnt == 0 || cnt == n {
                continue;
            }
            let cost = half_area(lo, hi) * cnt as f64 + right_cost[b + 1];
            if cost < best.0 {
                best = (cost, b);
            }
        }
        if best.0.is_finite() {
            let cut = best.1;
            let mid = partition_in_place(range, |f| bin_of(f) <= cut);
            if mid > 0 && mid < n {
                return mid;
            }
        }
    }
    let mid = n / 2;
    range.select_nth_unstable_by(mid, |&x, &y| {
        centroids[x as usize][axis].total_cmp(&centroids[y as usize][axis])
    });
    mid
}

/// Moves the elements satisfying `pred` to the front; returns their count.
fn partition_in_place(v: &mut [u32], pred: impl Fn(u32) -> bool) -> usize {
    let mut i = 0;
    for j in 0..v.len() {
        if pred(v[j]) {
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

    fn brute(mesh: &TriMesh, p: Vec3) -> f64 {
        (0..mesh.num_faces())
            .map(|f| {
                let [a, b, c] = mesh.corners(f);
                distance::point_triangle_distance2(p, a, b, c)
            })
            .fold(f64::INFINITY, f64::min)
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
    fn identical_centroids_fall_back_to_median_splits() {
        // 100 copies of the same triangle: SAH cannot separate them
        let p = vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let mesh = TriMesh::new(p, vec![[0, 1, 2]; 100]).unwrap();
        let bvh = Bvh::new(&mesh);
        assert!(bvh.nodes.iter().all(|n| n.count as usize <= LEAF_SIZE));
        assert_eq!(bvh.closest([0.0, 0.0, -2.0], None).distance2, 4.0);
    }
}
