//! Combinatorial building blocks shared by [`MeshInfo`](super::MeshInfo) and
//! [`repair`](crate::mesh::repair): sorted half-edges, vertex fans, orientation parity.
//!
//! Everything here ignores *degenerate* faces (a repeated vertex index): they have no
//! well-defined edges or corners to reason about and are counted separately. All passes are
//! sorts or union-find over flat arrays — O(F log F) at most, no recursion.

use crate::geometry::Vec3;
use crate::union_find::UnionFind;

/// Whether a triangle repeats a vertex index.
#[inline]
pub(crate) fn is_degenerate(t: [u32; 3]) -> bool {
    t[0] == t[1] || t[1] == t[2] || t[2] == t[0]
}

/// Exact-equality key of a position; `+ 0.0` maps `-0.0` to `0.0` so that both weld.
#[inline]
pub(crate) fn position_key(p: Vec3) -> [u64; 3] {
    p.map(|c| (c + 0.0).to_bits())
}

/// The half-edges of the non-degenerate faces, grouped by undirected edge: each group is one
/// edge, its length the number of faces using it (1 boundary, 2 manifold, ≥ 3 non-manifold).
/// A half-edge `h = 3 f + s` goes from corner `s` to corner `s + 1 mod 3` of face `f`.
#[derive(Debug, Clone)]
pub(crate) struct HalfEdges {
    /// Where each vertex's entries start in `half` (`#V + 1` entries).
    start: Vec<u32>,
    /// `hi << 32 | h` for every half-edge, bucketed by the edge's lower vertex and sorted
    /// within the bucket: the order of `(edge key, h)`.
    half: Vec<u64>,
}

impl HalfEdges {
    /// The half-edges of the non-degenerate faces (vertex ids below `num_vertices`).
    pub(crate) fn new(tris: &[[u32; 3]], num_vertices: usize) -> Self {
        Self::with_faces(tris, num_vertices, |t| !is_degenerate(t))
    }

