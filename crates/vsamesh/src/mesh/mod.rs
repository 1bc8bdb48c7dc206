//! The input surface: a validated indexed triangle mesh, its file formats, topology and repair.
//!
//! * [`TriMesh`] — positions (`f64`) and triangles (`u32` indices), built by [`TriMesh::new`],
//!   which rejects empty meshes, out-of-range indices and non-finite coordinates.
//! * [`io`] — OBJ, OFF, PLY and STL readers and OBJ/OFF/PLY writers.
//! * [`halfedge`] — the one connectivity layer: typed ids, half-edges `3 f + i`, opposite
//!   half-edges, vertex fans; built once per mesh ([`TriMesh::connectivity`]).
//! * [`topology`] — face adjacency across manifold edges, components, edge counts.
//! * [`repair`] — the reported clean-up applied on load (welding, duplicate/degenerate faces,
//!   orientation, non-manifold cuts).
//! * [`stats`] — the numbers `vsamesh info` prints.

pub mod halfedge;
pub mod io;
pub mod per_face;
pub mod poly;
pub mod repair;
pub mod stats;
pub mod topology;
mod weld;

pub use poly::PolyMesh;

use crate::geometry::{self, Vec3};
use halfedge::Connectivity;
use std::sync::{Arc, OnceLock};
use thiserror::Error;

/// Why a set of arrays is not a valid triangle mesh.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MeshError {
    /// The mesh has no triangles (or no vertices).
    #[error("the mesh is empty ({vertices} vertices, {faces} faces)")]
    Empty {
        /// Number of vertices given.
        vertices: usize,
        /// Number of triangles given.
        faces: usize,
    },
    /// A triangle refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {index}, but there are only {vertices} vertices")]
    IndexOutOfRange {
        /// Index of the offending triangle.
        face: usize,
        /// The bad vertex index.
        index: u64,
        /// Number of vertices.
        vertices: usize,
    },
    /// A vertex has a NaN or infinite coordinate.
    #[error("vertex {vertex} has a non-finite coordinate {value}")]
    NonFinite {
        /// Index of the offending vertex.
        vertex: usize,
        /// The offending value.
        value: f64,
    },
    /// More vertices or faces than 32-bit indices can address.
    #[error("too many elements: {what} = {count} exceeds the supported {max}")]
    TooLarge {
        /// What overflowed ("vertices" or "faces").
        what: &'static str,
        /// The count given.
        count: usize,
        /// The supported maximum.
        max: usize,
    },
    /// A triangle uses the same vertex twice (only rejected where a clean mesh is required).
    #[error("face {face} repeats a vertex: {indices:?}")]
    RepeatedIndex {
        /// Index of the offending triangle.
        face: usize,
        /// Its three vertex indices.
        indices: [u32; 3],
    },
}

/// Largest number of faces or vertices supported: indices are `u32`, and the flooding queue
/// packs a face id into 30 bits.
pub const MAX_ELEMENTS: usize = (1 << 30) - 1;

/// An indexed triangle mesh with finite coordinates and in-range indices.
///
/// Faces may still be degenerate (zero area, or — before [`repair`] — a repeated index), the
/// surface may be open, non-manifold, disconnected or inconsistently oriented: those are
/// properties reported by [`topology`] and [`stats`], not construction errors.
#[derive(Debug, Clone, PartialEq)]
pub struct TriMesh {
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    /// The connectivity, built on first use and shared by clones.
    connectivity: Cache,
}

/// The lazily built [`Connectivity`] of a [`TriMesh`]: a function of the triangles, so it takes
/// no part in equality and prints as nothing.
#[derive(Clone, Default)]
struct Cache(OnceLock<Arc<Connectivity>>);

impl PartialEq for Cache {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for Cache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("..")
    }
}

