//! Face adjacency and connected components — the graph that region growing floods.
//!
//! Two faces are adjacent when they share an edge that exactly two faces use. Boundary edges
//! (one face), non-manifold edges (three or more faces) and degenerate edges (both endpoints the
//! same vertex) are barriers: no region grows across them. Components are the connected parts
//! of that graph, so every component needs at least one proxy.
//!
//! Construction sorts the `3F` half-edges by their undirected key (bucketed by lower vertex,
//! then sorted within each vertex's few edges): O(F + V) time for bounded vertex degrees,
//! O(F + V) memory, no recursion.

use super::TriMesh;

/// Marker for "no neighbour" in [`Topology::neighbors`].
pub const NO_FACE: u32 = u32::MAX;

/// Face adjacency, components and edge counts of a [`TriMesh`].
#[derive(Debug, Clone)]
pub struct Topology {
    /// `#F` triples: `neighbors[f][i]` is the face across edge `i` of `f` (from corner `i` to
    /// corner `i + 1 mod 3`), or [`NO_FACE`] across a barrier edge.
    pub neighbors: Vec<[u32; 3]>,
    /// `#F` component ids in `0..num_components`, numbered by their lowest face.
    pub component: Vec<u32>,
    /// Number of connected components of the adjacency graph.
    pub num_components: usize,
    /// Number of undirected edges used by exactly one face.
    pub boundary_edges: usize,
    /// Number of undirected edges used by three or more faces.
    pub nonmanifold_edges: usize,
    /// Number of manifold edges whose two faces traverse it in the same direction.
    pub inconsistent_edges: usize,
    /// Number of distinct undirected, non-degenerate edges.
    pub num_edges: usize,
}

/// Undirected key of the edge `(a, b)`.
#[inline]
fn edge_key(a: u32, b: u32) -> u64 {
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    (u64::from(lo) << 32) | u64::from(hi)
}

impl Topology {
    /// Builds the adjacency of `mesh`. O(F log F).
    pub fn new(mesh: &TriMesh) -> Self {
        let tris = mesh.triangles();
        let nf = tris.len();
        // collect half-edges (key, face * 3 + slot), skipping degenerate ones
        let mut half: Vec<(u64, u32)> = Vec::with_capacity(3 * nf);
        for (f, t) in tris.iter().enumerate() {
            for i in 0..3 {
                let (a, b) = (t[i], t[(i + 1) % 3]);
                if a != b {
                    half.push((edge_key(a, b), (f * 3 + i) as u32));
                }
            }
        }
        // bucketed by the edge's lower vertex
        let half = crate::sort::bucket_sort(&half, mesh.num_vertices(), |&(key, _)| {
            (key >> 32) as usize
        });

        let mut neighbors = vec![[NO_FACE; 3]; nf];
        let (mut boundary_edges, mut nonmanifold_edges, mut inconsistent_edges) = (0, 0, 0);
        let mut num_edges = 0;
        let mut start = 0;
        while start < half.len() {
            let key = half[start].0;
            let mut end = start + 1;
            while end < half.len() && half[end].0 == key {
                end += 1;
            }
            num_edges += 1;
            match end - start {
                1 => boundary_edges += 1,
                2 => {
                    let (h0, h1) = (half[start].1 as usize, half[start + 1].1 as usize);
                    let (f0, s0, f1, s1) = (h0 / 3, h0 % 3, h1 / 3, h1 % 3);
                    if f0 == f1 {
                        // a face folded onto itself: treat as a barrier
                        nonmanifold_edges += 1;
                    } else {
                        neighbors[f0][s0] = f1 as u32;
                        neighbors[f1][s1] = f0 as u32;
                        if tris[f0][s0] == tris[f1][s1] {
                            inconsistent_edges += 1;
                        }
                    }
                }
                _ => nonmanifold_edges += 1,
            }
            start = end;
        }

        let (component, num_components) = components(&neighbors);
        Self {
            neighbors,
            component,
            num_components,
            boundary_edges,
            nonmanifold_edges,
            inconsistent_edges,
            num_edges,
        }
    }

    /// Number of faces.
    pub fn num_faces(&self) -> usize {
        self.neighbors.len()
    }
}

/// Labels the connected components of a face graph given as neighbour triples, by an explicit
/// stack (no recursion). Components are numbered in order of their lowest face.
pub fn components(neighbors: &[[u32; 3]]) -> (Vec<u32>, usize) {
    let nf = neighbors.len();
    let mut component = vec![u32::MAX; nf];
    let mut stack = Vec::new();
    let mut count = 0u32;
    for f in 0..nf {
        if component[f] != u32::MAX {
            continue;
        }
        component[f] = count;
        stack.push(f as u32);
        while let Some(g) = stack.pop() {
            for &h in &neighbors[g as usize] {
                if h != NO_FACE && component[h as usize] == u32::MAX {
                    component[h as usize] = count;
                    stack.push(h);
                }
            }
        }
        count += 1;
    }
    (component, count as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tetrahedron_is_closed_and_consistent() {
        let p = vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let t = vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
        let topo = Topology::new(&TriMesh::new(p, t).unwrap());
        assert_eq!(topo.num_edges, 6);
        assert_eq!(topo.boundary_edges, 0);
        assert_eq!(topo.nonmanifold_edges, 0);
        assert_eq!(topo.inconsistent_edges, 0);
        assert_eq!(topo.num_components, 1);
        assert!(topo.neighbors.iter().flatten().all(|&n| n != NO_FACE));
    }

    #[test]
    fn three_faces_on_one_edge_are_a_barrier() {
        let p = vec![
            [0.0; 3],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let t = vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]];
        let topo = Topology::new(&TriMesh::new(p, t).unwrap());
        assert_eq!(topo.nonmanifold_edges, 1);
        assert_eq!(topo.num_components, 3);
    }
}
