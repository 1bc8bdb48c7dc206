//! The last-resort triangulation of a region: its input faces, simplified by half-edge
//! collapses down to its anchors.
//!
//! Where the discrete Voronoi dual of [`crate::meshing::cdt`] will not become valid (scan regions whose
//! flooding cells stay ragged however many anchors are added), the region's own input faces are
//! a valid triangulation of it, and collapsing their edges one at a time keeps it valid if every
//! collapse is checked. Each triangle carries a *reference*: the sum of the area vectors of the
//! input faces it has absorbed — the surface it replaces, as in [`crate::meshing::cdt`]. A collapse
//! `u → v` of a vertex that is not an anchor is made when
//! * `u` is inside the region, or on a boundary arc and `v` is its neighbour along that arc
//!   (arcs shrink toward their chord and never leave the region boundary);
//! * the link condition holds (the common neighbours of `u` and `v` are exactly the apexes of
//!   the triangles on `uv`), so the surface stays a manifold with the same boundary loops;
//! * every moved triangle stays non-degenerate and faces its reference
//!   ([`crate::meshing::validate::face_state`]), and no new edge is one that another region uses.
//!
//! Every input face belongs to exactly one triangle, the one that replaces it: a triangle keeps
//! its faces when it moves, and the faces of the two triangles a collapse removes go to the
//! moved triangle nearest their centroids. A triangle's reference is the sum of its faces' area
//! vectors, so the references always add up to the region's area vector. Vertices with the shortest edges go
//! first (a lazy priority queue), each into its nearest neighbour that the rules allow; when no
//! collapse is possible any more, the vertices left over
//! become anchors (on an arc, they split it for both regions).
//!
//! Cost: O(R log R) for a region of R faces (vertex degrees bounded in practice).

use crate::eval::distance::{point_triangle_distance2, TriangleQuery};
use crate::geometry::{self, Vec3};
use crate::meshing::surface::{Surface, NONE};
use crate::meshing::validate::{face_state, longest_edge, FaceState};
use crate::meshing::FastMap;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The simplified region.
#[derive(Debug, Clone, Default)]
pub(crate) struct Collapsed {
    /// Triangles over cut vertices, in the region's orientation.
    pub tris: Vec<[u32; 3]>,
    /// Reference area vector of each triangle.
    pub refs: Vec<Vec3>,
    /// Vertices left that are not anchors (they must become anchors).
    pub kept: Vec<u32>,
}

