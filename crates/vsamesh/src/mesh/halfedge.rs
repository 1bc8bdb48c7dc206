//! The one connectivity layer of a triangle mesh: typed ids, half-edges, opposite half-edges,
//! vertex stars and vertex fans.
//!
//! Half-edge `h = 3 f + i` runs from corner `i` to corner `i + 1 mod 3` of face `f`; corner
//! `3 f + i` is the use of vertex `triangles[f][i]` by face `f`, and shares its number with the
//! half-edge that leaves it. [`next`](HalfEdge::next) and [`prev`](HalfEdge::prev) stay in the
//! face.
//!
//! Everything here is built once per mesh and then read by every stage:
//! * [`Connectivity`] — the opposite of every half-edge across an edge that exactly two
//!   half-edges use, and the kind of every other edge (boundary, non-manifold). Built by a
//!   counting sort of the `3F` half-edges by their lower vertex, then a sort of each vertex's few
//!   entries: O(F + V) for bounded degrees, no recursion.
//!   [`TriMesh`](super::TriMesh) caches it ([`TriMesh::connectivity`](super::TriMesh::connectivity);
//!   the load-time repair hands over the one it built), so the face adjacency of the Lloyd engine
//!   ([`Topology`](super::topology::Topology) and `Approximator::new`) and the cut surface of
//!   the meshing read the same arrays; the flood's packed records are derived from it.
//! * [`cut_fans`] — every vertex cut into its *fans*, the groups of its corners joined across
//!   the edges a [`FanEdges`] policy accepts: all two-face edges for the load-time analysis and
//!   repair ([`FanEdges::Manifold`]), only consistently oriented ones for the meshing's cut
//!   surface ([`FanEdges::Oriented`]). A small union–find per vertex, in parallel over blocks of
//!   vertices, deterministic: fans are numbered by vertex, then by their lowest corner.
//!
//! Degenerate faces (a repeated vertex index) have no well-defined edges or corners: they take
//! no part in the connectivity (their half-edges are [`EdgeKind::Excluded`], their corners in no
//! fan), except in [`Connectivity::with_degenerate`], which keeps their non-degenerate edges
//! for the face adjacency of [`Topology`](super::topology::Topology).

use crate::union_find::UnionFind;
use rayon::prelude::*;

