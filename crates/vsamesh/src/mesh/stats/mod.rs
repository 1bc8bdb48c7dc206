//! Mesh statistics for `vsamesh info`: counts, extent, topology and defects of a [`TriMesh`].
//!
//! [`MeshInfo::compute`] reports the mesh *as given* (no welding): the defects it counts are
//! the ones [`repair`](crate::mesh::repair) would fix on an unwelded mesh.
//!
//! Definitions (all on vertex indices, never on distances, except the zero-area test):
//! * A face is *degenerate* when it repeats a vertex index. Degenerate faces are left out of
//!   every edge, fan, orientation, Euler and genus figure (they have no well-defined edges); the
//!   one exception is [`MeshInfo::components`], which is [`Topology`]'s count, where each
//!   degenerate face is a component of its own.
//! * An *edge* is an unordered vertex pair used by a non-degenerate face; it is a boundary edge
//!   with one face, manifold with two, non-manifold with three or more.
//! * A *fan* of a vertex is a maximal set of its incident faces connected through manifold
//!   edges at that vertex. A vertex with two or more fans is non-manifold: bow-ties, the
//!   endpoints of every non-manifold edge, cones of sheets touching at a point.
//! * A *boundary loop* is a chain of boundary edges, linked at each vertex to the other
//!   boundary edge of the same fan; a chain cut short by a non-manifold edge counts as one.
//!
//! Cost: the mesh's connectivity ([`TriMesh::connectivity`]), sorts of the vertices and faces, a
//! union-find per vertex over its corners — O(F log F + V log V) time, O(F + V) memory, no
//! recursion.

pub(crate) mod analysis;

use super::halfedge::{cut_fans, is_degenerate, FanEdges};
use super::topology::Topology;
use super::TriMesh;
use crate::geometry::{self, Vec3};
use analysis::{position_key, Orientation};

/// A face with distinct indices counts as zero-area when its area is at most
/// `ZERO_AREA_EPS · d²`, `d` the bounding-box diagonal: a face whose extent is about `1e-6 d`
/// or less, below the resolution of coordinates read from `f32` files. This includes every
/// exactly-zero and every collinear face (their computed area is rounding noise, ~`1e-16 ℓ²`
/// for an edge `ℓ ≤ d`), and agrees with the figures of the shared test meshes' manifest.
pub const ZERO_AREA_EPS: f64 = 1e-12;

/// What `vsamesh info` reports about a mesh. Plain data: the CLI serialises it.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[non_exhaustive]
pub struct MeshInfo {
    /// Number of vertices `#V`, referenced or not.
    pub vertices: usize,
    /// Number of faces `#F`, degenerate ones included.
    pub faces: usize,
    /// Vertices used by at least one face.
    pub referenced_vertices: usize,
    /// Vertices used by no face (`vertices − referenced_vertices`).
    pub unreferenced_vertices: usize,
    /// Lower corner of the axis-aligned bounding box of the referenced vertices.
    pub bbox_min: Vec3,
    /// Upper corner of the bounding box.
    pub bbox_max: Vec3,
    /// Length of the bounding-box diagonal (model units).
    pub diagonal: f64,
    /// Total surface area (model units squared).
    pub area: f64,
    /// Number of distinct edges of the non-degenerate faces.
    pub edges: usize,
    /// Connected components of the face graph across manifold edges, exactly as
    /// [`Topology::num_components`] (the minimum number of proxies a partition needs).
    pub components: usize,
    /// Edges used by exactly one face.
    pub boundary_edges: usize,
    /// Closed chains of boundary edges (holes and open borders).
    pub boundary_loops: usize,
    /// Edges used by three or more faces.
    pub nonmanifold_edges: usize,
    /// Vertices whose incident faces form two or more fans.
    pub nonmanifold_vertices: usize,
    /// Vertices whose position exactly equals that of a lower-numbered vertex (the number that
    /// welding would remove; `-0.0 == 0.0`). Counts unreferenced vertices too.
    pub duplicate_vertices: usize,
    /// Non-degenerate faces with the same vertex set as an earlier face, in any order or
    /// orientation (the number of extra copies).
    pub duplicate_faces: usize,
    /// Faces that repeat a vertex index.
    pub degenerate_faces: usize,
    /// Faces with distinct indices but (numerically) zero area — see [`ZERO_AREA_EPS`].
    pub zero_area_faces: usize,
    /// Manifold edges whose two faces traverse them in the same direction.
    pub inconsistent_edges: usize,
    /// `inconsistent_edges == 0`: every pair of adjacent faces agrees on orientation.
    pub consistently_oriented: bool,
    /// Components that no choice of face orientations can make consistent (Möbius bands).
    pub non_orientable_components: usize,
    /// No boundary edges (non-manifold edges do not count as boundary).
    pub closed: bool,
    /// Euler characteristic `V − E + F` of the non-degenerate faces and the vertices they use.
    pub euler: i64,
    /// Total genus `Σ gᵢ = C − χ / 2` over the `C` components of non-degenerate faces, when
    /// that is well defined: closed, no non-manifold edges or vertices, every component
    /// orientable. `None` otherwise.
    pub genus: Option<u64>,
}