    /// The half-edges of the faces `keep` accepts, skipping degenerate edges (both ends the
    /// same vertex); every vertex id below `num_vertices`. A counting sort by lower vertex,
    /// then a sort of each vertex's few entries: O(F + V) for bounded degrees.
    pub(crate) fn with_faces(
        tris: &[[u32; 3]],
        num_vertices: usize,
        keep: impl Fn([u32; 3]) -> bool,
    ) -> Self {
        let each = |f: &mut dyn FnMut(u32, u32, u32)| {
            for (face, &t) in tris.iter().enumerate() {
                if keep(t) {
                    for s in 0..3 {
                        let (a, b) = (t[s], t[(s + 1) % 3]);
                        if a != b {
                            f(a.min(b), a.max(b), (3 * face + s) as u32);
                        }
                    }
                }
            }
        };
        let mut start = vec![0u32; num_vertices + 1];
        each(&mut |lo, _, _| start[lo as usize + 1] += 1);
        for v in 0..num_vertices {
            start[v + 1] += start[v];
        }
        let mut half = vec![0u64; start[num_vertices] as usize];
        let mut next = start.clone();
        each(&mut |lo, hi, h| {
            let slot = &mut next[lo as usize];
            half[*slot as usize] = (u64::from(hi) << 32) | u64::from(h);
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

/// `(face, slot)` of half-edge or corner `h`.
#[inline]
fn split(h: u32) -> (usize, usize) {
    ((h / 3) as usize, (h % 3) as usize)
}

/// Corner `3 f + (s + 1) mod 3`: the corner at the far end of half-edge `3 f + s`.
#[inline]
fn next_corner(h: u32) -> u32 {
    let (f, s) = split(h);
    (3 * f + (s + 1) % 3) as u32
}

/// Whether the two half-edges `h0`, `h1` of one manifold edge run in the same direction
/// (the faces disagree in orientation).
#[inline]
fn same_direction(tris: &[[u32; 3]], h0: u32, h1: u32) -> bool {
    let ((f0, s0), (f1, s1)) = (split(h0), split(h1));
    tris[f0][s0] == tris[f1][s1]
}

/// Vertex fans: corners `3 f + s` (the use of vertex `tris[f][s]` by face `f`) joined when the
/// two faces share a manifold edge at that vertex. Each class of corners is one fan — the
/// faces around a vertex reachable from each other without crossing a boundary or non-manifold
/// edge. A manifold vertex has exactly one fan.
#[derive(Debug, Clone)]
pub(crate) struct Fans {
    /// Union-find over the `3F` corners (corners of degenerate faces stay singletons).
    pub(crate) corners: UnionFind,
    /// `#V` fan counts (0 for a vertex no non-degenerate face uses).
    pub(crate) per_vertex: Vec<u32>,
}

impl Fans {
    pub(crate) fn new(tris: &[[u32; 3]], edges: &HalfEdges, num_vertices: usize) -> Self {
        let mut per_vertex = vec![0u32; num_vertices];
        for &t in tris {
            if !is_degenerate(t) {
                for v in t {
                    per_vertex[v as usize] += 1;
                }
            }
        }
        let mut corners = UnionFind::new(3 * tris.len());
        for edge in edges.edges() {
            let &[h0, h1] = edge else { continue };
            let (h0, h1) = (half_edge(h0), half_edge(h1));
            let (a0, b0) = (h0, next_corner(h0));
            let (a1, b1) = if same_direction(tris, h0, h1) {
                (h1, next_corner(h1))
            } else {
                (next_corner(h1), h1)
            };
            // every successful union merges two fans of one vertex
            for (c, d) in [(a0, a1), (b0, b1)] {
                if corners.union(c, d) {
                    let (f, s) = split(c);
                    per_vertex[tris[f][s] as usize] -= 1;
                }
            }
        }
        Self {
            corners,
            per_vertex,
        }
    }

    /// Number of boundary loops: boundary edges chained at each end to the other boundary edge
    /// of the same fan (so two loops touching at a bow-tie vertex stay two loops). A chain
    /// interrupted by a non-manifold edge counts as one loop.
    pub(crate) fn boundary_loops(&mut self, edges: &HalfEdges) -> usize {
        // (fan of one end, boundary edge id)
        let mut ends: Vec<(u32, u32)> = Vec::new();
        let mut count = 0u32;
        for edge in edges.edges() {
            let &[h] = edge else { continue };
            let h = half_edge(h);
            ends.push((self.corners.find(h), count));
            ends.push((self.corners.find(next_corner(h)), count));
            count += 1;
        }
        ends.sort_unstable();
        let mut loops = UnionFind::new(count as usize);
        let mut merged = 0;
        // a fan is a path of faces with at most two free ends, so at most two entries per fan
        for run in ends.chunk_by(|a, b| a.0 == b.0) {
            if let &[(_, e0), (_, e1)] = run {
                if loops.union(e0, e1) {
                    merged += 1;
                }
            }
        }
        count as usize - merged
    }
}

/// Face adjacency across manifold edges with the relative orientation of each pair.
#[derive(Debug, Clone)]
pub(crate) struct Adjacency {
    /// `#F` triples: the face across edge `s` of `f`, or `u32::MAX`.
    pub(crate) neighbors: Vec<[u32; 3]>,
    /// `#F` bit masks: bit `s` set when the neighbour across edge `s` runs it the same way.
    pub(crate) inconsistent: Vec<u8>,
    /// Number of manifold edges whose faces disagree in orientation.
    pub(crate) inconsistent_edges: usize,
}

impl Adjacency {
    pub(crate) fn new(tris: &[[u32; 3]], edges: &HalfEdges) -> Self {
        let mut neighbors = vec![[u32::MAX; 3]; tris.len()];
        let mut inconsistent = vec![0u8; tris.len()];
        let mut inconsistent_edges = 0;
        for edge in edges.edges() {
            let &[h0, h1] = edge else { continue };
            let (h0, h1) = (half_edge(h0), half_edge(h1));
            let ((f0, s0), (f1, s1)) = (split(h0), split(h1));
            neighbors[f0][s0] = f1 as u32;
            neighbors[f1][s1] = f0 as u32;
            if same_direction(tris, h0, h1) {
                inconsistent[f0] |= 1 << s0;
                inconsistent[f1] |= 1 << s1;
                inconsistent_edges += 1;
            }
        }
        Self {
            neighbors,
            inconsistent,
            inconsistent_edges,
        }
    }
}

/// Orientation parity of every non-degenerate face relative to the lowest face of its
/// component (breadth-first over manifold edges with an explicit queue).
#[derive(Debug, Clone)]
pub(crate) struct Orientation {
    /// `#F` component ids (numbered by lowest face; `u32::MAX` for degenerate faces).
    pub(crate) component: Vec<u32>,
    /// `#F` flags: the face must be flipped to agree with its component's first face.
    pub(crate) parity: Vec<bool>,
    /// Per component: `false` when some cycle of faces forces a face to be flipped and not
    /// flipped at once (a Möbius band); its parities are then meaningless.
    pub(crate) orientable: Vec<bool>,
}

impl Orientation {
    pub(crate) fn new(tris: &[[u32; 3]], adjacency: &Adjacency) -> Self {
        let nf = tris.len();
        let mut component = vec![u32::MAX; nf];
        let mut parity = vec![false; nf];
        let mut orientable = Vec::new();
        let mut queue = std::collections::VecDeque::new();
        for root in 0..nf {
            if component[root] != u32::MAX || is_degenerate(tris[root]) {
                continue;
            }
            let id = orientable.len() as u32;
            let mut ok = true;
            component[root] = id;
            queue.push_back(root);
            while let Some(f) = queue.pop_front() {
                for s in 0..3 {
                    let g = adjacency.neighbors[f][s];
                    if g == u32::MAX {
                        continue;
                    }
                    let g = g as usize;
                    let want = parity[f] ^ (adjacency.inconsistent[f] >> s & 1 == 1);
                    if component[g] == u32::MAX {
                        component[g] = id;
                        parity[g] = want;
                        queue.push_back(g);
                    } else if parity[g] != want {
                        ok = false;
                    }
                }
            }
            orientable.push(ok);
        }
        Self {
            component,
            parity,
            orientable,
        }
    }

    /// Number of components of non-degenerate faces.
    pub(crate) fn num_components(&self) -> usize {
        self.orientable.len()
    }
}