macro_rules! id {
    ($(#[$meta:meta])* $name:ident) => {
        $(#[$meta])*
        #[repr(transparent)]
        #[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
        pub struct $name(pub u32);

        impl $name {
            /// "No such element" (`u32::MAX`).
            pub const NONE: Self = Self(u32::MAX);

            /// The id as an array index.
            #[inline]
            pub fn index(self) -> usize {
                self.0 as usize
            }

            /// Whether this is an element, not [`Self::NONE`].
            #[inline]
            pub fn is_some(self) -> bool {
                self.0 != u32::MAX
            }
        }
    };
}

id!(
    /// A face (triangle) of a mesh, `0..#F`.
    FaceId
);
id!(
    /// A vertex of a mesh, `0..#V`.
    VertexId
);
id!(
    /// A half-edge `3 f + i` (from corner `i` to corner `i + 1 mod 3` of face `f`), `0..3 #F`;
    /// also the corner `i` of face `f`, the half-edge's origin.
    HalfEdge
);
id!(
    /// A vertex of a cut surface: one fan of an input vertex ([`cut_fans`]).
    CutVertex
);

impl HalfEdge {
    /// Half-edge `i` (`0..3`) of face `f`.
    #[inline]
    pub fn new(f: FaceId, i: usize) -> Self {
        Self(3 * f.0 + i as u32)
    }

    /// The face the half-edge belongs to.
    #[inline]
    pub fn face(self) -> FaceId {
        FaceId(self.0 / 3)
    }

    /// The corner (`0..3`) of its face the half-edge leaves.
    #[inline]
    pub fn corner(self) -> usize {
        (self.0 % 3) as usize
    }

    /// The next half-edge of the same face (from corner `i + 1` to `i + 2`).
    #[inline]
    pub fn next(self) -> Self {
        if self.0 % 3 == 2 {
            Self(self.0 - 2)
        } else {
            Self(self.0 + 1)
        }
    }

    /// The previous half-edge of the same face (arriving at corner `i`).
    #[inline]
    pub fn prev(self) -> Self {
        if self.0 % 3 == 0 {
            Self(self.0 + 2)
        } else {
            Self(self.0 - 1)
        }
    }

    /// The vertex the half-edge leaves, in `triangles`.
    #[inline]
    pub fn origin(self, triangles: &[[u32; 3]]) -> VertexId {
        VertexId(triangles[self.face().index()][self.corner()])
    }
}

/// Whether a triangle repeats a vertex index.
#[inline]
pub(crate) fn is_degenerate(t: [u32; 3]) -> bool {
    t[0] == t[1] || t[1] == t[2] || t[2] == t[0]
}

/// The half-edges of a set of faces grouped by undirected edge: each group is one edge, its
/// length the number of half-edges using it (1 boundary, 2 manifold, ≥ 3 non-manifold). The
/// counting sort that [`Connectivity`] and the edge sampling of [`crate::eval`] build on.
#[derive(Debug, Clone)]
pub(crate) struct HalfEdges {
    /// Where each vertex's entries start in `half` (`#V + 1` entries).
    start: Vec<u32>,
    /// `hi << 32 | h` for every half-edge, bucketed by the edge's lower vertex and sorted
    /// within the bucket: the order of `(edge key, h)`.
    half: Vec<u64>,
}

impl HalfEdges {
    /// The half-edges of the faces `keep` accepts, skipping degenerate edges (both ends the
    /// same vertex); every vertex id below `num_vertices`.
    pub(crate) fn with_faces(
        tris: &[[u32; 3]],
        num_vertices: usize,
        keep: impl Fn([u32; 3]) -> bool,
    ) -> Self {
        Self::from_half_edges(num_vertices, |emit| {
            for (face, &t) in tris.iter().enumerate() {
                if keep(t) {
                    for s in 0..3 {
                        let (a, b) = (t[s], t[(s + 1) % 3]);
                        if a != b {
                            emit(a, b, (3 * face + s) as u32);
                        }
                    }
                }
            }
        })
    }

    /// The half-edges `each` lists, as `emit(from, to, id)` calls (vertex ids below
    /// `num_vertices`, `from != to`; `each` must list the same half-edges each time it runs:
    /// it runs twice). A counting sort by lower vertex, then a sort of each vertex's few
    /// entries: O(H + V) for bounded degrees. Polygon meshes use it too (the output validator).
    pub(crate) fn from_half_edges(
        num_vertices: usize,
        each: impl Fn(&mut dyn FnMut(u32, u32, u32)),
    ) -> Self {
        let mut start = vec![0u32; num_vertices + 1];
        each(&mut |a, b, _| start[a.min(b) as usize + 1] += 1);
        for v in 0..num_vertices {
            start[v + 1] += start[v];
        }
        let mut half = vec![0u64; start[num_vertices] as usize];
        let mut next = start.clone();
        each(&mut |a, b, h| {
            let slot = &mut next[a.min(b) as usize];
            half[*slot as usize] = (u64::from(a.max(b)) << 32) | u64::from(h);
            *slot += 1;
        });
        for w in start.windows(2) {
            let bucket = &mut half[w[0] as usize..w[1] as usize];
            if bucket.len() > 1 {
                bucket.sort_unstable();
            }
        }
        Self { start, half }
    }

    /// The edges, each as the slice of its entries (sorted by half-edge; see [`half_edge`]).
    pub(crate) fn edges(&self) -> impl Iterator<Item = &[u64]> {
        self.start.windows(2).flat_map(|w| {
            self.half[w[0] as usize..w[1] as usize].chunk_by(|a, b| a >> 32 == b >> 32)
        })
    }
}

/// The half-edge `3 f + s` of an entry of [`HalfEdges::edges`].
#[inline]
pub(crate) fn half_edge(entry: u64) -> u32 {
    entry as u32
}

/// What lies across a half-edge ([`Connectivity::kind`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EdgeKind {
    /// Exactly two half-edges use the edge: [`Connectivity::opposite`] is the other one.
    Manifold,
    /// The half-edge is the only one on its edge.
    Boundary,
    /// Three or more half-edges use the edge (or two of the same face, in
    /// [`Connectivity::with_degenerate`]).
    NonManifold,
    /// The half-edge takes no part: it belongs to a degenerate face, or joins a vertex to itself.
    Excluded,
}

/// Sentinels of [`Connectivity::mate`] (half-edge ids stay below `3 · MAX_ELEMENTS`).
const BOUNDARY: u32 = u32::MAX;
const NONMANIFOLD: u32 = u32::MAX - 1;
const EXCLUDED: u32 = u32::MAX - 2;

/// Opposite half-edges and edge counts of a set of triangles (see the module documentation).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Connectivity {
    /// `3 #F`: the other half-edge of the edge, or one of the sentinels `BOUNDARY`,
    /// `NONMANIFOLD`, `EXCLUDED`.
    mate: Vec<u32>,
    /// `#F` bit masks: bit `i` of face `f` set when the opposite of half-edge `3 f + i` runs
    /// the same way (the two faces disagree on orientation).
    same_way: Vec<u8>,
    /// Number of distinct undirected edges.
    num_edges: usize,
    /// Number of edges used by one half-edge.
    boundary_edges: usize,
    /// Number of edges used by three or more half-edges (or two of one face).
    nonmanifold_edges: usize,
    /// Number of manifold edges whose two half-edges run the same way.
    inconsistent_edges: usize,
}

