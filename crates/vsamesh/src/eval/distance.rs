//! Exact closest point on a triangle and on a segment.
//!
//! Reference: C. Ericson, *Real-Time Collision Detection* (2005), §5.1.5 "Closest Point on
//! Triangle to Point": classify the query against the Voronoi regions of the three vertices,
//! the three edges and the face, using only dot products, and project onto the one it lies in.
//!
//! Robustness: the face branch divides by the Gram determinant `|ab|²|ac|² − (ab·ac)²`, which
//! vanishes for zero-area triangles (repeated or collinear corners) and loses all precision for
//! needles. Below a relative threshold the triangle is treated as the union of its three edges,
//! which is what it is geometrically; the threshold (`sin²θ ≤ 1e-12` at corner `a`) keeps the
//! face branch's barycentric error (≈ ε / sin²θ) under 1e-4 of the triangle size while the
//! fallback's error (at most the needle's width, `sinθ · |ac|`) stays under 1e-6 of it.

use crate::geometry::{self, Vec3};

/// Relative Gram-determinant threshold below which a triangle counts as degenerate.
const DEGENERATE_SIN2: f64 = 1e-12;

/// Closest point to `p` on the segment `[a, b]` (a point when `a == b`).
#[inline]
pub fn closest_point_on_segment(p: Vec3, a: Vec3, b: Vec3) -> Vec3 {
    let ab = geometry::sub(b, a);
    let len2 = geometry::norm2(ab);
    if len2 <= 0.0 {
        return a;
    }
    let t = (geometry::dot(geometry::sub(p, a), ab) / len2).clamp(0.0, 1.0);
    geometry::add(a, geometry::scale(ab, t))
}

/// Closest point to `p` on the closed triangle `(a, b, c)`, exact up to rounding for every
/// input, including zero-area triangles (then the closest point on their edges).
#[inline]
pub fn closest_point_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    TriangleQuery::new(a, b, c).closest(p)
}

/// A triangle prepared for many closest-point queries: what
/// [`closest_point_on_triangle`] computes from the triangle alone, computed once (the results
/// are the same, bit for bit).
#[derive(Debug, Clone, Copy)]
pub struct TriangleQuery {
    a: Vec3,
    b: Vec3,
    c: Vec3,
    ab: Vec3,
    ac: Vec3,
    /// Whether the Gram determinant is large enough for the face branch.
    proper: bool,
}

impl TriangleQuery {
    /// Prepares the triangle `(a, b, c)`.
    #[inline]
    pub fn new(a: Vec3, b: Vec3, c: Vec3) -> Self {
        let ab = geometry::sub(b, a);
        let ac = geometry::sub(c, a);
        let ab2 = geometry::norm2(ab);
        let ac2 = geometry::norm2(ac);
        let abac = geometry::dot(ab, ac);
        let gram = ab2 * ac2 - abac * abac;
        // written so that a NaN (overflowing coordinates) also takes the fallback
        let proper = gram > DEGENERATE_SIN2 * ab2 * ac2;
        Self {
            a,
            b,
            c,
            ab,
            ac,
            proper,
        }
    }

    /// Squared distance from `p` to the triangle.
    #[inline]
    pub fn distance2(&self, p: Vec3) -> f64 {
        geometry::norm2(geometry::sub(p, self.closest(p)))
    }