/// Simplifies the faces of patch `p` down to the vertices marked in `is_anchor` as far as the
/// rules allow (see the module documentation). `boundary` maps each boundary vertex of the patch
/// that is no anchor to its previous and next vertex along its loop; `pos` gives each cut
/// vertex's output position (anchors) or input position (others); `forbidden(a, b)` rejects
/// edges between cut vertices.
pub(crate) fn collapse_region(
    surf: &Surface,
    boundary: &FastMap<u32, (u32, u32)>,
    p: usize,
    is_anchor: &[bool],
    pos: &dyn Fn(u32) -> Vec3,
    forbidden: &dyn Fn(u32, u32) -> bool,
) -> Collapsed {
    let faces = surf.faces_of(p);
    // local vertex numbering
    let verts = surf.patch_vertices(p);
    let local = |v: u32| verts.binary_search(&v).map_or(NONE, |i| i as u32);
    let n = verts.len();
    let mut r = Region {
        tris: faces
            .iter()
            .map(|&f| [0, 1, 2].map(|i| local(surf.cv[3 * f as usize + i])))
            .collect(),
        refs: Vec::new(),
        alive: vec![true; faces.len()],
        star: vec![Vec::new(); n],
        pos: verts.iter().map(|&v| pos(v)).collect(),
        fixed: verts.iter().map(|&v| is_anchor[v as usize]).collect(),
        along: verts
            .iter()
            .map(|v| {
                boundary
                    .get(v)
                    .map_or([NONE; 2], |&(a, b)| [local(a), local(b)])
            })
            .collect(),
        mark: vec![0; n],
        stamp: 0,
        ring: Vec::new(),
        absorbed: (0..faces.len() as u32).map(|f| vec![f]).collect(),
        face_area: Vec::with_capacity(faces.len()),
        face_centroid: Vec::with_capacity(faces.len()),
        fan: Vec::new(),
        fan_ref: Vec::new(),
        fan_query: Vec::new(),
        assign: Vec::new(),
    };
    for &f in faces {
        let q = [0, 1, 2].map(|i| surf.pos[surf.cv[3 * f as usize + i] as usize]);
        r.face_area
            .push(geometry::triangle_area_vector(q[0], q[1], q[2]));
        r.face_centroid.push(geometry::scale(
            geometry::add(geometry::add(q[0], q[1]), q[2]),
            1.0 / 3.0,
        ));
    }
    r.refs = r.face_area.clone();
    for (t, tri) in r.tris.iter().enumerate() {
        for &v in tri {
            r.star[v as usize].push(t as u32);
        }
    }
    let forbidden_local = |a: u32, b: u32| forbidden(verts[a as usize], verts[b as usize]);
    // zero-area input faces between anchors cannot be collapsed away: flip them instead
    r.flip_flat_triangles();
    // vertices by the length of their shortest edge, shortest first (lazy keys)
    let mut heap: BinaryHeap<Reverse<(u64, u32)>> = BinaryHeap::new();
    let mut targets = Vec::new();
    // the key each vertex is queued with, and whether its last try failed
    let mut queued = vec![u64::MAX; n];
    let mut stuck = vec![false; n];
    for u in 0..n as u32 {
        if let Some(l) = r.key(u) {
            queued[u as usize] = l.to_bits();
            heap.push(Reverse((l.to_bits(), u)));
        }
    }
    let mut removed = vec![false; n];
    // the neighbours of the vertex being collapsed (marked with the number of its pop)
    let mut near = vec![0u32; n];
    let mut pops = 0u32;
    while let Some(Reverse((bits, u))) = heap.pop() {
        if removed[u as usize] {
            continue;
        }
        // a stale key: the vertex was pushed again with its new key when its star changed
        if bits != queued[u as usize] || stuck[u as usize] {
            continue;
        }
        r.targets(u, &mut targets);
        pops += 1;
        r.neighbours(u);
        for &w in &r.ring {
            near[w as usize] = pops;
        }
        let Some(v) = targets
            .iter()
            .map(|t| t.1)
            .find(|&v| r.try_collapse(u, v, &forbidden_local))
        else {
            // stuck for now: retried when its star changes
            stuck[u as usize] = true;
            continue;
        };
        removed[u as usize] = true;
        let along = r.along[u as usize];
        if along[0] != NONE {
            // the arc now skips u
            let other = if along[0] == v { along[1] } else { along[0] };
            for (x, y) in [(v, other), (other, v)] {
                for e in r.along[x as usize].iter_mut() {
                    if *e == u {
                        *e = y;
                    }
                }
            }
        }
        // v and the former neighbours of u changed their stars: they get their new keys (and
        // stuck ones another try). The other neighbours of v keep their triangles, references
        // and targets, and their links can only have grown: one stuck stays stuck.
        r.neighbours(v);
        let mut ring = std::mem::take(&mut r.ring);
        ring.push(v);
        for &w in &ring {
            if w != v && near[w as usize] != pops {
                continue;
            }
            let Some(l) = r.key(w) else {
                continue;
            };
            if queued[w as usize] != l.to_bits() || stuck[w as usize] {
                queued[w as usize] = l.to_bits();
                stuck[w as usize] = false;
                heap.push(Reverse((l.to_bits(), w)));
            }
        }
        r.ring = ring;
    }
    let mut out = Collapsed::default();
    for (t, tri) in r.tris.iter().enumerate() {
        if r.alive[t] {
            out.tris.push(tri.map(|v| verts[v as usize]));
            out.refs.push(r.refs[t]);
        }
    }
    let mut kept: Vec<u32> = out
        .tris
        .iter()
        .flatten()
        .copied()
        .filter(|&v| !is_anchor[v as usize])
        .collect();
    kept.sort_unstable();
    kept.dedup();
    out.kept = kept;
    out
}