impl Connectivity {
    /// The connectivity of the non-degenerate faces of `tris` (every index below
    /// `num_vertices`). O(F + V) for bounded vertex degrees.
    pub fn new(tris: &[[u32; 3]], num_vertices: usize) -> Self {
        Self::build(tris, num_vertices, |t| !is_degenerate(t))
    }

    /// The connectivity of all faces of `tris`, degenerate ones included: their edges between
    /// distinct vertices count like any other (a face `[a, a, b]` uses edge `ab` twice, which
    /// makes it non-manifold). The face adjacency of [`Topology`](super::topology::Topology).
    pub fn with_degenerate(tris: &[[u32; 3]], num_vertices: usize) -> Self {
        Self::build(tris, num_vertices, |_| true)
    }

    fn build(tris: &[[u32; 3]], num_vertices: usize, keep: impl Fn([u32; 3]) -> bool) -> Self {
        let half = HalfEdges::with_faces(tris, num_vertices, keep);
        let mut mate = vec![EXCLUDED; 3 * tris.len()];
        let mut same_way = vec![0u8; tris.len()];
        let (mut num_edges, mut boundary_edges, mut nonmanifold_edges) = (0, 0, 0);
        let mut inconsistent_edges = 0;
        for edge in half.edges() {
            num_edges += 1;
            match *edge {
                [h] => {
                    boundary_edges += 1;
                    mate[half_edge(h) as usize] = BOUNDARY;
                }
                [h0, h1] if half_edge(h0) / 3 != half_edge(h1) / 3 => {
                    let (h0, h1) = (half_edge(h0), half_edge(h1));
                    mate[h0 as usize] = h1;
                    mate[h1 as usize] = h0;
                    if HalfEdge(h0).origin(tris) == HalfEdge(h1).origin(tris) {
                        inconsistent_edges += 1;
                        same_way[(h0 / 3) as usize] |= 1 << (h0 % 3);
                        same_way[(h1 / 3) as usize] |= 1 << (h1 % 3);
                    }
                }
                _ => {
                    nonmanifold_edges += 1;
                    for &h in edge {
                        mate[half_edge(h) as usize] = NONMANIFOLD;
                    }
                }
            }
        }
        Self {
            mate,
            same_way,
            num_edges,
            boundary_edges,
            nonmanifold_edges,
            inconsistent_edges,
        }
    }

    /// The connectivity once the faces with `flipped[f]` set are reversed by swapping their
    /// corners 1 and 2 (which reverses each edge and maps slot `i` to slot `2 - i`); `tris` are
    /// the faces after the flips. The pairing of half-edges is unchanged, so nothing is sorted
    /// again: O(F), parallel.
    pub(crate) fn flip_faces(&self, flipped: &[bool], tris: &[[u32; 3]]) -> Self {
        // an involution: slot i of a flipped face is slot 2 - i after the flip
        let map = |h: u32| {
            if flipped[(h / 3) as usize] {
                h - h % 3 + (2 - h % 3)
            } else {
                h
            }
        };
        let mate: Vec<u32> = (0..self.mate.len() as u32)
            .into_par_iter()
            .map(|g| {
                let m = self.mate[map(g) as usize];
                if m < EXCLUDED {
                    map(m)
                } else {
                    m
                }
            })
            .collect();
        let same_way: Vec<u8> = (0..tris.len())
            .into_par_iter()
            .map(|f| {
                (0..3).fold(0u8, |bits, i| {
                    let h = HalfEdge((3 * f + i) as u32);
                    let m = mate[h.index()];
                    let same = m < EXCLUDED && HalfEdge(m).origin(tris) == h.origin(tris);
                    bits | (u8::from(same) << i)
                })
            })
            .collect();
        let inconsistent_edges = same_way
            .par_iter()
            .map(|b| b.count_ones() as usize)
            .sum::<usize>()
            / 2;
        Self {
            mate,
            same_way,
            inconsistent_edges,
            ..*self
        }
    }

