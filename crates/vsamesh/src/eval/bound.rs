//! A certified upper bound on the one-sided Hausdorff distance `sup_{x∈A} d(x, B)`, by branch
//! and bound over the triangles of A.
//!
//! Two bounds hold over a triangle `T = conv(p₀, p₁, p₂)` of A, given the distances `dᵢ` of
//! its corners to B:
//!
//! * Lipschitz: `d(·, B)` is 1-Lipschitz and every `x ∈ T` lies within `ρ` of a corner, `ρ` the
//!   radius of the smallest ball holding the corners (for `x = Σ λᵢ pᵢ` and that ball's center
//!   `c`, `Σ λᵢ |x − pᵢ|² = Σ λᵢ |pᵢ − c|² − |x − c|² ≤ ρ²`), so `d(x, B) ≤ max dᵢ + ρ`;
//! * convexity: for any face `g` of B, `d(·, B) ≤ d(·, g)`, which is convex (the distance to a
//!   convex set), so over `T` it is largest at a corner: `d(x, B) ≤ maxᵢ d(pᵢ, g)`. Exact when
//!   B is flat around T (parallel planes, a mesh against itself); `g` ranges over the faces
//!   closest to the corners and to T's centroid.
//!
//! A triangle whose bound exceeds the target is split into four at its edge midpoints (three
//! closest-point queries), level by level, until every bound is below the target or the budget
//! of splits is spent; the result is the largest bound left, at least the largest distance met.
//! Subdividing only where the bound is high is the scheme of M. Guthe, P. Borodin, R. Klein,
//! "Fast and accurate Hausdorff distance calculation between meshes" (2005) and of M. Tang,
//! M. Lee, Y. J. Kim, "Interactive Hausdorff distance computation for general polygonal models"
//! (2009); the convexity bound is what makes flat agreement cheap.
//!
//! Certified up to floating-point rounding of the distances (relative 1e-15 or so). Each level
//! is processed in parallel and collected in order, so the result does not depend on the
//! number of threads. Cost: `V + F` queries, then three per split.

use super::bvh::Bvh;
use crate::geometry::{self, Vec3};
use crate::mesh::TriMesh;
use rayon::prelude::*;

/// Triangles split per parallel batch (bounds the memory of one batch's children).
const SPLIT_CHUNK: usize = 1 << 15;

/// Result of [`upper_bound`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct UpperBound {
    /// A certified upper bound on `sup_{x∈A} d(x, B)`.
    pub value: f64,
    /// The largest distance met at a corner or midpoint (a lower bound).
    pub lower: f64,
    /// Triangles split.
    pub splits: usize,
    /// Whether every bound fell below the target within the budget.
    pub converged: bool,
}

/// A (sub)triangle of A with its corners' distances and closest faces of B, and the face of B
/// that gave its parent's convexity bound.
#[derive(Debug, Clone, Copy)]
struct Tri {
    p: [Vec3; 3],
    d: [f64; 3],
    g: [u32; 3],
    best: u32,
}

/// The bound of a triangle and the face of B attaining its convexity part.
fn bound(t: &Tri, to: &Bvh) -> (f64, u32) {
    let lipschitz = t.d[0].max(t.d[1]).max(t.d[2]) + enclosing_radius(t.p);
    let mut out = (lipschitz, t.best);
    for g in [t.best, t.g[0], t.g[1], t.g[2]] {
        let mut m = 0.0f64;
        for i in 0..3 {
            let d = if t.g[i] == g {
                t.d[i]
            } else {
                to.face_distance2(t.p[i], g).sqrt()
            };
            m = m.max(d);
            if m >= out.0 {
                break;
            }
        }
        if m < out.0 {
            out = (m, g);
        }
    }
    out
}

