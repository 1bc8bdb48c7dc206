//! A polygon mesh with optional per-face proxy ids: what the library writes out (triangle
//! partitions as well as the polygonal meshes of [`crate::meshing`]).

use crate::geometry::Vec3;

/// Polygons as flat `indices` + `offsets` (face `i` is `indices[offsets[i]..offsets[i+1]]`,
/// counter-clockwise), with an optional proxy id per face.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PolyMesh {
    /// `#V` vertex positions.
    pub positions: Vec<Vec3>,
    /// Concatenated vertex indices of all faces.
    pub indices: Vec<u32>,
    /// `#F + 1` offsets into `indices`, starting at 0.
    pub offsets: Vec<u32>,
    /// `#F` proxy ids, if the faces belong to proxies.
    pub face_proxy: Option<Vec<u32>>,
}

impl PolyMesh {
    /// A polygon mesh whose faces are the given triangles.
    pub fn from_triangles(
        positions: Vec<Vec3>,
        triangles: &[[u32; 3]],
        face_proxy: Option<Vec<u32>>,
    ) -> Self {
        Self {
            positions,
            indices: triangles.iter().flatten().copied().collect(),
            offsets: (0..=triangles.len()).map(|i| (3 * i) as u32).collect(),
            face_proxy,
        }
    }

    /// Number of faces.
    pub fn num_faces(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Vertex indices of face `i`.
    pub fn face(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Iterator over the faces' index slices.
    pub fn faces(&self) -> impl Iterator<Item = &[u32]> + '_ {
        (0..self.num_faces()).map(move |i| self.face(i))
    }

    /// Whether every face is a triangle.
    pub fn is_triangle_mesh(&self) -> bool {
        self.faces().all(|f| f.len() == 3)
    }

    /// Fan triangulation of every face (exact for the convex polygons meshing produces), with
    /// the source face of each triangle.
    pub fn fan_triangles(&self) -> (Vec<[u32; 3]>, Vec<u32>) {
        let mut tris = Vec::with_capacity(self.indices.len());
        let mut src = Vec::with_capacity(self.indices.len());
        for (i, f) in self.faces().enumerate() {
            for j in 1..f.len().saturating_sub(1) {
                tris.push([f[0], f[j], f[j + 1]]);
                src.push(i as u32);
            }
        }
        (tris, src)
    }
}