    /// Number of half-edges, `3 #F`.
    pub fn num_half_edges(&self) -> usize {
        self.mate.len()
    }

    /// The other half-edge of `h`'s edge when exactly two half-edges use it, else `None`.
    #[inline]
    pub fn opposite(&self, h: HalfEdge) -> Option<HalfEdge> {
        let m = self.mate[h.index()];
        (m < EXCLUDED).then_some(HalfEdge(m))
    }

    /// Whether `h` and its opposite run the same way (their faces disagree on orientation);
    /// `false` without an opposite.
    #[inline]
    pub fn same_way(&self, h: HalfEdge) -> bool {
        self.same_way[h.face().index()] >> h.corner() & 1 == 1
    }

    /// What lies across `h`.
    #[inline]
    pub fn kind(&self, h: HalfEdge) -> EdgeKind {
        match self.mate[h.index()] {
            BOUNDARY => EdgeKind::Boundary,
            NONMANIFOLD => EdgeKind::NonManifold,
            EXCLUDED => EdgeKind::Excluded,
            _ => EdgeKind::Manifold,
        }
    }

    /// The face across edge `i` of every face, or `none` where [`Connectivity::opposite`] is
    /// `None`: `#F` triples, the adjacency the flooding walks.
    pub fn face_neighbors(&self, none: u32) -> Vec<[u32; 3]> {
        self.mate
            .par_chunks(3)
            .map(|m| [0, 1, 2].map(|i| if m[i] < EXCLUDED { m[i] / 3 } else { none }))
            .collect()
    }

    /// Number of distinct undirected edges taking part.
    pub fn num_edges(&self) -> usize {
        self.num_edges
    }

    /// Number of edges used by exactly one half-edge.
    pub fn boundary_edges(&self) -> usize {
        self.boundary_edges
    }

    /// Number of edges used by three or more half-edges.
    pub fn nonmanifold_edges(&self) -> usize {
        self.nonmanifold_edges
    }

    /// Number of manifold edges whose two half-edges run the same way (their faces disagree
    /// on orientation).
    pub fn inconsistent_edges(&self) -> usize {
        self.inconsistent_edges
    }
}

/// Which edges join the corners of a vertex into one fan ([`cut_fans`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FanEdges {
    /// Every manifold edge (two half-edges, either direction): the load-time fans of
    /// [`MeshInfo`](super::stats::MeshInfo) and [`repair`](super::repair).
    Manifold,
    /// Manifold edges whose two half-edges run opposite ways only: the meshing's cut surface,
    /// on which every vertex is a disk or half-disk of consistently oriented faces.
    Oriented,
}

/// Every vertex cut into fans ([`cut_fans`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Fans {
    /// `3 #F`: the fan of each corner ([`CutVertex::NONE`] for corners of degenerate faces).
    pub fan: Vec<CutVertex>,
    /// Fan → the vertex it is a fan of (non-decreasing).
    pub source: Vec<VertexId>,
}

impl Fans {
    /// Number of fans (cut vertices).
    pub fn len(&self) -> usize {
        self.source.len()
    }

    /// Whether no vertex has a fan (every face is degenerate).
    pub fn is_empty(&self) -> bool {
        self.source.is_empty()
    }

    /// Number of vertices with two or more fans (`source` counts them in runs).
    pub fn split_vertices(&self) -> usize {
        self.source
            .chunk_by(|a, b| a == b)
            .filter(|r| r.len() > 1)
            .count()
    }
}