/// The region being simplified, in local vertex numbers.
struct Region {
    tris: Vec<[u32; 3]>,
    refs: Vec<Vec3>,
    alive: Vec<bool>,
    /// Vertex → incident live triangles.
    star: Vec<Vec<u32>>,
    pos: Vec<Vec3>,
    /// Anchors (never removed).
    fixed: Vec<bool>,
    /// Boundary vertex → previous and next vertex along its loop ([`NONE`] inside).
    along: Vec<[u32; 2]>,
    /// Scratch marks for neighbour sets.
    mark: Vec<u32>,
    stamp: u32,
    /// Triangle → the input faces it replaces (local face indices); its reference is the sum
    /// of their area vectors.
    absorbed: Vec<Vec<u32>>,
    /// Input face → area vector and centroid.
    face_area: Vec<Vec3>,
    face_centroid: Vec<Vec3>,
    /// Scratch: the fan of a collapse (triangle, moved corners), its new references, and the
    /// fan triangle each absorbed face goes to.
    fan: Vec<(u32, [Vec3; 3])>,
    fan_ref: Vec<Vec3>,
    /// Scratch: the fan triangles prepared for the nearest-triangle search.
    fan_query: Vec<TriangleQuery>,
    assign: Vec<(u32, u32)>,
    /// Scratch: a neighbour set.
    ring: Vec<u32>,
}

impl Region {
    /// Flips the longest edge of every zero-area triangle with the triangle across it, where
    /// that gives two non-degenerate triangles facing the pair's reference and no edge twice:
    /// a zero-area face whose corners are all anchors would otherwise stay in the output.
    fn flip_flat_triangles(&mut self) {
        for t in 0..self.tris.len() {
            if !self.alive[t] {
                continue;
            }
            let tri = self.tris[t];
            let q = tri.map(|v| self.pos[v as usize]);
            if face_state(&q, None) != FaceState::Degenerate {
                continue;
            }
            // t = (a, b, m) with a → b its longest edge
            let i = longest_edge(&q);
            let (a, b, m) = (tri[i], tri[(i + 1) % 3], tri[(i + 2) % 3]);
            // the triangle across: (b, a, x)
            let Some(s) = self.star[a as usize].iter().copied().find(|&s| {
                s as usize != t && {
                    let u = self.tris[s as usize];
                    (0..3).any(|j| u[j] == b && u[(j + 1) % 3] == a)
                }
            }) else {
                continue;
            };
            let u = self.tris[s as usize];
            let Some(x) = u.iter().copied().find(|&w| w != a && w != b) else {
                continue;
            };
            if x == m
                || self.star[m as usize]
                    .iter()
                    .any(|&o| self.tris[o as usize].contains(&x))
            {
                continue;
            }
            let (n1, n2) = ([a, x, m], [x, b, m]);
            let reference = geometry::add(self.refs[t], self.refs[s as usize]);
            let ok = [n1, n2].iter().all(|n| {
                face_state(&n.map(|v| self.pos[v as usize]), Some(reference)) == FaceState::Ok
            });
            if !ok {
                continue;
            }
            // apply; the two triangles' faces go to the nearer new one
            let faces: Vec<u32> = self.absorbed[t]
                .iter()
                .chain(&self.absorbed[s as usize])
                .copied()
                .collect();
            let (q1, q2) = (
                n1.map(|v| self.pos[v as usize]),
                n2.map(|v| self.pos[v as usize]),
            );
            let (mut r1, mut r2) = ([0.0; 3], [0.0; 3]);
            let (mut f1, mut f2) = (Vec::new(), Vec::new());
            for f in faces {
                let g = self.face_centroid[f as usize];
                if point_triangle_distance2(g, q1[0], q1[1], q1[2])
                    <= point_triangle_distance2(g, q2[0], q2[1], q2[2])
                {
                    r1 = geometry::add(r1, self.face_area[f as usize]);
                    f1.push(f);
                } else {
                    r2 = geometry::add(r2, self.face_area[f as usize]);
                    f2.push(f);
                }
            }
            for v in [a, b, m, x] {
                self.star[v as usize].retain(|&o| o as usize != t && o != s);
            }
            self.tris[t] = n1;
            self.tris[s as usize] = n2;
            for v in n1 {
                self.star[v as usize].push(t as u32);
            }
            for v in n2 {
                self.star[v as usize].push(s);
            }
            // a new triangle without faces of its own keeps half of the pair's reference
            self.refs[t] = if f1.is_empty() {
                geometry::scale(reference, 0.5)
            } else {
                r1
            };
            self.refs[s as usize] = if f2.is_empty() {
                geometry::scale(reference, 0.5)
            } else {
                r2
            };
            self.absorbed[t] = f1;
            self.absorbed[s as usize] = f2;
        }
    }