impl MeshInfo {
    /// Computes every figure of `mesh`. O(F log F + V log V), no recursion, no panic.
    pub fn compute(mesh: &TriMesh) -> Self {
        let tris = mesh.triangles();
        let positions = mesh.positions();
        let (nv, nf) = (mesh.num_vertices(), mesh.num_faces());

        // vertex usage
        let mut used = vec![false; nv];
        let mut used_nondegenerate = vec![false; nv];
        let mut degenerate_faces = 0;
        for &t in tris {
            let degenerate = is_degenerate(t);
            degenerate_faces += usize::from(degenerate);
            for v in t {
                used[v as usize] = true;
                used_nondegenerate[v as usize] |= !degenerate;
            }
        }
        let referenced_vertices = used.iter().filter(|&&u| u).count();

        // exact duplicates: positions, then faces by sorted index triple
        let mut keys: Vec<([u64; 3], u32)> = positions
            .iter()
            .enumerate()
            .map(|(v, &p)| (position_key(p), v as u32))
            .collect();
        keys.sort_unstable();
        let duplicate_vertices = keys.chunk_by(|a, b| a.0 == b.0).map(|r| r.len() - 1).sum();
        let mut face_keys: Vec<[u32; 3]> = tris
            .iter()
            .filter(|&&t| !is_degenerate(t))
            .map(|&t| {
                let mut k = t;
                k.sort_unstable();
                k
            })
            .collect();
        face_keys.sort_unstable();
        let duplicate_faces = face_keys.chunk_by(|a, b| a == b).map(|r| r.len() - 1).sum();

        let (bbox_min, bbox_max) = mesh.bounding_box();
        let diagonal = geometry::distance(bbox_min, bbox_max);
        let zero_area_faces = (0..nf)
            .filter(|&f| !is_degenerate(tris[f]) && is_zero_area(mesh.corners(f), diagonal))
            .count();

        // edges, fans, orientation
        let connectivity = mesh.connectivity();
        let edges = connectivity.num_edges();
        let boundary_edges = connectivity.boundary_edges();
        let nonmanifold_edges = connectivity.nonmanifold_edges();
        let inconsistent_edges = connectivity.inconsistent_edges();
        let fans = cut_fans(tris, nv, connectivity, FanEdges::Manifold);
        let nonmanifold_vertices = fans.split_vertices();
        let boundary_loops = analysis::boundary_loops(connectivity, &fans);
        let orientation = Orientation::new(tris, connectivity);
        let non_orientable_components = orientation.orientable.iter().filter(|&&o| !o).count();

        let vertices_used = used_nondegenerate.iter().filter(|&&u| u).count();
        let euler = vertices_used as i64 - edges as i64 + (nf - degenerate_faces) as i64;
        let closed = boundary_edges == 0;
        let genus = {
            // χ = Σ (2 − 2 gᵢ) over closed orientable components
            let twice = 2 * orientation.num_components() as i64 - euler;
            let manifold = nonmanifold_edges == 0 && nonmanifold_vertices == 0;
            (closed && manifold && non_orientable_components == 0 && twice >= 0 && twice % 2 == 0)
                .then_some((twice / 2) as u64)
        };

        Self {
            vertices: nv,
            faces: nf,
            referenced_vertices,
            unreferenced_vertices: nv - referenced_vertices,
            bbox_min,
            bbox_max,
            diagonal,
            area: mesh.area(),
            edges,
            components: Topology::new(mesh).num_components,
            boundary_edges,
            boundary_loops,
            nonmanifold_edges,
            nonmanifold_vertices,
            duplicate_vertices,
            duplicate_faces,
            degenerate_faces,
            zero_area_faces,
            inconsistent_edges,
            consistently_oriented: inconsistent_edges == 0,
            non_orientable_components,
            closed,
            euler,
            genus,
        }
    }