/// Cuts every vertex of `tris` (indices below `num_vertices`) into its fans: the corners of the
/// non-degenerate faces around it, joined across the edges `edges` accepts in `connectivity`
/// (built over the same `tris`). Fans are numbered by vertex, then by their lowest corner, so
/// on a mesh with one fan per vertex they are the used vertices in order.
///
/// Cost: a counting sort of the corners by vertex, then a union–find over each vertex's own
/// corners (in parallel over blocks of vertices): O(F · log d) for vertex degrees d.
pub fn cut_fans(
    tris: &[[u32; 3]],
    num_vertices: usize,
    connectivity: &Connectivity,
    edges: FanEdges,
) -> Fans {
    // vertex → its corners (of non-degenerate faces), ascending: a counting sort
    let mut off = vec![0u32; num_vertices + 1];
    for &t in tris {
        if !is_degenerate(t) {
            for v in t {
                off[v as usize + 1] += 1;
            }
        }
    }
    for v in 0..num_vertices {
        off[v + 1] += off[v];
    }
    let mut fill = off.clone();
    let mut star = vec![0u32; off[num_vertices] as usize];
    for (f, &t) in tris.iter().enumerate() {
        if !is_degenerate(t) {
            for (i, &v) in t.iter().enumerate() {
                star[fill[v as usize] as usize] = (3 * f + i) as u32;
                fill[v as usize] += 1;
            }
        }
    }
    drop(fill);

    // the corner, at the vertex `h` leaves (`leaves`) or arrives at, of the face across
    // half-edge `h`, if `edges` accepts the edge
    let across = |h: HalfEdge, leaves: bool| -> Option<u32> {
        let m = connectivity.opposite(h)?;
        let same_way = connectivity.same_way(h);
        if edges == FanEdges::Oriented && same_way {
            return None;
        }
        // m leaves the vertex when it runs the way h does and h leaves it, or the other way
        // and h arrives
        Some(if same_way == leaves { m.0 } else { m.next().0 })
    };

    // per block of vertices: each corner's rank among its vertex's fans (fans in order of their
    // lowest corner), and each vertex's number of fans
    const BLOCK: usize = 4096;
    let blocks: Vec<(Vec<u32>, Vec<u32>)> = (0..num_vertices.div_ceil(BLOCK))
        .into_par_iter()
        .map(|b| {
            let (v0, v1) = (b * BLOCK, ((b + 1) * BLOCK).min(num_vertices));
            let mut rank = Vec::with_capacity((off[v1] - off[v0]) as usize);
            let mut counts = Vec::with_capacity(v1 - v0);
            let mut sets = UnionFind::default();
            let mut id_of: Vec<u32> = Vec::new();
            for a in v0..v1 {
                let run = &star[off[a] as usize..off[a + 1] as usize];
                if !run.is_empty() && one_fan(run, connectivity, edges) {
                    // what the union–find below finds then: one set, rank 0 everywhere
                    rank.resize(rank.len() + run.len(), 0);
                    counts.push(1);
                    continue;
                }
                sets.reset(run.len());
                for (j, &c) in run.iter().enumerate() {
                    let c = HalfEdge(c);
                    // the edge leaving the vertex in c's face, and the one arriving
                    for (h, leaves) in [(c, true), (c.prev(), false)] {
                        if let Some(other) = across(h, leaves) {
                            if let Ok(k) = run.binary_search(&other) {
                                sets.union(j as u32, k as u32);
                            }
                        }
                    }
                }
                id_of.clear();
                id_of.resize(run.len(), u32::MAX);
                let mut count = 0;
                for j in 0..run.len() {
                    let r = sets.find(j as u32) as usize;
                    if id_of[r] == u32::MAX {
                        id_of[r] = count;
                        count += 1;
                    }
                    rank.push(id_of[r]);
                }
                counts.push(count);
            }
            (rank, counts)
        })
        .collect();

    let mut fan = vec![CutVertex::NONE; 3 * tris.len()];
    let mut source = Vec::with_capacity(num_vertices);
    let mut a = 0;
    for (rank, counts) in &blocks {
        let mut j = 0;
        for &count in counts {
            let base = source.len() as u32;
            source.extend(std::iter::repeat_n(VertexId(a as u32), count as usize));
            for &c in &star[off[a] as usize..off[a + 1] as usize] {
                fan[c as usize] = CutVertex(base + rank[j]);
                j += 1;
            }
            a += 1;
        }
    }
    Fans { fan, source }
}

