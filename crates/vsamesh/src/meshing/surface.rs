//! The surface the meshing stages walk: the input cut into an oriented 2-manifold with boundary,
//! split into connected *patches* of equal label.
//!
//! Paper §4 assumes a clean, closed, oriented manifold. Real meshes are not, so before anything
//! else the input is *cut* along every edge that is not a clean interior edge — boundary edges,
//! edges with three or more faces, edges whose two faces disagree on orientation, edges of faces
//! that repeat a vertex (those faces are ignored) — and every vertex is split into one *cut
//! vertex* per fan of faces joined by clean edges. On the cut surface every vertex has a single
//! disk or half-disk of faces and every edge one or two faces with opposite directions, which is
//! what the boundary walk, the flooding and the output guarantees rely on. On a clean input the
//! cut surface is the input itself. Components whose faces all have zero area are left out
//! ([`Surface::drop_flat_components`]).
//!
//! A patch is a connected set of faces with the same label (a region of the partition; a label
//! whose faces are not connected gives several patches sharing one proxy).
//!
//! Half-edge `h = 3 f + i` runs from corner `i` to corner `i + 1 mod 3` of face `f`
//! ([`halfedge`](crate::mesh::halfedge)): the opposite half-edges are read off the mesh's cached
//! [`Connectivity`](crate::mesh::halfedge::Connectivity), the same arrays the Lloyd engine's
//! adjacency comes from, and the cut vertices are its
//! [`FanEdges::Oriented`] fans ([`cut_fans`]), the same cut the load-time repair makes with
//! [`FanEdges::Manifold`].
//!
//! Cost: O(F) for the opposite half-edges (parallel), O(F · log d) for the cut vertices (d =
//! vertex degree; a small union–find over each vertex's corners, parallel), O(F) for the
//! patches. No recursion.

use super::validate::{face_state, FaceState};
use crate::geometry::Vec3;
use crate::mesh::halfedge::{cut_fans, is_degenerate, FanEdges, HalfEdge};
use crate::mesh::TriMesh;
use rayon::prelude::*;

/// "No such element" marker in the flat arrays of this module.
pub(crate) const NONE: u32 = u32::MAX;

/// Next half-edge in the same face ([`HalfEdge::next`] of a raw id).
#[inline]
pub(crate) fn next(h: u32) -> u32 {
    HalfEdge(h).next().0
}

/// Previous half-edge in the same face ([`HalfEdge::prev`] of a raw id).
#[inline]
pub(crate) fn prev(h: u32) -> u32 {
    HalfEdge(h).prev().0
}

/// The cut surface and its patches (see the module documentation).
#[derive(Debug, Clone)]
pub(crate) struct Surface {
    /// `#F`: whether the face takes part (its three indices are distinct).
    pub face_ok: Vec<bool>,
    /// `#F`: whether the face takes part and has zero area ([`FaceState::Degenerate`]).
    pub flat: Vec<bool>,
    /// `3 #F`: cut vertex of each corner ([`NONE`] for ignored faces).
    pub cv: Vec<u32>,
    /// Cut vertex → original vertex index.
    pub orig: Vec<u32>,
    /// Cut vertex → position (copied from the input).
    pub pos: Vec<Vec3>,
    /// `3 #F`: opposite half-edge across a clean edge, or [`NONE`].
    pub opp: Vec<u32>,
    /// `#F`: patch of each face ([`NONE`] for ignored faces).
    pub patch: Vec<u32>,
    /// Patch → label (proxy index).
    pub patch_label: Vec<u32>,
    /// Patch → faces, CSR offsets (`#patches + 1`).
    pub patch_off: Vec<u32>,
    /// Faces grouped by patch, ascending within a patch.
    pub patch_faces: Vec<u32>,
    /// Cut vertex → corners, CSR offsets (`#cut vertices + 1`).
    pub vc_off: Vec<u32>,
    /// Corners grouped by cut vertex.
    pub vc: Vec<u32>,
}

impl Surface {
    /// Cuts `mesh` and groups its faces into patches of equal `labels` (`#F`, validated by the
    /// caller).
    #[cfg(test)]
    pub fn new(mesh: &TriMesh, labels: &[u32]) -> Self {
        let mut s = Self::cut(mesh);
        s.set_patches(labels);
        s
    }

