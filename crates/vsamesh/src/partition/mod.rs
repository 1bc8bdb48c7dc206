//! Geometry partitioning (paper §3.3): distortion-minimizing flooding from one seed face per
//! proxy, and the per-region statistics a Lloyd step needs.
//!
//! * [`flood`] — the global priority-queue region growing. Every popped face joins the region
//!   that pushed it; regions are therefore connected and disjoint, and every face reachable
//!   from a seed is labelled. O(F log F). It runs over [`Node`] records (neighbours, label and
//!   the metric's packed `f32` data in one struct, in Morton order) with a 4-ary heap of `u64`
//!   keys: the data layout, not the algorithm, is what makes it fast.
//! * [`region_moments`] / [`region_stats`] — deterministic parallel reductions over faces
//!   (fixed chunking, partial results summed in chunk order, so the result does not depend on
//!   the number of threads).
//! * [`order`] — the Morton (Z-order) face ordering used internally for memory locality.

pub mod order;
mod queue;

use crate::mesh::topology::NO_FACE;
use crate::metric::{FaceData, Metric, Moments, Plane};
use rayon::prelude::*;

pub use queue::FloodQueue;

/// Label of a face that no region has claimed yet.
pub const UNASSIGNED: u32 = u32::MAX;

/// Faces per chunk of the parallel reductions (fixed, so results do not depend on threads).
const CHUNK: usize = 1 << 14;

/// "No neighbour" in a [`Node`]'s 30-bit neighbour field.
pub const NO_NODE: u32 = (1 << 30) - 1;

/// One face as the flood sees it: neighbours (30-bit face id, and in the top 2 bits the slot
/// of the neighbour's edge that points back here), the current label, and the metric's packed
/// data — one record, so that visiting a face touches one or two cache lines.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct Node<P> {
    /// `face | back_slot << 30`, or [`NO_NODE`] across a barrier edge.
    pub nbr: [u32; 3],
    /// Region label, or [`UNASSIGNED`].
    pub label: u32,
    /// The metric's packed face data.
    pub data: P,
}

/// Builds the flood records of every face from neighbour triples (with [`NO_FACE`]) and the
/// face data.
pub fn build_nodes<M: Metric>(data: &FaceData, neighbors: &[[u32; 3]]) -> Vec<Node<M::Packed>> {
    neighbors
        .par_iter()
        .enumerate()
        .map(|(f, nb)| {
            let mut packed = [NO_NODE; 3];
            for (i, &g) in nb.iter().enumerate() {
                if g != NO_FACE {
                    let back = neighbors[g as usize]
                        .iter()
                        .position(|&h| h as usize == f)
                        .unwrap_or(0) as u32;
                    packed[i] = g | (back << 30);
                }
            }
            Node {
                nbr: packed,
                label: UNASSIGNED,
                data: M::pack_face(data, f),
            }
        })
        .collect()
}

/// Distortion-minimizing flooding.
///
/// `labels` holds, on entry, [`UNASSIGNED`] for every face to be flooded and a fixed label for
/// faces that must not change (this is how a split floods inside a single region); on exit the
/// flooded labels. `seeds` are `(face, label)` pairs: each seed face is given its label and
/// grows region `label` with proxy `planes[label]`. A face reached by no seed stays
/// [`UNASSIGNED`].
pub fn flood<M: Metric>(
    nodes: &mut [Node<M::Packed>],
    planes: &[Plane],
    seeds: &[(u32, u32)],
    labels: &mut [u32],
    queue: &mut FloodQueue,
) {
    for (n, &l) in nodes.iter_mut().zip(labels.iter()) {
        n.label = l;
    }
    let proxies: Vec<M::PackedProxy> = planes.iter().map(M::pack_proxy).collect();
    flood_nodes::<M>(nodes, &proxies, seeds, queue);
    for (l, n) in labels.iter_mut().zip(nodes.iter()) {
        *l = n.label;
    }
}

