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

use super::stats::analysis::{half_edge, HalfEdges};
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

impl Topology {
    /// Builds the adjacency of `mesh`. O(F log F).
    pub fn new(mesh: &TriMesh) -> Self {
        Self::from_triangles(mesh.triangles(), mesh.num_vertices())
    }

    /// [`Topology::new`] of the faces `tris` over vertices `0..num_vertices`.
    pub(crate) fn from_triangles(tris: &[[u32; 3]], num_vertices: usize) -> Self {
        let nf = tris.len();
        // half-edges grouped by undirected edge, skipping degenerate ones
        let half = HalfEdges::with_faces(tris, num_vertices, |_| true);
        let mut neighbors = vec![[NO_FACE; 3]; nf];
        let (mut boundary_edges, mut nonmanifold_edges, mut inconsistent_edges) = (0, 0, 0);
        let mut num_edges = 0;
        for edge in half.edges() {
            num_edges += 1;
            match *edge {
                [_] => boundary_edges += 1,
                [h0, h1] => {
                    let (h0, h1) = (half_edge(h0) as usize, half_edge(h1) as usize);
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
    crate::graph::components(neighbors, &crate::graph::Neighbours::none())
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
