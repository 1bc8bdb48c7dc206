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
//! cut surface is the input itself.
//!
//! A patch is a connected set of faces with the same label (a region of the partition; a label
//! whose faces are not connected gives several patches sharing one proxy).
//!
//! Half-edge `h = 3 f + i` runs from corner `i` to corner `i + 1 mod 3` of face `f`.
//!
//! Cost: O(F · d) for the opposite half-edges (d = vertex degree), near-linear union–find for
//! the cut vertices, O(F) for the patches. No recursion.

use crate::geometry::Vec3;
use crate::mesh::TriMesh;
use rayon::prelude::*;

/// "No such element" marker in the flat arrays of this module.
pub(crate) const NONE: u32 = u32::MAX;

/// Next half-edge in the same face.
#[inline]
pub(crate) fn next(h: u32) -> u32 {
    if h % 3 == 2 {
        h - 2
    } else {
        h + 1
    }
}

/// Previous half-edge in the same face.
#[inline]
pub(crate) fn prev(h: u32) -> u32 {
    if h % 3 == 0 {
        h + 2
    } else {
        h - 1
    }
}

/// The cut surface and its patches (see the module documentation).
#[derive(Debug, Clone)]
pub(crate) struct Surface {
    /// `#F`: whether the face takes part (its three indices are distinct).
    pub face_ok: Vec<bool>,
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
    pub fn new(mesh: &TriMesh, labels: &[u32]) -> Self {
        let tris = mesh.triangles();
        let nf = tris.len();
        let face_ok: Vec<bool> = tris
            .iter()
            .map(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
            .collect();

        // original vertex → corners of usable faces (counting sort)
        let nvo = mesh.num_vertices();
        let mut off = vec![0u32; nvo + 1];
        for (f, t) in tris.iter().enumerate() {
            if face_ok[f] {
                for &v in t {
                    off[v as usize + 1] += 1;
                }
            }
        }
        for i in 0..nvo {
            off[i + 1] += off[i];
        }
        let mut fill = off.clone();
        let mut corners = vec![0u32; off[nvo] as usize];
        for (f, t) in tris.iter().enumerate() {
            if face_ok[f] {
                for (i, &v) in t.iter().enumerate() {
                    corners[fill[v as usize] as usize] = (3 * f + i) as u32;
                    fill[v as usize] += 1;
                }
            }
        }

        // opposite half-edges: an edge is clean when exactly one half-edge runs each way
        let vertex_of = |c: u32| tris[c as usize / 3][c as usize % 3];
        let opp: Vec<u32> = (0..nf)
            .into_par_iter()
            .flat_map_iter(|f| {
                let ok = face_ok[f];
                let corners = &corners;
                let off = &off;
                (0..3).map(move |i| {
                    if !ok {
                        return NONE;
                    }
                    let h = (3 * f + i) as u32;
                    let (a, b) = (vertex_of(h), vertex_of(next(h)));
                    let (mut same, mut back, mut candidate) = (0u32, 0u32, NONE);
                    for &c in &corners[off[a as usize] as usize..off[a as usize + 1] as usize] {
                        if vertex_of(next(c)) == b {
                            same += 1;
                        }
                        if vertex_of(prev(c)) == b {
                            back += 1;
                            candidate = prev(c);
                        }
                    }
                    if same == 1 && back == 1 {
                        candidate
                    } else {
                        NONE
                    }
                })
            })
            .collect();

        // cut vertices: corners around one vertex joined across clean edges
        let mut uf = UnionFind::new(3 * nf);
        for h in 0..3 * nf as u32 {
            let o = opp[h as usize];
            if o != NONE && h < o {
                uf.union(h, next(o));
                uf.union(next(h), o);
            }
        }
        let mut cv = vec![NONE; 3 * nf];
        let mut root_id = vec![NONE; 3 * nf];
        let mut orig = Vec::new();
        for c in 0..3 * nf {
            if !face_ok[c / 3] {
                continue;
            }
            let r = uf.find(c as u32) as usize;
            if root_id[r] == NONE {
                root_id[r] = orig.len() as u32;
                orig.push(tris[c / 3][c % 3]);
            }
            cv[c] = root_id[r];
        }
        drop(root_id);
        let pos: Vec<Vec3> = orig
            .iter()
            .map(|&v| mesh.positions()[v as usize])
            .collect();
        let nv = orig.len();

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

        // patches: connected faces of equal label, by an explicit stack
        let mut patch = vec![NONE; nf];
        let mut patch_label = Vec::new();
        let mut patch_off = vec![0u32];
        let mut patch_faces = Vec::with_capacity(nf);
        let mut stack = Vec::new();
        for f in 0..nf {
            if !face_ok[f] || patch[f] != NONE {
                continue;
            }
            let p = patch_label.len() as u32;
            patch_label.push(labels[f]);
            let start = patch_faces.len();
            patch[f] = p;
            stack.push(f as u32);
            while let Some(g) = stack.pop() {
                patch_faces.push(g);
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
            patch_faces[start..].sort_unstable();
            patch_off.push(patch_faces.len() as u32);
        }

        Self {
            face_ok,
            cv,
            orig,
            pos,
            opp,
            patch,
            patch_label,
            patch_off,
            patch_faces,
            vc_off,
            vc,
        }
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

/// Union–find with path halving and union by index (deterministic roots: the smaller index).
struct UnionFind {
    parent: Vec<u32>,
}

impl UnionFind {
    fn new(n: usize) -> Self {
        Self {
            parent: (0..n as u32).collect(),
        }
    }

    fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let p = self.parent[x as usize];
            self.parent[x as usize] = self.parent[p as usize];
            x = self.parent[x as usize];
        }
        x
    }

    fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
            self.parent[hi as usize] = lo;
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
