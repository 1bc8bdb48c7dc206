//! Output vertex placement: once the triangulation is final, each output vertex may move from
//! its anchor to the point that minimises the area-weighted squared distances to the planes of
//! the input faces it stands for — the quadric error metric of Garland & Heckbert (1997), with
//! the faces of the vertex's discrete Voronoi cell (`cdt`) as the faces a QEM decimation would
//! have collapsed into it.
//!
//! The quadric is solved in its eigenbasis around the anchor and truncated (Lindstrom 2000;
//! Ju et al. 2002, dual contouring): directions whose eigenvalue is below [`RANK_RATIO`] of the
//! largest stay at the anchor, so a vertex on a flat region moves only across it, one on a
//! crease only across the crease, and one at a corner of three planes lands on their
//! intersection. The move is clamped to [`MOVE_LIMIT`] times the shortest output edge at the
//! vertex, and it is made only where every output triangle around the vertex stays
//! non-degenerate and facing the surface it replaces (the validator's tests) *and* the local
//! deviation falls: the largest of the distances from samples of the vertex's output triangles
//! to the input (a BVH) and from the input vertices of its cell to those triangles. Otherwise
//! half the move is tried, then a quarter, then none. Vertices are placed one after the other
//! in anchor order, [`PASSES`] times (deterministic), each against its neighbours' current
//! positions. The measure is local: the global Hausdorff distance can still rise a little
//! where the worst point lies in a neighbouring cell (4 of 42 bench configurations, at most
//! +8 %; bench/RESULTS.md, "Faithful meshing").
//!
//! Cost: O(F) for the quadrics; per pass, O(V · fan) BVH queries for the moves (about 25 µs
//! per output vertex here: several times the rest of the meshing at the defaults).

use super::deviation::samples;
use super::Mesher;
use crate::eval::distance::TriangleQuery;
use crate::geometry::{self, Vec3};
use crate::meshing::surface::NONE;
use crate::meshing::validate::{face_state, FaceState};
use nalgebra::{Matrix3, SymmetricEigen};
use thiserror::Error;

/// Where the output vertices go.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Placement {
    /// At the anchors: the average of the projections of the anchor's input vertex onto its
    /// proxies (paper §4), or the input vertex itself where the refinement pinned it.
    #[default]
    Anchors,
    /// From the anchors to the minimum of the quadric of the input faces each output vertex
    /// stands for, within the bounds the module documentation gives.
    Quadric,
}

impl Placement {
    /// The placement's name: `"anchors"` or `"quadric"`.
    pub fn name(self) -> &'static str {
        match self {
            Placement::Anchors => "anchors",
            Placement::Quadric => "quadric",
        }
    }
}

/// The error of parsing an unknown placement name.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("unknown placement {0:?}: expected \"anchors\" or \"quadric\"")]
pub struct UnknownPlacement(pub String);

impl std::str::FromStr for Placement {
    type Err = UnknownPlacement;

    /// `"anchors"` or `"quadric"` (case-insensitive).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "anchors" => Ok(Placement::Anchors),
            "quadric" => Ok(Placement::Quadric),
            _ => Err(UnknownPlacement(s.to_string())),
        }
    }
}

/// Eigen-directions of a quadric with an eigenvalue below this fraction of its largest are
/// left at the anchor.
pub const RANK_RATIO: f64 = 0.02;

/// Passes over the vertices.
pub const PASSES: usize = 2;

/// Largest move, as a fraction of the shortest output edge at the vertex.
pub const MOVE_LIMIT: f64 = 0.25;

/// Sum of area-weighted plane quadrics `Σ w (n·x − d)²`: `a = Σ w n nᵀ` (upper triangle, row
/// by row: xx, xy, xz, yy, yz, zz), `b = Σ w d n`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Quadric {
    a: [f64; 6],
    b: Vec3,
}

impl Quadric {
    /// Adds the plane through `p` with unit normal `n`, weight `w`.
    pub fn add_plane(&mut self, p: Vec3, n: Vec3, w: f64) {
        let d = geometry::dot(n, p);
        let a = &mut self.a;
        a[0] += w * n[0] * n[0];
        a[1] += w * n[0] * n[1];
        a[2] += w * n[0] * n[2];
        a[3] += w * n[1] * n[1];
        a[4] += w * n[1] * n[2];
        a[5] += w * n[2] * n[2];
        self.b = geometry::add(self.b, geometry::scale(n, w * d));
    }