    /// Closest point to `p` on the triangle ([`closest_point_on_triangle`]).
    #[inline]
    pub fn closest(&self, p: Vec3) -> Vec3 {
        let Self {
            a,
            b,
            c,
            ab,
            ac,
            proper,
        } = *self;
        if !proper {
            return closest_on_edges(p, a, b, c);
        }
        // vertex region a
        let ap = geometry::sub(p, a);
        let d1 = geometry::dot(ab, ap);
        let d2 = geometry::dot(ac, ap);
        if d1 <= 0.0 && d2 <= 0.0 {
            return a;
        }
        // vertex region b
        let bp = geometry::sub(p, b);
        let d3 = geometry::dot(ab, bp);
        let d4 = geometry::dot(ac, bp);
        if d3 >= 0.0 && d4 <= d3 {
            return b;
        }
        // edge region ab (d1 - d3 = |ab|² > 0 here)
        let vc = d1 * d4 - d3 * d2;
        if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
            let v = d1 / (d1 - d3);
            return geometry::add(a, geometry::scale(ab, v));
        }
        // vertex region c
        let cp = geometry::sub(p, c);
        let d5 = geometry::dot(ab, cp);
        let d6 = geometry::dot(ac, cp);
        if d6 >= 0.0 && d5 <= d6 {
            return c;
        }
        // edge region ac (d2 - d6 = |ac|² > 0 here)
        let vb = d5 * d2 - d1 * d6;
        if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
            let w = d2 / (d2 - d6);
            return geometry::add(a, geometry::scale(ac, w));
        }
        // edge region bc ((d4 - d3) + (d5 - d6) = |bc|² > 0 here)
        let va = d3 * d6 - d5 * d4;
        if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
            let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
            return geometry::add(b, geometry::scale(geometry::sub(c, b), w));
        }
        // face region: va + vb + vc equals the Gram determinant, bounded away from zero above
        let denom = 1.0 / (va + vb + vc);
        let v = vb * denom;
        let w = vc * denom;
        geometry::add(
            a,
            geometry::add(geometry::scale(ab, v), geometry::scale(ac, w)),
        )
    }
}

/// Squared distance from `p` to the closed triangle `(a, b, c)`.
#[inline]
pub fn point_triangle_distance2(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> f64 {
    geometry::norm2(geometry::sub(p, closest_point_on_triangle(p, a, b, c)))
}

/// Closest point on the three edges of a (degenerate) triangle.
fn closest_on_edges(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    let mut best = closest_point_on_segment(p, a, b);
    let mut best_d2 = geometry::norm2(geometry::sub(p, best));
    for (s, t) in [(b, c), (c, a)] {
        let q = closest_point_on_segment(p, s, t);
        let d2 = geometry::norm2(geometry::sub(p, q));
        if d2 < best_d2 {
            best = q;
            best_d2 = d2;
        }
    }
    best
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn d(p: Vec3, t: [Vec3; 3]) -> f64 {
        point_triangle_distance2(p, t[0], t[1], t[2]).sqrt()
    }

    #[test]
    fn regions_of_the_unit_triangle() {
        let t = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        // face
        assert!((d([0.25, 0.25, 2.0], t) - 2.0).abs() < 1e-15);
        // vertices
        assert!((d([-1.0, -1.0, 0.0], t) - 2f64.sqrt()).abs() < 1e-15);
        assert!((d([2.0, 0.0, 0.0], t) - 1.0).abs() < 1e-15);
        assert!((d([0.0, 4.0, 4.0], t) - 5.0).abs() < 1e-15);
        // edges
        assert!((d([0.5, -1.0, 0.0], t) - 1.0).abs() < 1e-15);
        assert!((d([-1.0, 0.5, 0.0], t) - 1.0).abs() < 1e-15);
        assert!((d([1.0, 1.0, 0.0], t) - 0.5f64.sqrt()).abs() < 1e-15);
        // on the triangle
        assert!(d([0.2, 0.3, 0.0], t) < 1e-15);
    }

    #[test]
    fn zero_area_triangles_are_their_edges() {
        // repeated corner: a segment
        let t = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        assert!((d([1.0, 1.0, 0.0], t) - 1.0).abs() < 1e-15);
        assert!((d([3.0, 0.0, 0.0], t) - 1.0).abs() < 1e-15);
        // collinear corners
        let t = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [3.0, 0.0, 0.0]];
        assert!((d([2.0, 0.0, 2.0], t) - 2.0).abs() < 1e-15);
        // a point
        let t = [[1.0, 1.0, 1.0]; 3];
        assert!((d([1.0, 1.0, 4.0], t) - 3.0).abs() < 1e-15);
    }
}
