//! Face adjacency and connected components — the graph that region growing floods.
//!
//! Two faces are adjacent when they share an edge that exactly two faces use. Boundary edges
//! (one face), non-manifold edges (three or more faces) and degenerate edges (both endpoints the
//! same vertex) are barriers: no region grows across them. Components are the connected parts
//! of that graph, so every component needs at least one proxy.
//!
//! The adjacency is read off the mesh's [`Connectivity`] (built once, see
//! [`halfedge`](super::halfedge)): O(F + V) time and memory for bounded vertex degrees, no
//! recursion.

use super::halfedge::{is_degenerate, Connectivity};
use super::TriMesh;

pub use crate::graph::NO_FACE;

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
    /// Builds the adjacency of `mesh`: from its cached [`TriMesh::connectivity`], or, when it
    /// has degenerate faces (whose edges between distinct vertices are barriers here too), from
    /// [`Connectivity::with_degenerate`]. O(F + V).
    pub fn new(mesh: &TriMesh) -> Self {
        if mesh.triangles().iter().any(|&t| is_degenerate(t)) {
            let all = Connectivity::with_degenerate(mesh.triangles(), mesh.num_vertices());
            Self::from_connectivity(&all)
        } else {
            Self::from_connectivity(mesh.connectivity())
        }
    }

    /// The adjacency across the manifold edges of `connectivity`.
    fn from_connectivity(connectivity: &Connectivity) -> Self {
        let neighbors = connectivity.face_neighbors(NO_FACE);
        let (component, num_components) = components(&neighbors);
        Self {
            neighbors,
            component,
            num_components,
            boundary_edges: connectivity.boundary_edges(),
            nonmanifold_edges: connectivity.nonmanifold_edges(),
            inconsistent_edges: connectivity.inconsistent_edges(),
            num_edges: connectivity.num_edges(),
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