    /// Cuts `mesh` (no patches yet: see [`Surface::set_patches`]), reading its cached
    /// [`TriMesh::connectivity`].
    pub fn cut(mesh: &TriMesh) -> Self {
        let tris = mesh.triangles();
        let face_ok: Vec<bool> = tris.iter().map(|&t| !is_degenerate(t)).collect();
        let connectivity = mesh.connectivity();

        // opposite half-edges: an edge is clean when exactly one half-edge runs each way
        let opp: Vec<u32> = (0..3 * tris.len() as u32)
            .into_par_iter()
            .map(|h| {
                let h = HalfEdge(h);
                match connectivity.opposite(h) {
                    Some(o) if !connectivity.same_way(h) => o.0,
                    _ => NONE,
                }
            })
            .collect();

        // cut vertices: the fans of the corners around each vertex joined across clean edges
        let fans = cut_fans(tris, mesh.num_vertices(), connectivity, FanEdges::Oriented);
        let cv: Vec<u32> = fans.fan.iter().map(|v| v.0).collect();
        let orig: Vec<u32> = fans.source.iter().map(|v| v.0).collect();
        drop(fans);
        let pos: Vec<Vec3> = orig.iter().map(|&v| mesh.positions()[v as usize]).collect();
        let nv = orig.len();
        let flat: Vec<bool> = (0..tris.len())
            .into_par_iter()
            .map(|f| {
                face_ok[f] && {
                    let q = [0, 1, 2].map(|i| pos[cv[3 * f + i] as usize]);
                    face_state(&q, None) == FaceState::Degenerate
                }
            })
            .collect();

        // cut vertex → corners
        let mut vc_off = vec![0u32; nv + 1];
        for &v in &cv {
            if v != NONE {
                vc_off[v as usize + 1] += 1;
            }
        }
        for i in 0..nv {
            vc_off[i + 1] += vc_off[i];
        }
        let mut fill = vc_off.clone();
        let mut vc = vec![0u32; vc_off[nv] as usize];
        for (c, &v) in cv.iter().enumerate() {
            if v != NONE {
                vc[fill[v as usize] as usize] = c as u32;
                fill[v as usize] += 1;
            }
        }

        Self {
            face_ok,
            flat,
            cv,
            orig,
            pos,
            opp,
            patch: Vec::new(),
            patch_label: Vec::new(),
            patch_off: vec![0],
            patch_faces: Vec::new(),
            vc_off,
            vc,
        }
    }

    /// Drops the connected components (across clean edges) whose faces all have zero area: they
    /// have nothing a valid face could stand for, so the output leaves them out (and the
    /// validator's reference with them). Returns the number of faces dropped.
    pub fn drop_flat_components(&mut self) -> usize {
        let nf = self.face_ok.len();
        if !self.flat.iter().any(|&x| x) {
            return 0;
        }
        let mut seen = vec![false; nf];
        let mut stack = Vec::new();
        let mut members = Vec::new();
        let mut dropped = 0;
        for f in 0..nf {
            if !self.face_ok[f] || seen[f] || !self.flat[f] {
                continue;
            }
            // the component of f, and whether every face of it is flat
            members.clear();
            let mut all_flat = true;
            seen[f] = true;
            stack.push(f as u32);
            while let Some(g) = stack.pop() {
                members.push(g);
                all_flat &= self.flat[g as usize];
                for i in 0..3 {
                    let o = self.opp[3 * g as usize + i];
                    if o != NONE && !seen[(o / 3) as usize] {
                        seen[(o / 3) as usize] = true;
                        stack.push(o / 3);
                    }
                }
            }
            if all_flat {
                for &g in &members {
                    self.face_ok[g as usize] = false;
                    self.flat[g as usize] = false;
                    for i in 0..3 {
                        self.opp[3 * g as usize + i] = NONE;
                    }
                }
                dropped += members.len();
            }
        }
        dropped
    }

    /// The label (in `labels`) of the first face of another patch across the border of patch
    /// `p`, if `p` has a neighbour.
    pub fn label_across(&self, p: usize, labels: &[u32]) -> Option<u32> {
        self.faces_of(p).iter().find_map(|&f| {
            (0..3).find_map(|i| {
                let o = self.opp[3 * f as usize + i];
                (o != NONE && self.patch[(o / 3) as usize] != p as u32)
                    .then(|| labels[(o / 3) as usize])
            })
        })
    }

    /// Gives the faces of every patch whose faces all have zero area the label of a neighbouring
    /// patch (such a patch has nothing a valid face could stand for; its faces join the region
    /// around them). Whether any label changed; `set_patches` must then run again.
    pub fn absorb_flat_patches(&self, labels: &mut [u32]) -> bool {
        let flat = |f: u32| {
            let q = [0, 1, 2].map(|i| self.pos[self.cv[3 * f as usize + i] as usize]);
            super::validate::face_state(&q, None) == super::validate::FaceState::Degenerate
        };
        let mut changed = false;
        for p in 0..self.num_patches() {
            let faces = self.faces_of(p);
            if !faces.iter().all(|&f| flat(f)) {
                continue;
            }
            if let Some(l) = self.label_across(p, labels) {
                for &f in faces {
                    labels[f as usize] = l;
                }
                changed = true;
            }
        }
        changed
    }

