//! The extent of a planar region of points: the convex hull of its points projected on its
//! proxy plane (A. M. Andrew, "Another efficient algorithm for convex hulls in two
//! dimensions", 1979: the monotone chain), as a 3D polygon in that plane.
//!
//! Convex, not concave: a concave hull (alpha shape) needs a length scale chosen per data set;
//! the convex one is parameter-free and exact. A region shaped like an L reports the L's
//! convex hull; its `area` then overestimates the region's (the per-point area weights sum to
//! the region's own area, see [`super::PointProxy::area`]).
//!
//! Cost: O(m log m) for a region of m points.

use crate::geometry::{self, Vec3};
use crate::metric::Plane;

/// Two unit vectors spanning the plane of unit normal `n`, `(u, v, n)` right-handed.
pub fn plane_basis(n: Vec3) -> (Vec3, Vec3) {
    // the axis least aligned with n gives a well-conditioned cross product
    let a = if n[0].abs() <= n[1].abs() && n[0].abs() <= n[2].abs() {
        [1.0, 0.0, 0.0]
    } else if n[1].abs() <= n[2].abs() {
        [0.0, 1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    let u = geometry::normalize(geometry::cross(a, n)).unwrap_or([1.0, 0.0, 0.0]);
    let v = geometry::cross(n, u);
    (u, v)
}

/// The convex hull of 2D points, counter-clockwise, without collinear points or repeats
/// (fewer than 3 vertices when the points are collinear or fewer than 3).
pub fn convex_hull_2d(points: &mut [[f64; 2]]) -> Vec<[f64; 2]> {
    if points.len() <= 1 {
        return points.to_vec();
    }
    points.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    // a left turn by less than rounding (relative to the two edges' lengths) is no turn: the
    // projections of collinear points are collinear to rounding only
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        let (u, v) = ([a[0] - o[0], a[1] - o[1]], [b[0] - o[0], b[1] - o[1]]);
        let c = u[0] * v[1] - u[1] * v[0];
        let scale = (u[0].abs() + u[1].abs()) * (v[0].abs() + v[1].abs());
        if c.abs() <= 1e-12 * scale {
            0.0
        } else {
            c
        }
    };
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(points.len().min(64) + 2);
    // lower chain, then upper chain
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(points.iter())
        } else {
            Box::new(points.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        // the chain's last point is the next chain's first
        hull.pop();
    }
    hull.dedup();
    if hull.len() >= 2 && hull.first() == hull.last() {
        hull.pop();
    }
    hull
}

/// The extent polygon of the points `ids` of `positions` on `plane`: the convex hull of their
/// projections, counter-clockwise seen from the side `plane.normal` points to, as 3D points on
/// the plane; and its area.
pub fn extent(positions: &[Vec3], ids: &[u32], plane: &Plane) -> (Vec<Vec3>, f64) {
    let (u, v) = plane_basis(plane.normal);
    let mut flat: Vec<[f64; 2]> = ids
        .iter()
        .map(|&i| {
            let d = geometry::sub(positions[i as usize], plane.point);
            [geometry::dot(d, u), geometry::dot(d, v)]
        })
        .collect();
    let hull = convex_hull_2d(&mut flat);
    let mut area = 0.0;
    for i in 0..hull.len() {
        let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
        area += a[0] * b[1] - a[1] * b[0];
    }
    let polygon = hull
        .iter()
        .map(|q| {
            geometry::add(
                plane.point,
                geometry::add(geometry::scale(u, q[0]), geometry::scale(v, q[1])),
            )
        })
        .collect();
    (polygon, 0.5 * area.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_a_grid_is_its_four_corners() {
        let mut pts = Vec::new();
        for i in 0..5 {
            for j in 0..4 {
                pts.push([i as f64, j as f64]);
            }
        }
        let hull = convex_hull_2d(&mut pts);
        assert_eq!(hull, vec![[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]]);
    }

    #[test]
    fn hull_of_degenerate_inputs() {
        assert!(convex_hull_2d(&mut []).is_empty());
        assert_eq!(convex_hull_2d(&mut [[1.0, 2.0]]), vec![[1.0, 2.0]]);
        let mut line = [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [0.5, 0.5]];
        assert_eq!(convex_hull_2d(&mut line), vec![[0.0, 0.0], [2.0, 2.0]]);
        let mut same = [[1.0, 1.0]; 4];
        assert_eq!(convex_hull_2d(&mut same), vec![[1.0, 1.0]]);
    }

    #[test]
    fn extent_of_a_tilted_square_is_the_square() {
        let n = geometry::normalize([1.0, 1.0, 1.0]).unwrap_or([0.0, 0.0, 1.0]);
        let (u, v) = plane_basis(n);
        let o = [3.0, -1.0, 2.0];
        let mut pts = Vec::new();
        for i in 0..=10 {
            for j in 0..=10 {
                let (a, b) = (i as f64 * 0.2, j as f64 * 0.2);
                pts.push(geometry::add(
                    o,
                    geometry::add(geometry::scale(u, a), geometry::scale(v, b)),
                ));
            }
        }
        let ids: Vec<u32> = (0..pts.len() as u32).collect();
        let plane = Plane {
            point: o,
            normal: n,
        };
        let (poly, area) = extent(&pts, &ids, &plane);
        assert_eq!(poly.len(), 4);
        assert!((area - 4.0).abs() < 1e-12, "{area}");
        // counter-clockwise about n
        let a = geometry::sub(poly[1], poly[0]);
        let b = geometry::sub(poly[2], poly[1]);
        assert!(geometry::dot(geometry::cross(a, b), n) > 0.0);
        for p in &poly {
            assert!(plane.signed_distance(*p).abs() < 1e-12);
        }
    }
}