/// Radius of the smallest ball holding three points: half the longest side when the triangle
/// is right, obtuse or degenerate, else the circumradius.
fn enclosing_radius([a, b, c]: [Vec3; 3]) -> f64 {
    let ab = geometry::norm2(geometry::sub(b, a));
    let bc = geometry::norm2(geometry::sub(c, b));
    let ca = geometry::norm2(geometry::sub(a, c));
    let longest = ab.max(bc).max(ca);
    if 2.0 * longest >= ab + bc + ca {
        return 0.5 * longest.sqrt();
    }
    // R = |ab||bc||ca| / (4 area), 4 area = 2 |ab × ac|
    let twice_area = geometry::norm(geometry::cross(geometry::sub(b, a), geometry::sub(c, a)));
    let r = (ab * bc * ca).sqrt() / (2.0 * twice_area);
    // rounding near right angles: never below the half longest side, never infinite
    if r.is_finite() {
        r.max(0.5 * longest.sqrt())
    } else {
        0.5 * longest.sqrt()
    }
}

/// A certified upper bound on `sup_{x∈from} d(x, to)`, refined until it is at most
/// `max(target, (1 + tolerance) · lower)` (`lower` the largest distance met so far) or
/// `budget` triangles have been split.
pub(crate) fn upper_bound(
    from: &TriMesh,
    to: &Bvh,
    target: f64,
    tolerance: f64,
    budget: usize,
) -> UpperBound {
    let p = from.positions();
    // the corners: every vertex used by a face
    let mut used = vec![false; p.len()];
    for t in from.triangles() {
        for &v in t {
            used[v as usize] = true;
        }
    }
    let corner: Vec<(f64, u32)> = p
        .par_iter()
        .zip(used.par_iter())
        .map(|(&x, &u)| {
            if u {
                let q = to.closest(x, None);
                (q.distance2.sqrt(), q.face)
            } else {
                (0.0, 0)
            }
        })
        .collect();
    let mut lower = corner.iter().map(|c| c.0).fold(0.0, f64::max);
    let tris: Vec<(Tri, f64)> = from
        .triangles()
        .par_iter()
        .map(|t| {
            let pts = t.map(|v| p[v as usize]);
            let centroid = geometry::scale(
                geometry::add(pts[0], geometry::add(pts[1], pts[2])),
                1.0 / 3.0,
            );
            let c = to.closest(centroid, Some(corner[t[0] as usize].1));
            let mut tri = Tri {
                p: pts,
                d: t.map(|v| corner[v as usize].0),
                g: t.map(|v| corner[v as usize].1),
                best: c.face,
            };
            let (u, g) = bound(&tri, to);
            tri.best = g;
            (tri, u)
        })
        .collect();
    let mut settled = 0.0f64;
    let mut pending = Vec::new();
    let threshold = |lower: f64| target.max((1.0 + tolerance) * lower);
    for (t, u) in tris {
        if u > threshold(lower) {
            pending.push((t, u));
        } else {
            settled = settled.max(u);
        }
    }
    // level by level; a level is split only if the budget allows all of it, and at most as
    // many children are kept as the budget could still split (the others only count as open
    // bounds), so memory stays within about twice the budget
    let mut splits = 0usize;
    let mut open = 0.0f64;
    while !pending.is_empty() && splits + pending.len() <= budget {
        splits += pending.len();
        let room = budget - splits;
        let tau = threshold(lower);
        let mut next = Vec::new();
        for chunk in pending.chunks(SPLIT_CHUNK) {
            let children: Vec<([(Tri, f64); 4], f64)> =
                chunk.par_iter().map(|(t, _)| split(t, to)).collect();
            for (four, met) in children {
                lower = lower.max(met);
                for (t, u) in four {
                    if u <= tau {
                        settled = settled.max(u);
                    } else if next.len() < room {
                        next.push((t, u));
                    } else {
                        open = open.max(u);
                    }
                }
            }
        }
        pending = next;
        if open > 0.0 {
            break;
        }
    }
    let converged = pending.is_empty() && open == 0.0;
    let open = pending.iter().map(|x| x.1).fold(open, f64::max);
    UpperBound {
        value: settled.max(open).max(lower),
        lower,
        splits,
        converged,
    }
}