    /// The minimiser nearest `x0`: `x0` plus the least-squares step in the eigen-directions
    /// whose eigenvalue is at least [`RANK_RATIO`] of the largest (`x0` for an empty quadric).
    pub fn minimiser(&self, x0: Vec3) -> Vec3 {
        let a = &self.a;
        let m = Matrix3::new(a[0], a[1], a[2], a[1], a[3], a[4], a[2], a[4], a[5]);
        let eig = SymmetricEigen::new(m);
        let top = eig.eigenvalues.iter().copied().fold(0.0, f64::max);
        if !(top.is_finite() && top > 0.0) {
            return x0;
        }
        // residual of the normal equations at x0: b − A x0
        let ax = [
            a[0] * x0[0] + a[1] * x0[1] + a[2] * x0[2],
            a[1] * x0[0] + a[3] * x0[1] + a[4] * x0[2],
            a[2] * x0[0] + a[4] * x0[1] + a[5] * x0[2],
        ];
        let r = geometry::sub(self.b, ax);
        let mut x = x0;
        for i in 0..3 {
            let l = eig.eigenvalues[i];
            if l < RANK_RATIO * top {
                continue;
            }
            let c = eig.eigenvectors.column(i);
            let u = [c[0], c[1], c[2]];
            x = geometry::add(x, geometry::scale(u, geometry::dot(u, r) / l));
        }
        if x.iter().all(|c| c.is_finite()) {
            x
        } else {
            x0
        }
    }
}