/// The flood proper, over node labels.
fn flood_nodes<M: Metric>(
    nodes: &mut [Node<M::Packed>],
    proxies: &[M::PackedProxy],
    seeds: &[(u32, u32)],
    queue: &mut FloodQueue,
) {
    queue.clear();
    #[inline(always)]
    fn push_neighbors<M: Metric>(
        nodes: &[Node<M::Packed>],
        f: usize,
        proxy: &M::PackedProxy,
        label_unassigned: u32,
        queue: &mut FloodQueue,
    ) {
        for &packed in &nodes[f].nbr {
            if packed == NO_NODE {
                continue;
            }
            let g = packed & NO_NODE;
            let node = &nodes[g as usize];
            if node.label == label_unassigned {
                queue.push(M::packed_error(&node.data, proxy), g, (packed >> 30) as u8);
            }
        }
    }
    for &(f, l) in seeds {
        if nodes[f as usize].label == UNASSIGNED {
            nodes[f as usize].label = l;
        }
    }
    for &(f, _) in seeds {
        let l = nodes[f as usize].label as usize;
        push_neighbors::<M>(nodes, f as usize, &proxies[l], UNASSIGNED, queue);
    }
    while let Some((g, slot)) = queue.pop() {
        let g = g as usize;
        if nodes[g].label != UNASSIGNED {
            continue;
        }
        let from = (nodes[g].nbr[slot as usize] & NO_NODE) as usize;
        let l = nodes[from].label;
        nodes[g].label = l;
        push_neighbors::<M>(nodes, g, &proxies[l as usize], UNASSIGNED, queue);
    }
}

/// Moments of every region: `k` entries, from `labels` (all assigned, `< k`).
pub fn region_moments(data: &FaceData, labels: &[u32], k: usize) -> Vec<Moments> {
    let partials: Vec<Vec<Moments>> = labels
        .par_chunks(CHUNK)
        .enumerate()
        .map(|(c, chunk)| {
            let mut acc = vec![Moments::default(); k];
            for (i, &l) in chunk.iter().enumerate() {
                acc[l as usize].add(&data.face_moments(c * CHUNK + i));
            }
            acc
        })
        .collect();
    let mut total = vec![Moments::default(); k];
    for part in &partials {
        for (t, p) in total.iter_mut().zip(part) {
            t.add(p);
        }
    }
    total
}

/// What one pass over a region's faces learns about it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegionStats {
    /// Σ of face errors against the region's proxy (summed face by face: exact, no
    /// cancellation).
    pub error: f64,
    /// Number of faces.
    pub faces: u32,
    /// Face of least error, preferring faces of positive area (the next seed).
    pub best_face: u32,
    /// Face of greatest error (where an inserted proxy is seeded).
    pub worst_face: u32,
    /// Error of `worst_face`.
    pub worst_error: f64,
    best_error: f64,
    best_has_area: bool,
}

impl RegionStats {
    const EMPTY: RegionStats = RegionStats {
        error: 0.0,
        faces: 0,
        best_face: u32::MAX,
        worst_face: u32::MAX,
        worst_error: -1.0,
        best_error: f64::INFINITY,
        best_has_area: false,
    };

    #[inline]
    fn add_face(&mut self, f: u32, e: f64, has_area: bool) {
        self.error += e;
        self.faces += 1;
        // ties go to the lower face index, so chunk merging below is order-independent
        if (has_area && !self.best_has_area)
            || (has_area == self.best_has_area && e < self.best_error)
        {
            self.best_face = f;
            self.best_error = e;
            self.best_has_area = has_area;
        }
        // ties go to the *higher* index, so a region of equal errors has worst ≠ best
        if e >= self.worst_error {
            self.worst_face = f;
            self.worst_error = e;
        }
    }

    /// Merges the stats of a later chunk (higher face indices) into `self`.
    fn absorb(&mut self, o: &RegionStats) {
        if o.faces == 0 {
            return;
        }
        self.error += o.error;
        self.faces += o.faces;
        if (o.best_has_area && !self.best_has_area)
            || (o.best_has_area == self.best_has_area && o.best_error < self.best_error)
        {
            self.best_face = o.best_face;
            self.best_error = o.best_error;
            self.best_has_area = o.best_has_area;
        }
        if o.worst_error >= self.worst_error {
            self.worst_face = o.worst_face;
            self.worst_error = o.worst_error;
        }
    }
}

/// Per-region error, seed and worst face against `planes`: `k` entries.
pub fn region_stats<M: Metric>(
    data: &FaceData,
    labels: &[u32],
    planes: &[Plane],
) -> Vec<RegionStats> {
    let k = planes.len();
    let partials: Vec<Vec<RegionStats>> = labels
        .par_chunks(CHUNK)
        .enumerate()
        .map(|(c, chunk)| {
            let mut acc = vec![RegionStats::EMPTY; k];
            for (i, &l) in chunk.iter().enumerate() {
                let f = c * CHUNK + i;
                let e = M::face_error(data, f, &planes[l as usize]);
                acc[l as usize].add_face(f as u32, e, data.area[f] > 0.0);
            }
            acc
        })
        .collect();
    let mut total = vec![RegionStats::EMPTY; k];
    for part in &partials {
        for (t, p) in total.iter_mut().zip(part) {
            t.absorb(p);
        }
    }
    total
}