    /// Groups the usable faces into patches: connected faces of equal `labels` (`#F`).
    pub fn set_patches(&mut self, labels: &[u32]) {
        let nf = self.face_ok.len();
        let (face_ok, opp) = (&self.face_ok, &self.opp);
        // patches: connected faces of equal label, by an explicit stack
        let mut patch = vec![NONE; nf];
        let mut patch_label = Vec::new();
        // face counts, then CSR offsets
        let mut patch_off = vec![0u32];
        let mut stack = Vec::new();
        for f in 0..nf {
            if !face_ok[f] || patch[f] != NONE {
                continue;
            }
            let p = patch_label.len() as u32;
            patch_label.push(labels[f]);
            let mut count = 0;
            patch[f] = p;
            stack.push(f as u32);
            while let Some(g) = stack.pop() {
                count += 1;
                for i in 0..3 {
                    let o = opp[3 * g as usize + i];
                    if o != NONE {
                        let n = (o / 3) as usize;
                        if patch[n] == NONE && labels[n] == labels[f] {
                            patch[n] = p;
                            stack.push(n as u32);
                        }
                    }
                }
            }
            patch_off.push(count);
        }
        for p in 0..patch_label.len() {
            patch_off[p + 1] += patch_off[p];
        }
        // faces grouped by patch, ascending within each (a counting sort)
        let mut fill = patch_off.clone();
        let mut patch_faces = vec![0u32; patch_off[patch_label.len()] as usize];
        for (f, &p) in patch.iter().enumerate() {
            if p != NONE {
                patch_faces[fill[p as usize] as usize] = f as u32;
                fill[p as usize] += 1;
            }
        }
        self.patch = patch;
        self.patch_label = patch_label;
        self.patch_off = patch_off;
        self.patch_faces = patch_faces;
    }

    /// Number of cut vertices.
    pub fn num_vertices(&self) -> usize {
        self.orig.len()
    }

    /// Number of patches.
    pub fn num_patches(&self) -> usize {
        self.patch_label.len()
    }

    /// Faces of patch `p`.
    pub fn faces_of(&self, p: usize) -> &[u32] {
        &self.patch_faces[self.patch_off[p] as usize..self.patch_off[p + 1] as usize]
    }

    /// The cut vertices of the faces of patch `p`, sorted, each once.
    pub fn patch_vertices(&self, p: usize) -> Vec<u32> {
        let mut verts: Vec<u32> = self
            .faces_of(p)
            .iter()
            .flat_map(|&f| (0..3).map(move |i| self.cv[3 * f as usize + i]))
            .collect();
        verts.sort_unstable();
        verts.dedup();
        verts
    }

    /// Number of cut vertices of every patch (`#patches`): what [`Surface::patch_vertices`]
    /// would count, for all patches in one O(F) pass over the corners.
    pub fn patch_vertex_counts(&self) -> Vec<usize> {
        let mut count = vec![0usize; self.num_patches()];
        let mut seen: Vec<u32> = Vec::new();
        for v in 0..self.num_vertices() as u32 {
            seen.clear();
            for &c in self.corners_of(v) {
                let p = self.patch[(c / 3) as usize];
                if p != NONE && !seen.contains(&p) {
                    seen.push(p);
                    count[p as usize] += 1;
                }
            }
        }
        count
    }

    /// Corners at cut vertex `v`.
    pub fn corners_of(&self, v: u32) -> &[u32] {
        &self.vc[self.vc_off[v as usize] as usize..self.vc_off[v as usize + 1] as usize]
    }

    /// Origin cut vertex of half-edge `h`.
    #[inline]
    pub fn from(&self, h: u32) -> u32 {
        self.cv[h as usize]
    }

    /// Target cut vertex of half-edge `h`.
    #[inline]
    pub fn to(&self, h: u32) -> u32 {
        self.cv[next(h) as usize]
    }

    /// Whether half-edge `h` (of a usable face) lies on the boundary of its patch: across it is
    /// the cut (mesh boundary) or another patch.
    #[inline]
    pub fn is_boundary(&self, h: u32) -> bool {
        let o = self.opp[h as usize];
        o == NONE || self.patch[(o / 3) as usize] != self.patch[(h / 3) as usize]
    }

    /// Patch across half-edge `h`, or [`NONE`] across the cut.
    #[inline]
    pub fn across(&self, h: u32) -> u32 {
        let o = self.opp[h as usize];
        if o == NONE {
            NONE
        } else {
            self.patch[(o / 3) as usize]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes;

    #[test]
    fn clean_cube_is_not_cut() {
        let m = shapes::cube(2);
        let s = Surface::new(&m, &vec![0; m.num_faces()]);
        assert_eq!(s.num_vertices(), m.num_vertices());
        assert!(s.opp.iter().all(|&o| o != NONE));
        assert_eq!(s.num_patches(), 1);
    }

    #[test]
    fn bow_tie_vertex_is_split() {
        // two triangles touching at vertex 0 only
        let p = vec![
            [0.0; 3],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [-1.0, 0.0, 0.0],
            [-1.0, -1.0, 0.0],
        ];
        let m = TriMesh::new(p, vec![[0, 1, 2], [0, 3, 4]]).unwrap();
        let s = Surface::new(&m, &[0, 0]);
        assert_eq!(s.num_vertices(), 6);
        assert_eq!(s.num_patches(), 2);
    }
}