impl Mesher<'_> {
    /// Moves the output vertices as `placement` says (nothing for [`Placement::Anchors`]).
    /// Returns how many vertices moved.
    pub fn place_vertices(&mut self, placement: Placement) -> usize {
        if placement == Placement::Anchors {
            return 0;
        }
        let surf = self.surf;
        let color = &self.coloring.color;
        let na = self.anchors.pos.len();

        // quadrics: every input face to the anchors of its corners' cells
        let mut quadric = vec![Quadric::default(); na];
        for f in 0..surf.patch.len() {
            if surf.patch[f] == NONE || !surf.face_ok[f] {
                continue;
            }
            let cv = [0, 1, 2].map(|i| surf.cv[3 * f + i]);
            let q = cv.map(|v| surf.pos[v as usize]);
            let area = geometry::triangle_area_vector(q[0], q[1], q[2]);
            let w = geometry::norm(area);
            let Some(n) = geometry::normalize(area) else {
                continue;
            };
            let cells = cv.map(|v| color[v as usize]);
            for (i, &c) in cells.iter().enumerate() {
                if c != NONE && (c as usize) < na && !cells[..i].contains(&c) {
                    quadric[c as usize].add_plane(q[0], n, w);
                }
            }
        }

        // the output triangles around every anchor: (patch, triangle)
        let mut off = vec![0u32; na + 1];
        for t in self.tris.iter().flatten() {
            for &a in t {
                off[a as usize + 1] += 1;
            }
        }
        for i in 0..na {
            off[i + 1] += off[i];
        }
        let mut at = off.clone();
        let mut fan = vec![(0u32, 0u32); off[na] as usize];
        for (p, ts) in self.tris.iter().enumerate() {
            for (i, t) in ts.iter().enumerate() {
                for &a in t {
                    fan[at[a as usize] as usize] = (p as u32, i as u32);
                    at[a as usize] += 1;
                }
            }
        }

        // the input vertices of every anchor's cell
        let nv = surf.num_vertices();
        let mut coff = vec![0u32; na + 1];
        for &c in &color[..nv] {
            if c != NONE && (c as usize) < na {
                coff[c as usize + 1] += 1;
            }
        }
        for i in 0..na {
            coff[i + 1] += coff[i];
        }
        let mut cat = coff.clone();
        let mut cell = vec![0u32; coff[na] as usize];
        for (v, &c) in color[..nv].iter().enumerate() {
            if c != NONE && (c as usize) < na {
                cell[cat[c as usize] as usize] = v as u32;
                cat[c as usize] += 1;
            }
        }
        let input = self.input_bvh();

        // one vertex after the other, each move checked against its triangles and kept only
        // where it lowers the local deviation
        let mut pos = self.anchors.pos.clone();
        let mut moved = 0;
        for a in (0..PASSES).flat_map(|_| 0..na) {
            let around = &fan[off[a] as usize..off[a + 1] as usize];
            if around.is_empty() {
                continue;
            }
            let x0 = pos[a];
            let mut shortest = f64::INFINITY;
            for &(p, i) in around {
                for &b in &self.tris[p as usize][i as usize] {
                    if b as usize != a {
                        shortest = shortest.min(geometry::distance(x0, pos[b as usize]));
                    }
                }
            }
            let target = quadric[a].minimiser(x0);
            let mut step = geometry::sub(target, x0);
            let len = geometry::norm(step);
            if !(len > 0.0 && shortest.is_finite()) {
                continue;
            }
            let limit = MOVE_LIMIT * shortest;
            if len > limit {
                step = geometry::scale(step, limit / len);
            }
            let corners = |x: Vec3, p: u32, i: u32| {
                self.tris[p as usize][i as usize].map(|b| {
                    if b as usize == a {
                        x
                    } else {
                        pos[b as usize]
                    }
                })
            };
            // the largest local deviation with the vertex at x: the fan's samples against the
            // input, the cell's input vertices against the fan
            let cell_of = &cell[coff[a] as usize..coff[a + 1] as usize];
            let deviation = |x: Vec3| -> f64 {
                let mut worst: f64 = 0.0;
                let mut fan_q = Vec::with_capacity(around.len());
                for &(p, i) in around {
                    let q = corners(x, p, i);
                    let hint = self.dual[p as usize]
                        .get(i as usize)
                        .copied()
                        .filter(|&f| f != NONE);
                    for s in samples(q, f64::INFINITY, false) {
                        // no nearer than the worst so far: the first face within it will do
                        worst = worst.max(input.closest_or_within(s, hint, worst).distance2);
                    }
                    fan_q.push(TriangleQuery::new(q[0], q[1], q[2]));
                }
                for &v in cell_of {
                    let y = surf.pos[v as usize];
                    let d = fan_q
                        .iter()
                        .map(|t| t.distance2(y))
                        .fold(f64::INFINITY, f64::min);
                    worst = worst.max(d);
                }
                worst
            };
            let mut before: Option<f64> = None;
            for _ in 0..3 {
                let x = geometry::add(x0, step);
                let valid = around.iter().all(|&(p, i)| {
                    face_state(&corners(x, p, i), Some(self.refs[p as usize][i as usize]))
                        == FaceState::Ok
                });
                if valid {
                    let b = *before.get_or_insert_with(|| deviation(x0));
                    if deviation(x) < b {
                        pos[a] = x;
                        moved += 1;
                        break;
                    }
                }
                step = geometry::scale(step, 0.5);
            }
        }
        for (a, &x) in pos.iter().enumerate() {
            if x != self.anchors.pos[a] {
                let v = self.anchors.cv[a] as usize;
                self.anchors.shift[a] = geometry::distance(surf.pos[v], x);
            }
        }
        self.anchors.pos = pos;
        moved
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A vertex on three orthogonal planes lands on their intersection, whatever its start.
    #[test]
    fn three_orthogonal_planes_meet_at_their_corner() {
        let mut q = Quadric::default();
        q.add_plane([1.0, 5.0, -2.0], [1.0, 0.0, 0.0], 2.0);
        q.add_plane([3.0, 2.0, 7.0], [0.0, 1.0, 0.0], 0.5);
        q.add_plane([0.0, 0.0, 3.0], [0.0, 0.0, 1.0], 1.0);
        let x = q.minimiser([0.9, 2.2, 2.7]);
        for (got, want) in x.iter().zip([1.0, 2.0, 3.0]) {
            assert!((got - want).abs() < 1e-12, "{x:?}");
        }
    }

    /// On one plane a vertex moves only across it (its projection); on a crease of two planes
    /// only across the crease (onto the line, the component along it kept).
    #[test]
    fn flat_and_crease_move_only_across() {
        let mut q = Quadric::default();
        q.add_plane([0.0, 0.0, 1.0], [0.0, 0.0, 1.0], 3.0);
        assert_eq!(q.minimiser([0.3, -0.4, 1.25]), [0.3, -0.4, 1.0]);
        q.add_plane([2.0, 0.0, 0.0], [1.0, 0.0, 0.0], 1.0);
        let x = q.minimiser([1.5, 0.7, 0.5]);
        for (got, want) in x.iter().zip([2.0, 0.7, 1.0]) {
            assert!((got - want).abs() < 1e-12, "{x:?}");
        }
    }

    /// An empty quadric (no face) and a nearly rank-deficient direction leave the vertex there.
    #[test]
    fn empty_or_weak_directions_stay_at_the_anchor() {
        assert_eq!(
            Quadric::default().minimiser([1.0, 2.0, 3.0]),
            [1.0, 2.0, 3.0]
        );
        let mut q = Quadric::default();
        q.add_plane([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 1.0);
        // a second plane tilted by 1°: its in-plane component is below the rank ratio
        let t = 1f64.to_radians();
        q.add_plane([0.0, 0.0, 0.0], [t.sin(), 0.0, t.cos()], 1.0);
        let x = q.minimiser([0.5, 0.0, 0.0]);
        // (the strong direction is the mean normal, tilted by half a degree: a step of
        // 0.004 along it moves x by 4e-5; the 0.5 along the weak direction stays)
        assert!((x[0] - 0.5).abs() < 1e-4 && x[2].abs() < 1e-2, "{x:?}");
    }
}