impl TriMesh {
    /// Builds a mesh from `#V` positions and `#F` triangles (counter-clockwise seen from the
    /// outside by convention), validating that both are non-empty, every index is `< #V` and
    /// every coordinate is finite. Cost: O(V + F).
    pub fn new(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Result<Self, MeshError> {
        if positions.is_empty() || triangles.is_empty() {
            return Err(MeshError::Empty {
                vertices: positions.len(),
                faces: triangles.len(),
            });
        }
        for (what, count) in [("vertices", positions.len()), ("faces", triangles.len())] {
            if count > MAX_ELEMENTS {
                return Err(MeshError::TooLarge {
                    what,
                    count,
                    max: MAX_ELEMENTS,
                });
            }
        }
        for (vertex, p) in positions.iter().enumerate() {
            if let Some(&value) = p.iter().find(|c| !c.is_finite()) {
                return Err(MeshError::NonFinite { vertex, value });
            }
        }
        let n = positions.len();
        for (face, t) in triangles.iter().enumerate() {
            if let Some(&index) = t.iter().find(|&&i| i as usize >= n) {
                return Err(MeshError::IndexOutOfRange {
                    face,
                    index: u64::from(index),
                    vertices: n,
                });
            }
        }
        Ok(Self {
            positions,
            triangles,
            connectivity: Cache::default(),
        })
    }

    /// The mesh with its connectivity already known (`connectivity` must be
    /// [`Connectivity::new`] of its triangles): the load-time repair hands over the one it
    /// built, so the stages after it build none.
    pub(crate) fn with_connectivity(self, connectivity: Connectivity) -> Self {
        debug_assert!(connectivity == Connectivity::new(&self.triangles, self.positions.len()));
        let _ = self.connectivity.0.set(Arc::new(connectivity));
        self
    }

    /// The connectivity of the non-degenerate faces ([`Connectivity::new`]): built on the
    /// first call (O(F + V)), then shared by every stage that reads the mesh — the Lloyd
    /// engine's adjacency, the meshing's cut surface, [`topology`] and [`stats`].
    pub fn connectivity(&self) -> &Connectivity {
        self.connectivity
            .0
            .get_or_init(|| Arc::new(Connectivity::new(&self.triangles, self.positions.len())))
    }

    /// Vertex positions, `#V` entries.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Triangles as vertex-index triples, `#F` entries.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Number of vertices `#V` (referenced or not).
    pub fn num_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles `#F`.
    pub fn num_faces(&self) -> usize {
        self.triangles.len()
    }

    /// The three corner positions of face `f`.
    #[inline]
    pub fn corners(&self, f: usize) -> [Vec3; 3] {
        let t = self.triangles[f];
        [
            self.positions[t[0] as usize],
            self.positions[t[1] as usize],
            self.positions[t[2] as usize],
        ]
    }

    /// Area of face `f` (zero for degenerate faces).
    pub fn face_area(&self, f: usize) -> f64 {
        let [a, b, c] = self.corners(f);
        geometry::norm(geometry::triangle_area_vector(a, b, c))
    }

    /// Total surface area.
    pub fn area(&self) -> f64 {
        (0..self.num_faces()).map(|f| self.face_area(f)).sum()
    }

    /// Axis-aligned bounding box `(min, max)` of the vertices referenced by a face.
    pub fn bounding_box(&self) -> (Vec3, Vec3) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for t in &self.triangles {
            for &v in t {
                let p = self.positions[v as usize];
                for d in 0..3 {
                    lo[d] = lo[d].min(p[d]);
                    hi[d] = hi[d].max(p[d]);
                }
            }
        }
        (lo, hi)
    }

    /// Length of the bounding-box diagonal (the unit of relative distances in reports).
    pub fn diagonal(&self) -> f64 {
        // the box of the referenced vertices, each visited once (not once per corner as in
        // `bounding_box`: the box can differ from that only in the sign of a zero, which the
        // distance does not see)
        let mut used = vec![false; self.positions.len()];
        for t in &self.triangles {
            for &v in t {
                used[v as usize] = true;
            }
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for (p, _) in self.positions.iter().zip(&used).filter(|(_, &u)| u) {
            for d in 0..3 {
                lo[d] = lo[d].min(p[d]);
                hi[d] = hi[d].max(p[d]);
            }
        }
        geometry::distance(lo, hi)
    }

    /// Takes the mesh apart into `(positions, triangles)`.
    pub fn into_parts(self) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        (self.positions, self.triangles)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_empty_out_of_range_and_nan() {
        assert!(matches!(
            TriMesh::new(vec![], vec![]),
            Err(MeshError::Empty { .. })
        ));
        let p = vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert!(matches!(
            TriMesh::new(p.clone(), vec![[0, 1, 3]]),
            Err(MeshError::IndexOutOfRange {
                face: 0,
                index: 3,
                ..
            })
        ));
        let mut q = p.clone();
        q[1][2] = f64::NAN;
        assert!(matches!(
            TriMesh::new(q, vec![[0, 1, 2]]),
            Err(MeshError::NonFinite { vertex: 1, .. })
        ));
        let m = TriMesh::new(p, vec![[0, 1, 2]]).unwrap();
        assert!((m.area() - 0.5).abs() < 1e-15);
    }
}