    /// The length of the shortest edge `u` may collapse along (the first of [`Self::targets`],
    /// without listing them), or `None` for an anchor or a vertex without candidates.
    fn key(&self, u: u32) -> Option<f64> {
        if self.fixed[u as usize] {
            return None;
        }
        let pu = self.pos[u as usize];
        let along = self.along[u as usize];
        let mut best: Option<f64> = None;
        let mut consider = |v: u32| {
            let d = geometry::distance(pu, self.pos[v as usize]);
            if best.is_none_or(|b| d.total_cmp(&b).is_lt()) {
                best = Some(d);
            }
        };
        if along[0] != NONE {
            along.into_iter().for_each(&mut consider);
        } else {
            for &t in &self.star[u as usize] {
                for w in self.tris[t as usize] {
                    if w != u {
                        consider(w);
                    }
                }
            }
        }
        best
    }

    /// The vertices `u` may collapse into, nearest first, in `out` (`(length, vertex)`); the
    /// shortest length, or `None` for an anchor or a vertex without candidates.
    fn targets(&mut self, u: u32, out: &mut Vec<(f64, u32)>) -> Option<f64> {
        out.clear();
        if self.fixed[u as usize] {
            return None;
        }
        let pu = self.pos[u as usize];
        let along = self.along[u as usize];
        if along[0] != NONE {
            // a boundary vertex slides along its arc only
            for v in along {
                out.push((geometry::distance(pu, self.pos[v as usize]), v));
            }
        } else {
            self.neighbours(u);
            for &v in &self.ring {
                out.push((geometry::distance(pu, self.pos[v as usize]), v));
            }
        }
        out.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        out.first().map(|t| t.0)
    }

    /// The neighbours of `u` (vertices sharing a live triangle), into `ring`.
    fn neighbours(&mut self, u: u32) {
        self.stamp += 1;
        let s = self.stamp;
        self.ring.clear();
        for &t in &self.star[u as usize] {
            for w in self.tris[t as usize] {
                if w != u && self.mark[w as usize] != s {
                    self.mark[w as usize] = s;
                    self.ring.push(w);
                }
            }
        }
    }