    /// No non-manifold edges or vertices.
    pub fn is_manifold(&self) -> bool {
        self.nonmanifold_edges == 0 && self.nonmanifold_vertices == 0
    }
}

/// The zero-area test of [`ZERO_AREA_EPS`] for a triangle's three corners in a mesh whose
/// bounding-box diagonal is `diagonal`.
pub fn is_zero_area([a, b, c]: [Vec3; 3], diagonal: f64) -> bool {
    geometry::norm(geometry::triangle_area_vector(a, b, c)) <= ZERO_AREA_EPS * diagonal * diagonal
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::shapes;

    #[test]
    fn single_triangle() {
        let m = TriMesh::new(
            vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [5.0; 3]],
            vec![[0, 1, 2]],
        )
        .unwrap();
        let i = MeshInfo::compute(&m);
        assert_eq!(
            (i.vertices, i.referenced_vertices, i.unreferenced_vertices),
            (4, 3, 1)
        );
        assert_eq!((i.edges, i.boundary_edges, i.boundary_loops), (3, 3, 1));
        assert_eq!((i.components, i.euler, i.genus), (1, 1, None));
        assert!(!i.closed && i.consistently_oriented && i.is_manifold());
        assert_eq!(i.bbox_max, [1.0, 1.0, 0.0]);
        assert!((i.area - 0.5).abs() < 1e-15);
    }

    #[test]
    fn closed_shapes_have_known_genus() {
        let cases = [
            (shapes::cube(3), 0, 1),
            (shapes::icosphere(2), 0, 1),
            (shapes::torus(2.0, 0.5, 12, 8), 1, 1),
            (
                shapes::concat(&[
                    shapes::torus(2.0, 0.5, 12, 8),
                    shapes::translated(&shapes::torus(2.0, 0.5, 9, 6), [10.0, 0.0, 0.0]),
                    shapes::translated(&shapes::cube(1), [0.0, 10.0, 0.0]),
                ]),
                2,
                3,
            ),
        ];
        for (m, genus, components) in cases {
            let i = MeshInfo::compute(&m);
            assert_eq!(i.genus, Some(genus));
            assert_eq!(i.components, components);
            assert_eq!(i.euler, 2 * components as i64 - 2 * genus as i64);
            assert!(i.closed && i.is_manifold() && i.consistently_oriented);
            assert_eq!((i.boundary_edges, i.boundary_loops), (0, 0));
        }
    }

    #[test]
    fn zero_area_threshold() {
        assert!(is_zero_area(
            [[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
            2.0
        ));
        assert!(is_zero_area([[1.0; 3], [1.0; 3], [1.0; 3]], 0.0));
        // collinear up to rounding, at any scale
        let (a, b) = ([0.1, 0.2, 0.3], [0.7, 0.5, 0.9]);
        let mid = [0.4, 0.35, 0.6];
        assert!(is_zero_area([a, b, mid], 1.0));
        assert!(is_zero_area(
            [[0.0; 3], [1.0, 0.0, 0.0], [0.5, 1e-13, 0.0]],
            1.0
        ));
        assert!(!is_zero_area(
            [[0.0; 3], [1.0, 0.0, 0.0], [0.5, 1e-9, 0.0]],
            1.0
        ));
        // a well-shaped face 1e-7 the size of the model is negligible
        let s = 1e-7;
        assert!(is_zero_area([[0.0; 3], [s, 0.0, 0.0], [0.0, s, 0.0]], 1.0));
        assert!(!is_zero_area(
            [[0.0; 3], [1e-5, 0.0, 0.0], [0.0, 1e-5, 0.0]],
            1.0
        ));
    }
}
