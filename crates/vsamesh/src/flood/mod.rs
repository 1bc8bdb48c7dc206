//! Geometry partitioning (paper §3.3): distortion-minimizing flooding from one seed face per
//! proxy, and the per-region statistics a Lloyd step needs.
//!
//! * [`flood`] — the global priority-queue region growing. Every popped face joins the region
//!   that pushed it; regions are therefore connected and disjoint, and every face reachable
//!   from a seed is labelled. O(F log F). It runs over [`Node`] records (neighbours, label and
//!   the metric's packed `f32` data in one struct, in Morton order) with a 4-ary heap of `u64`
//!   keys behind a sorted look-ahead buffer that lets it prefetch the records it will pop, and
//!   never pushes an entry that could only pop stale: memory latency, not arithmetic, is what
//!   it is bound by. The labels are exactly those of the plain priority-queue flood.
//! * [`region_moments`] / [`region_stats`] — deterministic parallel reductions over faces
//!   (fixed chunking, partial results summed in chunk order, so the result does not depend on
//!   the number of threads).
//! * [`relax`] — boundary relaxation, the fast alternative to re-flooding: boundary faces move
//!   to adjacent regions where that lowers the distortion, regions stay connected, the energy
//!   never rises.
//! * [`order`] — the Morton (Z-order) face ordering used internally for memory locality.

pub mod order;
mod queue;
mod relax;

use crate::graph::Neighbours;
use crate::mesh::topology::NO_FACE;
use crate::metric::{FaceData, Metric, MetricKind, Moments, Plane};
use rayon::prelude::*;

pub use queue::FloodQueue;
pub use relax::{relax, RelaxScratch};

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
/// [`UNASSIGNED`]. Regions grow across the edge neighbours of the nodes and the `extra`
/// neighbours (entries pushed through an extra neighbour carry slot 3; with none, the flood is
/// the triangle-only one, instruction for instruction).
pub fn flood<M: Metric>(
    nodes: &mut [Node<M::Packed>],
    extra: &Neighbours,
    planes: &[Plane],
    seeds: &[(u32, u32)],
    labels: &mut [u32],
    queue: &mut FloodQueue,
) {
    for (n, &l) in nodes.iter_mut().zip(labels.iter()) {
        n.label = l;
    }
    let proxies: Vec<M::PackedProxy> = planes.iter().map(M::pack_proxy).collect();
    let filter = proxies.len() <= LABEL_MASK as usize;
    if extra.is_empty() {
        flood_nodes::<M, false>(nodes, extra, &proxies, seeds, queue, filter);
    } else {
        flood_nodes::<M, true>(nodes, extra, &proxies, seeds, queue, filter);
    }
    for (l, n) in labels.iter_mut().zip(nodes.iter()) {
        *l = n.label;
    }
}

/// Slot of the queue entries pushed through an extra neighbour (edge slots are 0..3).
const EXTRA_SLOT: u32 = 3;