/// Whether the corners `run` (ascending, not empty) of one vertex make a single fan, walked
/// from the lowest corner around the vertex one way and, if no cycle closes, the other way,
/// across the edges `edges` accepts (as in [`cut_fans`]). The fast path of the common vertex:
/// no union–find and no search for each step's corner. Every face has two edges at the vertex,
/// so each corner has at most two neighbours and the walk, leaving each face by the edge it
/// did not enter through, meets each corner of the fan once. Corners across that are not in
/// `run` are not joined, as in the union–find; a walk longer than `run` (impossible for a
/// well-formed connectivity) answers `false`, which leaves the vertex to the union–find.
#[inline]
fn one_fan(run: &[u32], connectivity: &Connectivity, edges: FanEdges) -> bool {
    let start = HalfEdge(run[0]);
    let mut seen = 1;
    for first in [true, false] {
        // `leaves`: leave the current face by its edge leaving the vertex (else arriving)
        let (mut c, mut leaves) = (start, first);
        loop {
            let h = if leaves { c } else { c.prev() };
            let Some(m) = connectivity.opposite(h) else {
                break;
            };
            let same_way = connectivity.same_way(h);
            if edges == FanEdges::Oriented && same_way {
                break;
            }
            // m leaves the vertex when it runs the way h does and h leaves it, or the other
            // way and h arrives
            let next = if same_way == leaves { m } else { m.next() };
            if !run.contains(&next.0) {
                break;
            }
            if next == start {
                // a closed fan: the walk came round
                return seen == run.len();
            }
            seen += 1;
            if seen > run.len() {
                return false;
            }
            // entered by m: by the edge leaving the vertex when m is the corner itself; leave
            // by the other edge
            leaves = next != m;
            c = next;
        }
    }
    seen == run.len()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::shapes;

    /// Opposites by an O(F²) scan: the half-edges on the same undirected edge.
    fn brute_force(tris: &[[u32; 3]], keep_degenerate: bool) -> Vec<(EdgeKind, Option<u32>)> {
        let nh = 3 * tris.len();
        let ends = |h: usize| (tris[h / 3][h % 3], tris[h / 3][(h % 3 + 1) % 3]);
        let takes_part = |h: usize| {
            let (a, b) = ends(h);
            a != b && (keep_degenerate || !is_degenerate(tris[h / 3]))
        };
        (0..nh)
            .map(|h| {
                if !takes_part(h) {
                    return (EdgeKind::Excluded, None);
                }
                let (a, b) = ends(h);
                let same: Vec<usize> = (0..nh)
                    .filter(|&g| {
                        let (c, d) = ends(g);
                        takes_part(g) && ((c, d) == (a, b) || (c, d) == (b, a))
                    })
                    .collect();
                match same.as_slice() {
                    [_] => (EdgeKind::Boundary, None),
                    &[g0, g1] if g0 / 3 != g1 / 3 => {
                        let g = if g0 == h { g1 } else { g0 };
                        (EdgeKind::Manifold, Some(g as u32))
                    }
                    _ => (EdgeKind::NonManifold, None),
                }
            })
            .collect()
    }

    fn check_against_brute_force(tris: &[[u32; 3]], nv: usize) {
        for keep in [false, true] {
            let c = if keep {
                Connectivity::with_degenerate(tris, nv)
            } else {
                Connectivity::new(tris, nv)
            };
            let want = brute_force(tris, keep);
            for (h, &(kind, opp)) in want.iter().enumerate() {
                let h = HalfEdge(h as u32);
                assert_eq!(c.kind(h), kind, "{h:?} of {tris:?}");
                assert_eq!(c.opposite(h).map(|o| o.0), opp, "{h:?} of {tris:?}");
            }
        }
    }

    /// Fans by brute force: corners of one vertex joined transitively across accepted edges,
    /// labelled by the lowest corner of their class.
    fn brute_fans(tris: &[[u32; 3]], edges: FanEdges) -> Vec<Option<u32>> {
        let nh = 3 * tris.len();
        let ok = |c: usize| !is_degenerate(tris[c / 3]);
        let v = |c: usize| tris[c / 3][c % 3];
        let w = |c: usize| tris[c / 3][(c % 3 + 1) % 3];
        let mut label: Vec<Option<u32>> = (0..nh).map(|c| ok(c).then_some(c as u32)).collect();
        let pairs = brute_force(tris, false);
        loop {
            let mut changed = false;
            for (h, &pair) in pairs.iter().enumerate() {
                let (EdgeKind::Manifold, Some(g)) = pair else {
                    continue;
                };
                let g = g as usize;
                let same_way = v(h) == v(g);
                if edges == FanEdges::Oriented && same_way {
                    continue;
                }
                // corners at both ends of the edge, in both faces
                let at = |f: usize, x: u32| (0..3).map(|i| 3 * f + i).find(|&c| v(c) == x);
                for x in [v(h), w(h)] {
                    let (a, b) = (at(h / 3, x).unwrap(), at(g / 3, x).unwrap());
                    let l = label[a].min(label[b]);
                    if label[a] != l || label[b] != l {
                        label[a] = l;
                        label[b] = l;
                        changed = true;
                    }
                }
            }
            if !changed {
                return label;
            }
        }
    }

    fn check_fans(tris: &[[u32; 3]], nv: usize) {
        let c = Connectivity::new(tris, nv);
        for edges in [FanEdges::Manifold, FanEdges::Oriented] {
            let fans = cut_fans(tris, nv, &c, edges);
            let want = brute_fans(tris, edges);
            let nh = 3 * tris.len();
            for x in 0..nh {
                assert_eq!(fans.fan[x].is_some(), want[x].is_some(), "{x} {tris:?}");
                if fans.fan[x].is_some() {
                    assert_eq!(fans.source[fans.fan[x].index()].0, tris[x / 3][x % 3]);
                }
                for y in 0..nh {
                    if want[x].is_some() && want[y].is_some() {
                        assert_eq!(
                            fans.fan[x] == fans.fan[y],
                            want[x] == want[y],
                            "{x} {y} {edges:?} {tris:?}"
                        );
                    }
                }
            }
            // numbered by vertex, then lowest corner
            let mut firsts: Vec<(u32, u32)> = Vec::new();
            for x in 0..nh {
                if let Some(l) = want[x] {
                    if l == x as u32 {
                        firsts.push((tris[x / 3][x % 3], l));
                    }
                }
            }
            firsts.sort_unstable();
            for (i, &(_, l)) in firsts.iter().enumerate() {
                assert_eq!(fans.fan[l as usize], CutVertex(i as u32));
            }
            assert_eq!(fans.len(), firsts.len());
        }
    }

    #[test]
    fn next_prev_face_corner() {
        let h = HalfEdge::new(FaceId(4), 2);
        assert_eq!(h, HalfEdge(14));
        assert_eq!((h.face(), h.corner()), (FaceId(4), 2));
        assert_eq!(h.next(), HalfEdge(12));
        assert_eq!(h.prev(), HalfEdge(13));
        for x in 0..30 {
            let h = HalfEdge(x);
            assert_eq!(h.next().prev(), h);
            assert_eq!(h.next().next().next(), h);
            assert_eq!(h.next().face(), h.face());
        }
    }

    #[test]
    fn opposites_match_a_quadratic_scan() {
        let cases: Vec<(Vec<[u32; 3]>, usize)> = vec![
            // a closed tetrahedron
            (vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]], 4),
            // a boundary: one triangle, a quad of two
            (vec![[0, 1, 2]], 3),
            (vec![[0, 1, 2], [0, 2, 3]], 4),
            // a non-manifold edge with three faces
            (vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]], 5),
            // a flipped face: edge 0-2 run the same way twice
            (vec![[0, 1, 2], [0, 2, 3]], 4),
            (vec![[0, 1, 2], [0, 3, 2]], 4),
            // degenerate faces, one of them sharing an edge with a good face
            (vec![[0, 1, 2], [1, 1, 0], [2, 2, 2], [0, 2, 3]], 4),
            // a bow-tie vertex
            (vec![[0, 1, 2], [0, 3, 4]], 5),
            // the walk of `one_fan`: two closed fans at vertex 0 (two tetrahedra touching)
            (
                vec![
                    [0, 2, 1],
                    [0, 1, 3],
                    [1, 2, 3],
                    [0, 3, 2],
                    [0, 5, 4],
                    [0, 4, 6],
                    [4, 5, 6],
                    [0, 6, 5],
                ],
                7,
            ),
            // an open fan with its middle face flipped (edges run the same way)
            (vec![[0, 1, 2], [0, 3, 2], [0, 3, 4]], 5),
            // a closed fan (a cone), as given and with one face flipped
            (vec![[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1]], 5),
            (vec![[0, 1, 2], [0, 3, 2], [0, 3, 4], [0, 4, 1]], 5),
            // two faces on the same three vertices, both edges at each vertex shared
            (vec![[0, 1, 2], [0, 2, 1]], 3),
            // a fan whose lowest corner is in its middle, and a bow-tie of two open fans
            (vec![[3, 0, 1], [0, 2, 1], [4, 0, 3]], 5),
            (vec![[0, 1, 2], [0, 2, 3], [0, 4, 5], [0, 5, 6]], 7),
        ];
        for (tris, nv) in &cases {
            check_against_brute_force(tris, *nv);
            check_fans(tris, *nv);
        }
        let m = shapes::torus(2.0, 0.5, 7, 5);
        check_against_brute_force(m.triangles(), m.num_vertices());
        check_fans(m.triangles(), m.num_vertices());
        // every third face flipped: walks that turn at each inconsistent edge
        let mut flipped = m.triangles().to_vec();
        for t in flipped.iter_mut().step_by(3) {
            t.swap(1, 2);
        }
        check_fans(&flipped, m.num_vertices());
    }

    #[test]
    fn closed_shape_has_one_fan_per_vertex() {
        let m = shapes::icosphere(1);
        let c = m.connectivity();
        assert_eq!((c.boundary_edges(), c.nonmanifold_edges()), (0, 0));
        assert_eq!(c.inconsistent_edges(), 0);
        assert_eq!(c.num_edges(), 3 * m.num_faces() / 2);
        for edges in [FanEdges::Manifold, FanEdges::Oriented] {
            let fans = cut_fans(m.triangles(), m.num_vertices(), c, edges);
            assert_eq!(fans.len(), m.num_vertices());
            assert_eq!(fans.split_vertices(), 0);
        }
    }

    #[test]
    fn bow_tie_vertex_has_two_fans() {
        let tris = [[0, 1, 2], [0, 3, 4]];
        let c = Connectivity::new(&tris, 5);
        let fans = cut_fans(&tris, 5, &c, FanEdges::Manifold);
        assert_eq!(fans.len(), 6);
        assert_eq!(fans.split_vertices(), 1);
        assert_ne!(fans.fan[0], fans.fan[3]);
    }

    #[test]
    fn non_manifold_edge_with_three_faces_is_cut_at_both_ends() {
        let tris = [[0, 1, 2], [1, 0, 3], [0, 1, 4]];
        let c = Connectivity::new(&tris, 5);
        assert_eq!((c.nonmanifold_edges(), c.boundary_edges()), (1, 6));
        assert!((0..9).all(|h| c.kind(HalfEdge(h)) != EdgeKind::Manifold));
        let fans = cut_fans(&tris, 5, &c, FanEdges::Manifold);
        // vertices 0 and 1 have three fans each
        assert_eq!(fans.len(), 3 + 3 + 3);
        assert_eq!(fans.split_vertices(), 2);
    }

    #[test]
    fn flipped_face_splits_only_oriented_fans() {
        // consistent: edge 0-2 runs 2 → 0 in one face and 0 → 2 in the other
        let tris = [[0, 1, 2], [0, 2, 3]];
        assert_eq!(Connectivity::new(&tris, 4).inconsistent_edges(), 0);
        // the second face flipped: both run 2 → 0
        let flipped = [[0, 1, 2], [0, 3, 2]];
        let c = Connectivity::new(&flipped, 4);
        assert_eq!(c.inconsistent_edges(), 1);
        assert_eq!(cut_fans(&flipped, 4, &c, FanEdges::Manifold).len(), 4);
        let oriented = cut_fans(&flipped, 4, &c, FanEdges::Oriented);
        assert_eq!(oriented.len(), 6);
        assert_eq!(oriented.split_vertices(), 2);
    }

    #[test]
    fn degenerate_face_takes_no_part() {
        let tris = [[0, 1, 2], [1, 1, 0], [0, 2, 3]];
        let c = Connectivity::new(&tris, 4);
        assert!((3..6).all(|h| c.kind(HalfEdge(h)) == EdgeKind::Excluded));
        assert_eq!(c.opposite(HalfEdge(2)), Some(HalfEdge(6)));
        let fans = cut_fans(&tris, 4, &c, FanEdges::Manifold);
        assert!(fans.fan[3..6].iter().all(|f| !f.is_some()));
        assert_eq!(fans.len(), 4);
        // kept for the face adjacency, the degenerate face makes edge 0-1 non-manifold
        let all = Connectivity::with_degenerate(&tris, 4);
        assert_eq!(all.kind(HalfEdge(0)), EdgeKind::NonManifold);
        assert_eq!(all.kind(HalfEdge(3)), EdgeKind::Excluded);
    }

    #[test]
    fn boundary_edges_have_no_opposite() {
        let tris = [[0, 1, 2], [0, 2, 3]];
        let c = Connectivity::new(&tris, 4);
        assert_eq!((c.num_edges(), c.boundary_edges()), (5, 4));
        assert_eq!(c.kind(HalfEdge(0)), EdgeKind::Boundary);
        assert_eq!(c.opposite(HalfEdge(0)), None);
        assert_eq!(
            c.face_neighbors(u32::MAX),
            vec![[u32::MAX, u32::MAX, 1], [0, u32::MAX, u32::MAX]]
        );
    }
}