    /// Collapses `u` into `v` if the rules allow it; whether it did.
    fn try_collapse(&mut self, u: u32, v: u32, forbidden: &dyn Fn(u32, u32) -> bool) -> bool {
        let (su, sv) = (&self.star[u as usize], &self.star[v as usize]);
        // the (one or two) triangles on uv
        let mut shared = [NONE; 2];
        let mut ns = 0;
        for &t in su {
            if sv.contains(&t) {
                if ns == 2 {
                    return false;
                }
                shared[ns] = t;
                ns += 1;
            }
        }
        if ns == 0 {
            return false;
        }
        let shared = &shared[..ns];
        // link condition: common neighbours = apexes of the triangles on uv
        self.stamp += 2;
        let (in_v, counted) = (self.stamp - 1, self.stamp);
        for &t in sv {
            for w in self.tris[t as usize] {
                self.mark[w as usize] = in_v;
            }
        }
        let mut common = 0;
        for &t in su {
            for w in self.tris[t as usize] {
                if w == u || w == v || self.mark[w as usize] == counted {
                    continue;
                }
                if self.mark[w as usize] == in_v {
                    common += 1;
                } else if forbidden(v, w) {
                    // new edges must be free
                    return false;
                }
                self.mark[w as usize] = counted;
            }
        }
        if common != ns {
            return false;
        }
        // the new fan around v replaces the star of u: every input face the star replaced goes
        // to the fan triangle nearest its centroid, and each fan triangle must face the sum of
        // the area vectors of its faces (a fan triangle that gets none keeps its own)
        self.fan.clear();
        for &t in su {
            if !shared.contains(&t) {
                let q =
                    self.tris[t as usize].map(|w| self.pos[if w == u { v } else { w } as usize]);
                self.fan.push((t, q));
            }
        }
        if self.fan.is_empty()
            || self
                .fan
                .iter()
                .any(|(_, q)| face_state(q, None) == FaceState::Degenerate)
        {
            // (a zero-area fan triangle fails whatever faces it gets: the assignment is skipped)
            return false;
        }
        // faces stay with the triangle that replaces them; those of the removed triangles go
        // to the fan triangle nearest their centroid
        self.fan_ref.clear();
        self.fan_ref
            .extend(self.fan.iter().map(|&(t, _)| self.refs[t as usize]));
        self.assign.clear();
        self.fan_query.clear();
        self.fan_query.extend(
            self.fan
                .iter()
                .map(|(_, q)| TriangleQuery::new(q[0], q[1], q[2])),
        );
        for &t in shared {
            for &f in &self.absorbed[t as usize] {
                let g = self.face_centroid[f as usize];
                let mut best = (f64::INFINITY, 0usize);
                for (i, q) in self.fan_query.iter().enumerate() {
                    let d = q.distance2(g);
                    if d < best.0 {
                        best = (d, i);
                    }
                }
                self.fan_ref[best.1] =
                    geometry::add(self.fan_ref[best.1], self.face_area[f as usize]);
                self.assign.push((best.1 as u32, f));
            }
        }
        for (i, (_, q)) in self.fan.iter().enumerate() {
            if face_state(q, Some(self.fan_ref[i])) != FaceState::Ok {
                return false;
            }
        }
        // apply
        self.star[u as usize].clear();
        for &t in shared {
            self.alive[t as usize] = false;
            self.absorbed[t as usize].clear();
            for x in self.tris[t as usize] {
                self.star[x as usize].retain(|&y| y != t);
            }
        }
        for (i, &(t, _)) in self.fan.iter().enumerate() {
            for w in self.tris[t as usize].iter_mut() {
                if *w == u {
                    *w = v;
                }
            }
            self.refs[t as usize] = self.fan_ref[i];
            self.star[v as usize].push(t);
        }
        for &(i, f) in &self.assign {
            let t = self.fan[i as usize].0;
            self.absorbed[t as usize].push(f);
        }
        true
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::shapes;

    /// A flat square grid with its four corners as anchors collapses to two triangles whose
    /// references add up to the square's area vector.
    #[test]
    fn flat_square_collapses_to_two_triangles() {
        let mesh = shapes::grid(8);
        let surf = Surface::new(&mesh, &vec![0; mesh.num_faces()]);
        let loops = crate::meshing::anchors::boundary_loops(&surf).unwrap();
        let corner = |v: u32| {
            let p = surf.pos[v as usize];
            (p[0] == 0.0 || p[0] == 1.0) && (p[1] == 0.0 || p[1] == 1.0)
        };
        let is_anchor: Vec<bool> = (0..surf.num_vertices() as u32).map(corner).collect();
        let mut boundary: FastMap<u32, (u32, u32)> = FastMap::default();
        let hes = loops.of(0);
        let n = hes.len();
        for i in 0..n {
            let v = surf.from(hes[i]);
            if !is_anchor[v as usize] {
                boundary.insert(v, (surf.from(hes[(i + n - 1) % n]), surf.to(hes[i])));
            }
        }
        let c = collapse_region(
            &surf,
            &boundary,
            0,
            &is_anchor,
            &|v| surf.pos[v as usize],
            &|_, _| false,
        );
        assert!(c.kept.is_empty(), "{:?}", c.kept);
        assert_eq!(c.tris.len(), 2);
        let sum = c.refs.iter().fold([0.0; 3], |s, &r| geometry::add(s, r));
        assert!(geometry::distance(sum, [0.0, 0.0, 1.0]) < 1e-12);
        for (t, r) in c.tris.iter().zip(&c.refs) {
            let q = t.map(|v| surf.pos[v as usize]);
            assert_eq!(face_state(&q, Some(*r)), FaceState::Ok);
        }
    }
}