/// The flood proper, over node labels; `EXTRA` walks the extra neighbours too.
fn flood_nodes<M: Metric, const EXTRA: bool>(
    nodes: &mut [Node<M::Packed>],
    extra: &Neighbours,
    proxies: &[M::PackedProxy],
    seeds: &[(u32, u32)],
    queue: &mut FloodQueue,
    filter: bool,
) {
    queue.clear();
    // An unassigned face with entries in the queue has, instead of `UNASSIGNED`, the label
    // `QUEUED | slot << 29 | l` of the least entry the plain flood would have pushed for it:
    // `l` is that entry's region (so its error is known: recomputed against proxy `l` from
    // the face's record, which is in cache) and `slot` its edge. A greater new entry would pop
    // after that one, when the face is already labelled: it is not pushed. A smaller one with
    // the same error would pop exactly when the queued one does (only entries of this face
    // lie between them): it is not pushed either, but its region and slot replace the stored
    // ones. The popped face then takes the stored region. This drops the stale entries (a
    // third of all pushes) without changing when any face is labelled or with what, so the
    // labels are those of the plain flood bit for bit. With 2²⁹ regions or more the label has
    // no room: every entry is pushed and the label comes from the face across the entry's
    // edge (`filter` false; through an extra neighbour, from the labelled extra neighbour of
    // least error, then least label).
    #[inline(always)]
    fn push_one<M: Metric>(
        nodes: &mut [Node<M::Packed>],
        g: u32,
        slot: u32,
        proxies: &[M::PackedProxy],
        l: u32,
        filter: bool,
        queue: &mut FloodQueue,
    ) {
        let proxy = &proxies[l as usize];
        let node = &mut nodes[g as usize];
        if node.label < QUEUED {
            return;
        }
        let key = queue::error_key(M::packed_error(&node.data, proxy));
        if filter {
            if node.label != UNASSIGNED {
                let old = (node.label & LABEL_MASK) as usize;
                let old_key = queue::error_key(M::packed_error(&node.data, &proxies[old]));
                let old_slot = (node.label >> 29) & 3;
                if (key, slot) >= (old_key, old_slot) {
                    return;
                }
                if key == old_key {
                    // the queued entry pops exactly when this one would (only entries of
                    // this face lie between them): it takes this one's label instead
                    node.label = QUEUED | slot << 29 | l;
                    return;
                }
            }
            node.label = QUEUED | slot << 29 | l;
        }
        queue.push_key(key, g, slot as u8);
    }
    #[inline(always)]
    fn push_neighbors<M: Metric, const EXTRA: bool>(
        nodes: &mut [Node<M::Packed>],
        extra: &Neighbours,
        f: usize,
        proxies: &[M::PackedProxy],
        l: u32,
        filter: bool,
        queue: &mut FloodQueue,
    ) {
        let nbr = nodes[f].nbr;
        for packed in nbr {
            if packed == NO_NODE {
                continue;
            }
            push_one::<M>(
                nodes,
                packed & NO_NODE,
                packed >> 30,
                proxies,
                l,
                filter,
                queue,
            );
        }
        if EXTRA {
            for &g in extra.of(f) {
                push_one::<M>(nodes, g, EXTRA_SLOT, proxies, l, filter, queue);
            }
        }
    }
    for &(f, l) in seeds {
        if nodes[f as usize].label >= QUEUED {
            nodes[f as usize].label = l;
        }
    }
    for &(f, _) in seeds {
        let l = nodes[f as usize].label;
        push_neighbors::<M, EXTRA>(nodes, extra, f as usize, proxies, l, filter, queue);
    }
    while let Some((g, slot)) = queue.pop(|f| prefetch(nodes, f)) {
        // The face popped PEEK pops from now had its record prefetched when it entered the
        // look-ahead buffer; its neighbours' records are what that pop will read next.
        if let Some(h) = queue.peek(PEEK) {
            let node = &nodes[h as usize];
            if node.label >= QUEUED {
                for &packed in &node.nbr {
                    prefetch(nodes, packed & NO_NODE);
                }
            }
        }
        let g = g as usize;
        let queued = nodes[g].label;
        if queued < QUEUED {
            continue;
        }
        let l = if filter {
            queued & LABEL_MASK
        } else if EXTRA && u32::from(slot) == EXTRA_SLOT {
            least_extra_label::<M>(nodes, extra, g, proxies)
        } else {
            nodes[(nodes[g].nbr[slot as usize] & NO_NODE) as usize].label
        };
        nodes[g].label = l;
        push_neighbors::<M, EXTRA>(nodes, extra, g, proxies, l, filter, queue);
    }
}

/// The label of the labelled extra neighbour of `g` whose proxy gives `g` the least error
/// (ties: least label), for the unfiltered flood's entries through extra neighbours.
fn least_extra_label<M: Metric>(
    nodes: &[Node<M::Packed>],
    extra: &Neighbours,
    g: usize,
    proxies: &[M::PackedProxy],
) -> u32 {
    let mut best: Option<(u32, u32)> = None;
    for &h in extra.of(g) {
        let l = nodes[h as usize].label;
        if l >= QUEUED {
            continue;
        }
        let key = queue::error_key(M::packed_error(&nodes[g].data, &proxies[l as usize]));
        if best.is_none_or(|b| (key, l) < b) {
            best = Some((key, l));
        }
    }
    // an entry through an extra neighbour was pushed by a labelled one
    best.map_or(UNASSIGNED, |(_, l)| l)
}