/// The four children of `t` at its edge midpoints, with their bounds, and the largest
/// distance at a midpoint.
fn split(t: &Tri, to: &Bvh) -> ([(Tri, f64); 4], f64) {
    let mid = |i: usize, j: usize, hint: u32| {
        let x = geometry::scale(geometry::add(t.p[i], t.p[j]), 0.5);
        let q = to.closest(x, Some(hint));
        (x, q.distance2.sqrt(), q.face)
    };
    let m = [mid(0, 1, t.g[0]), mid(1, 2, t.g[1]), mid(2, 0, t.g[2])];
    let corner = |i: usize| (t.p[i], t.d[i], t.g[i]);
    let make = |a: (Vec3, f64, u32), b: (Vec3, f64, u32), c: (Vec3, f64, u32)| {
        let mut child = Tri {
            p: [a.0, b.0, c.0],
            d: [a.1, b.1, c.1],
            g: [a.2, b.2, c.2],
            best: t.best,
        };
        let (u, g) = bound(&child, to);
        child.best = g;
        (child, u)
    };
    let four = [
        make(corner(0), m[0], m[2]),
        make(m[0], corner(1), m[1]),
        make(m[2], m[1], corner(2)),
        make(m[0], m[1], m[2]),
    ];
    (four, m[0].1.max(m[1].1).max(m[2].1))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::shapes;

    #[test]
    fn enclosing_radius_of_acute_obtuse_and_degenerate_triangles() {
        let s = 3f64.sqrt();
        let equilateral = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, s / 2.0, 0.0]];
        assert!((enclosing_radius(equilateral) - 1.0 / s).abs() < 1e-15);
        let obtuse = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.0, 0.1, 0.0]];
        assert_eq!(enclosing_radius(obtuse), 1.0);
        let flat = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [3.0, 0.0, 0.0]];
        assert_eq!(enclosing_radius(flat), 1.5);
        assert_eq!(enclosing_radius([[1.0; 3]; 3]), 0.0);
    }

    #[test]
    fn flat_agreement_is_bounded_exactly_or_after_a_few_splits() {
        let a = shapes::grid(5);
        let up = |n: usize| Bvh::new(&shapes::translated(&shapes::grid(n), [0.0, 0.0, 0.25]));
        // B's faces right over A's: every convexity bound is exact
        let r = upper_bound(&a, &up(5), 0.0, 1e-3, 1000);
        assert!(r.converged);
        assert_eq!(r.splits, 0);
        assert!((r.value - 0.25).abs() < 1e-15 && (r.lower - 0.25).abs() < 1e-15);
        // B's faces across A's: the triangles over B's edges are split until the overshoot
        // past an edge of B, δ, has sqrt(h² + δ²) ≤ (1 + 1e-3) h
        let r = upper_bound(&a, &up(7), 0.0, 1e-3, 100_000);
        assert!(r.converged && r.splits > 0, "{r:?}");
        assert!(r.value >= 0.25 && r.value <= 0.25 * (1.0 + 1e-3), "{r:?}");
        let itself = upper_bound(&a, &Bvh::new(&a), 0.0, 1e-3, 1000);
        assert_eq!((itself.value, itself.splits), (0.0, 0));
    }

    #[test]
    fn the_bound_is_above_a_dense_sampling_and_tightens_with_the_budget() {
        let a = shapes::icosphere(1);
        let b = Bvh::new(&shapes::icosphere(4));
        let dense = super::super::sampling::sample_surface(&a, 200_000, 1).unwrap();
        let sampled = dense
            .points
            .iter()
            .map(|&x| b.closest(x, None).distance2.sqrt())
            .fold(0.0, f64::max);
        let loose = upper_bound(&a, &b, 0.0, 0.01, 0);
        let tight = upper_bound(&a, &b, 0.0, 0.01, 1_000_000);
        assert!(!loose.converged && loose.splits == 0);
        // a budget that runs out within a level: still a bound, above the converged one
        let short = upper_bound(&a, &b, 0.0, 0.01, 50);
        assert!(!short.converged && short.splits <= 50, "{short:?}");
        assert!(short.value >= tight.value && short.value <= loose.value);
        assert!(tight.converged, "{tight:?}");
        assert!(loose.value >= tight.value);
        // the true supremum lies in [sampled, tight.value], and tight.value ≤ 1.01 lower
        assert!(
            tight.value >= sampled && tight.value <= 1.01 * tight.lower,
            "{tight:?}"
        );
        assert!(tight.lower <= tight.value);
    }
}
