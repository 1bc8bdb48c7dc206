//! Geometry partitioning (paper §3.3): distortion-minimizing flooding from one seed face per
//! proxy, and the per-region statistics a Lloyd step needs.
//!
//! * [`flood`] — the global priority-queue region growing. Every popped face joins the region
//!   that pushed it; regions are therefore connected and disjoint, and every face reachable
//!   from a seed is labelled. O(F log F).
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

/// The adjacency the flood walks: neighbour faces and, for each, the slot of the edge that
/// points back (so a queue entry can name the face that pushed it in two bits).
#[derive(Debug, Clone, Default)]
pub struct FloodGraph {
    /// `neighbors[f][i]`: face across edge `i` of `f`, or [`NO_FACE`].
    pub neighbors: Vec<[u32; 3]>,
    /// `back[f][i]`: the slot `j` with `neighbors[neighbors[f][i]][j] == f` (0 if none).
    pub back: Vec<[u8; 3]>,
}

impl FloodGraph {
    /// Builds the graph from neighbour triples.
    pub fn new(neighbors: Vec<[u32; 3]>) -> Self {
        let back = neighbors
            .iter()
            .enumerate()
            .map(|(f, nb)| {
                let mut b = [0u8; 3];
                for (i, &g) in nb.iter().enumerate() {
                    if g != NO_FACE {
                        let j = neighbors[g as usize]
                            .iter()
                            .position(|&h| h as usize == f)
                            .unwrap_or(0);
                        b[i] = j as u8;
                    }
                }
                b
            })
            .collect();
        Self { neighbors, back }
    }

    /// Number of faces.
    pub fn len(&self) -> usize {
        self.neighbors.len()
    }

    /// Whether the graph has no faces.
    pub fn is_empty(&self) -> bool {
        self.neighbors.is_empty()
    }
}

/// Distortion-minimizing flooding.
///
/// `labels` holds, on entry, [`UNASSIGNED`] for every face to be flooded and a fixed label for
/// faces that must not change (this is how a split floods inside a single region). `seeds` are
/// `(face, label)` pairs: each seed face is given its label and grows region `label` with
/// proxy `planes[label]`. A face reached by no seed stays [`UNASSIGNED`].
pub fn flood<M: Metric>(
    data: &FaceData,
    graph: &FloodGraph,
    planes: &[Plane],
    seeds: &[(u32, u32)],
    labels: &mut [u32],
    queue: &mut FloodQueue,
) {
    queue.clear();
    let nb = &graph.neighbors;
    let back = &graph.back;
    for &(f, l) in seeds {
        if labels[f as usize] == UNASSIGNED {
            labels[f as usize] = l;
        }
    }
    let push_neighbors = |f: usize, labels: &[u32], queue: &mut FloodQueue| {
        let plane = &planes[labels[f] as usize];
        for i in 0..3 {
            let g = nb[f][i];
            if g != NO_FACE && labels[g as usize] == UNASSIGNED {
                let e = M::face_error(data, g as usize, plane);
                queue.push(e, g, back[f][i]);
            }
        }
    };
    for &(f, _) in seeds {
        push_neighbors(f as usize, labels, queue);
    }
    while let Some((g, slot)) = queue.pop() {
        let g = g as usize;
        if labels[g] != UNASSIGNED {
            continue;
        }
        let from = nb[g][slot as usize] as usize;
        labels[g] = labels[from];
        push_neighbors(g, labels, queue);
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