/// Flag of an unassigned face's label while the face has an entry in the queue ([`UNASSIGNED`]
/// has it too; labels are < 2³⁰).
const QUEUED: u32 = 1 << 31;
/// The region in the label of a queued face (below the slot of its least entry).
const LABEL_MASK: u32 = (1 << 29) - 1;

/// How many pops ahead the flood prefetches the neighbours of a face in the look-ahead buffer.
const PEEK: usize = 6;

/// Hints the CPU to fetch `nodes[f]` into the cache (nothing if `f` is out of range, e.g.
/// [`NO_NODE`], or off x86-64).
#[inline(always)]
fn prefetch<P>(nodes: &[Node<P>], f: u32) {
    #[cfg(target_arch = "x86_64")]
    if let Some(node) = nodes.get(f as usize) {
        safe_arch::prefetch_t0(node);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (nodes, f);
}

/// A deterministic reduction over faces by label: `face(acc, f, l)` folds face `f` into the
/// accumulator of its region `l`, chunk by chunk (fixed [`CHUNK`] faces, in parallel), and the
/// chunks' accumulators are merged in chunk order into `k` results starting from `empty`. With
/// `only`, faces of the regions it does not flag are skipped (their results stay `empty`); a
/// flagged region's result is then bit for bit what the full reduction gives it.
fn reduce_by_label<T: Copy + Send + Sync>(
    labels: &[u32],
    k: usize,
    empty: T,
    only: Option<&[bool]>,
    face: impl Fn(&mut T, usize, usize) + Sync,
    merge: impl Fn(&mut T, &T),
) -> Vec<T> {
    let chunk = |c: usize, chunk: &[u32]| {
        let mut acc = vec![empty; k];
        let base = c * CHUNK;
        match only {
            None => {
                for (i, &l) in chunk.iter().enumerate() {
                    face(&mut acc[l as usize], base + i, l as usize);
                }
            }
            Some(only) => {
                for (i, &l) in chunk.iter().enumerate() {
                    if only[l as usize] {
                        face(&mut acc[l as usize], base + i, l as usize);
                    }
                }
            }
        }
        acc
    };
    // one chunk: no thread-pool round trip
    let partials: Vec<Vec<T>> = if labels.len() <= CHUNK {
        vec![chunk(0, labels)]
    } else {
        labels
            .par_chunks(CHUNK)
            .enumerate()
            .map(|(c, labels)| chunk(c, labels))
            .collect()
    };
    let mut total = vec![empty; k];
    for part in &partials {
        for (t, p) in total.iter_mut().zip(part) {
            merge(t, p);
        }
    }
    total
}

/// Moments of every region as metric `M` fits them ([`Metric::face_moments`]): `k` entries,
/// from `labels` (all assigned, `< k`). With `only`, just the flagged regions (the others are
/// zero).
pub fn region_moments<M: Metric>(
    data: &FaceData,
    labels: &[u32],
    k: usize,
    only: Option<&[bool]>,
) -> Vec<Moments> {
    if M::KIND == MetricKind::L21 {
        // L²,¹ leaves the second moments zero: the sums skip them (adding +0 to sums that
        // start at +0 leaves them +0, so the result is bit for bit that of the full sum)
        return reduce_by_label(
            labels,
            k,
            Moments::default(),
            only,
            |acc, f, _| {
                let m = M::face_moments(data, f);
                debug_assert!(m.second == [0.0; 6]);
                acc.area += m.area;
                for d in 0..3 {
                    acc.normal_sum[d] += m.normal_sum[d];
                    acc.first[d] += m.first[d];
                }
            },
            |t, p| t.add(p),
        );
    }
    reduce_by_label(
        labels,
        k,
        Moments::default(),
        only,
        |acc, f, _| acc.add(&M::face_moments(data, f)),
        |t, p| t.add(p),
    )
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

/// Per-region error, seed and worst face against `planes`: `k` entries. With `only`, just the
/// flagged regions (the others are empty).
pub fn region_stats<M: Metric>(
    data: &FaceData,
    labels: &[u32],
    planes: &[Plane],
    only: Option<&[bool]>,
) -> Vec<RegionStats> {
    reduce_by_label(
        labels,
        planes.len(),
        RegionStats::EMPTY,
        only,
        |acc, f, l| {
            let e = M::face_error(data, f, &planes[l]);
            acc.add_face(f as u32, e, data.area[f] > 0.0);
        },
        RegionStats::absorb,
    )
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::mesh::topology::Topology;
    use crate::metric::{L2, L21};
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;

    /// The plain flood (a binary heap of every entry, each with the label of the face that
    /// pushed it; entries through extra neighbours have slot 3 and pop in push order among
    /// equals), on the same `f32` errors.
    fn reference<M: Metric>(
        data: &FaceData,
        neighbors: &[[u32; 3]],
        extra: &Neighbours,
        planes: &[Plane],
        seeds: &[(u32, u32)],
        mut labels: Vec<u32>,
    ) -> Vec<u32> {
        let faces: Vec<M::Packed> = (0..data.len()).map(|f| M::pack_face(data, f)).collect();
        let proxies: Vec<M::PackedProxy> = planes.iter().map(M::pack_proxy).collect();
        let mut heap = BinaryHeap::new();
        let mut seq = 0usize;
        let mut push = |heap: &mut BinaryHeap<_>, labels: &[u32], f: usize| {
            let l = labels[f];
            let edges = neighbors[f].iter().filter(|&&g| g != NO_FACE).map(|&g| {
                let back = neighbors[g as usize]
                    .iter()
                    .position(|&h| h as usize == f)
                    .unwrap();
                (g, back)
            });
            let extras = extra.of(f).iter().map(|&g| (g, 3));
            for (g, slot) in edges.chain(extras).collect::<Vec<_>>() {
                if labels[g as usize] == UNASSIGNED {
                    let e = M::packed_error(&faces[g as usize], &proxies[l as usize]);
                    seq += 1;
                    heap.push(Reverse((queue::error_key(e), g, slot, seq, l)));
                }
            }
        };
        for &(f, l) in seeds {
            if labels[f as usize] == UNASSIGNED {
                labels[f as usize] = l;
            }
        }
        for &(f, _) in seeds {
            push(&mut heap, &labels, f as usize);
        }
        while let Some(Reverse((_, g, _, _, l))) = heap.pop() {
            if labels[g as usize] == UNASSIGNED {
                labels[g as usize] = l;
                push(&mut heap, &labels, g as usize);
            }
        }
        labels
    }

    fn check<M: Metric>(
        data: &FaceData,
        neighbors: &[[u32; 3]],
        extra: &Neighbours,
        planes: &[Plane],
        rng: u64,
    ) {
        let n = data.len();
        let mut nodes = build_nodes::<M>(data, neighbors);
        let mut queue = FloodQueue::new();
        let mut s = rng;
        let mut next = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 33) as usize
        };
        for round in 0..6 {
            // every other round keeps some faces fixed, as a split does
            let init: Vec<u32> = (0..n)
                .map(|_| {
                    if round % 2 == 1 && next() % 4 == 0 {
                        (next() % planes.len()) as u32
                    } else {
                        UNASSIGNED
                    }
                })
                .collect();
            let seeds: Vec<(u32, u32)> = (0..planes.len())
                .map(|l| ((next() % n) as u32, l as u32))
                .collect();
            let want = reference::<M>(data, neighbors, extra, planes, &seeds, init.clone());
            let mut got = init.clone();
            flood::<M>(&mut nodes, extra, planes, &seeds, &mut got, &mut queue);
            assert_eq!(got, want, "round {round}");
            // the path for 2²⁹ regions or more (through extra neighbours it may break ties
            // differently: there it must still give every face a label of a neighbour)
            for (node, &l) in nodes.iter_mut().zip(&init) {
                node.label = l;
            }
            let proxies: Vec<M::PackedProxy> = planes.iter().map(M::pack_proxy).collect();
            if extra.is_empty() {
                flood_nodes::<M, false>(&mut nodes, extra, &proxies, &seeds, &mut queue, false);
                let got: Vec<u32> = nodes.iter().map(|node| node.label).collect();
                assert_eq!(got, want, "round {round}, unfiltered");
            } else {
                flood_nodes::<M, true>(&mut nodes, extra, &proxies, &seeds, &mut queue, false);
                for (f, node) in nodes.iter().enumerate() {
                    let l = node.label;
                    assert_eq!(l == UNASSIGNED, want[f] == UNASSIGNED, "face {f}");
                    let own = init[f] == l
                        || seeds.contains(&(f as u32, l))
                        || neighbors[f]
                            .iter()
                            .filter(|&&g| g != NO_FACE)
                            .chain(extra.of(f))
                            .any(|&g| nodes[g as usize].label == l);
                    assert!(own, "face {f}: label {l} of no neighbour");
                }
            }
        }
    }

    /// Normals and proxies from a few axis directions make exact ties between regions common
    /// (e.g. +z against the proxies +x and +y): the order among equal errors is decided by the
    /// face id and edge slot, and must be that of the plain flood.
    #[test]
    fn matches_the_plain_flood_with_many_ties() {
        let dirs = [
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.6, 0.8, 0.0],
        ];
        for (mesh, salt) in [
            (crate::shapes::grid(24), 1u64),
            (crate::shapes::icosphere(3), 2),
            (crate::shapes::cube(6), 3),
        ] {
            let topo = Topology::new(&mesh);
            let n = mesh.num_faces();
            let none = Neighbours::none();
            let mut data = FaceData {
                area: (0..n).map(|f| [1.0, 0.5, 2.0][f % 3]).collect(),
                normal: (0..n).map(|f| dirs[(f * 7 + f / 5) % 4]).collect(),
                centroid: (0..n).map(|f| [(f % 5) as f64, 0.0, 0.0]).collect(),
                positions: vec![[0.0; 3]],
                triangles: vec![[0, 0, 0]; n],
                ..FaceData::default()
            };
            let planes: Vec<Plane> = (0..9)
                .map(|i| Plane {
                    point: [0.0, 0.0, (i % 2) as f64],
                    normal: dirs[i % 4],
                })
                .collect();
            check::<L21>(&data, &topo.neighbors, &none, &planes, salt);
            check::<L2>(&data, &topo.neighbors, &none, &planes, salt + 10);
            // the real data of the shape, fewer ties
            data.normal = (0..n)
                .map(|f| {
                    let [a, b, c] = mesh.corners(f);
                    crate::geometry::normalize(crate::geometry::triangle_area_vector(a, b, c))
                        .unwrap_or([0.0, 0.0, 1.0])
                })
                .collect();
            check::<L21>(&data, &topo.neighbors, &none, &planes, salt + 20);
            // extra neighbours: links between faces far apart, and duplicates of nothing
            let pairs = (0..n as u32)
                .filter(|f| f % 5 == 0)
                .map(|f| (f, (f * 7 + 3) % n as u32));
            let extra = Neighbours::from_pairs(n, pairs)
                .unwrap()
                .without_edges_of(&topo.neighbors);
            check::<L21>(&data, &topo.neighbors, &extra, &planes, salt + 30);
            check::<L2>(&data, &topo.neighbors, &extra, &planes, salt + 40);
            // a graph of extra neighbours only, as a point cloud's
            let lone = vec![[NO_FACE; 3]; n];
            let knn = Neighbours::from_pairs(
                n,
                (0..n as u32).flat_map(|f| [(f, (f + 1) % n as u32), (f, (f * 13 + 5) % n as u32)]),
            )
            .unwrap();
            check::<L21>(&data, &lone, &knn, &planes, salt + 50);
        }
    }
}
