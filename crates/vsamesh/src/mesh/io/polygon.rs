//! Triangulation of the polygons read from files: a fan when the polygon is convex, ear
//! clipping (Meisters 1975, "Polygons have ears"; the vertex walk of Eberly, "Triangulation by
//! ear clipping", 2002) when it is not.
//!
//! Each polygon is projected onto the coordinate plane most orthogonal to its Newell normal
//! (Newell's method, see Sutherland, Sproull & Schumacker 1974), oriented so it winds
//! counter-clockwise; triangles keep the polygon's vertex order, hence its orientation. A
//! polygon is convex when every turn is non-negative and the turns add up to one full turn.
//!
//! Cost: O(n) for convex polygons, O(n²) point-in-triangle tests for ear clipping on typical
//! polygons. Non-simple, non-planar or degenerate polygons still yield exactly `n − 2`
//! triangles: when a full walk finds no ear, the current vertex is clipped anyway, and a work
//! budget (8 n² tests, about 5× what simple polygons need, and 2²⁶ per file) turns the rest into a fan, so hostile input
//! cannot make this quadratic-times-linear.

use crate::geometry::Vec3;

/// Total ear-test budget of one [`Triangulator`], beyond which non-convex polygons are fanned.
const TOTAL_BUDGET: u64 = 1 << 26;

/// Reusable scratch space for triangulating many polygons without allocating per polygon.
#[derive(Debug)]
pub struct Triangulator {
    pts: Vec<[f64; 2]>,
    prev: Vec<usize>,
    next: Vec<usize>,
    budget: u64,
}

impl Default for Triangulator {
    fn default() -> Self {
        Self::new()
    }
}

impl Triangulator {
    /// A triangulator with empty scratch space and a fresh budget.
    pub fn new() -> Self {
        Self {
            pts: Vec::new(),
            prev: Vec::new(),
            next: Vec::new(),
            budget: TOTAL_BUDGET,
        }
    }

    /// Appends `poly.len() − 2` triangles covering polygon `poly` (indices into `positions`,
    /// all in range, at least 3) to `out`.
    pub fn triangulate(&mut self, positions: &[Vec3], poly: &[u32], out: &mut Vec<[u32; 3]>) {
        let n = poly.len();
        if n < 3 {
            return;
        }
        if n == 3 {
            out.push([poly[0], poly[1], poly[2]]);
            return;
        }
        if !self.project(positions, poly) || self.is_convex() {
            fan(poly, out);
            return;
        }
        self.ear_clip(poly, out);
    }

    /// Projects the polygon to 2D, counter-clockwise. `false` when it has no normal (all
    /// points collinear or coincident), in which case any fan is as good as another.
    fn project(&mut self, positions: &[Vec3], poly: &[u32]) -> bool {
        let mut normal = [0.0; 3];
        let mut prev = positions[poly[poly.len() - 1] as usize];
        for &v in poly {
            let p = positions[v as usize];
            normal[0] += (prev[1] - p[1]) * (prev[2] + p[2]);
            normal[1] += (prev[2] - p[2]) * (prev[0] + p[0]);
            normal[2] += (prev[0] - p[0]) * (prev[1] + p[1]);
            prev = p;
        }
        let axis = (0..3)
            .max_by(|&a, &b| normal[a].abs().total_cmp(&normal[b].abs()))
            .unwrap_or(2);
        if normal[axis] == 0.0 || !normal[axis].is_finite() {
            return false;
        }
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        let flip = normal[axis] < 0.0;
        self.pts.clear();
        self.pts.extend(poly.iter().map(|&i| {
            let p = positions[i as usize];
            if flip {
                [p[v], p[u]]
            } else {
                [p[u], p[v]]
            }
        }));
        true
    }

    /// Every turn left or straight, and one full turn in total (rules out pentagrams).
    fn is_convex(&self) -> bool {
        let n = self.pts.len();
        let mut total = 0.0;
        for i in 0..n {
            let a = self.pts[(i + n - 1) % n];
            let b = self.pts[i];
            let c = self.pts[(i + 1) % n];
            let e1 = [b[0] - a[0], b[1] - a[1]];
            let e2 = [c[0] - b[0], c[1] - b[1]];
            let cross = e1[0] * e2[1] - e1[1] * e2[0];
            let dot = e1[0] * e2[0] + e1[1] * e2[1];
            let scale = (e1[0].hypot(e1[1])) * (e2[0].hypot(e2[1]));
            if cross < -1e-12 * scale {
                return false;
            }
            total += cross.atan2(dot);
        }
        (total - std::f64::consts::TAU).abs() < 1e-6
    }

    fn ear_clip(&mut self, poly: &[u32], out: &mut Vec<[u32; 3]>) {
        let n = poly.len();
        self.prev.clear();
        self.prev.extend((0..n).map(|i| (i + n - 1) % n));
        self.next.clear();
        self.next.extend((0..n).map(|i| (i + 1) % n));
        let n64 = n as u64;
        let mut budget = n64.saturating_mul(n64).saturating_mul(8).min(self.budget);
        let mut remaining = n;
        let mut i = 0;
        let mut walked = 0;
        while remaining > 3 {
            let (p, q) = (self.prev[i], self.next[i]);
            let cost = remaining as u64;
            if budget < cost {
                break;
            }
            budget -= cost;
            self.budget = self.budget.saturating_sub(cost);
            if walked >= remaining || self.is_ear(p, i, q) {
                // a full walk without an ear means the polygon is not simple: clip anyway
                out.push([poly[p], poly[i], poly[q]]);
                self.next[p] = q;
                self.prev[q] = p;
                remaining -= 1;
                walked = 0;
                i = q;
            } else {
                walked += 1;
                i = q;
            }
        }
        // the last triangle, or the fan of what is left once the budget is spent
        let start = i;
        let mut a = self.next[start];
        for _ in 0..remaining - 2 {
            let b = self.next[a];
            out.push([poly[start], poly[a], poly[b]]);
            a = b;
        }
    }

    /// Whether `(p, i, q)` is a strictly convex corner with no other remaining vertex inside
    /// or on it (vertices at the same position as a corner do not count).
    fn is_ear(&self, p: usize, i: usize, q: usize) -> bool {
        let (a, b, c) = (self.pts[p], self.pts[i], self.pts[q]);
        if orient(a, b, c) <= 0.0 {
            return false;
        }
        let mut j = self.next[q];
        while j != p {
            let x = self.pts[j];
            if x != a && x != b && x != c && inside(a, b, c, x) {
                return false;
            }
            j = self.next[j];
        }
        true
    }
}

fn fan(poly: &[u32], out: &mut Vec<[u32; 3]>) {
    for j in 1..poly.len() - 1 {
        out.push([poly[0], poly[j], poly[j + 1]]);
    }
}

#[inline]
fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// `x` inside or on the counter-clockwise triangle `abc`.
#[inline]
fn inside(a: [f64; 2], b: [f64; 2], c: [f64; 2], x: [f64; 2]) -> bool {
    orient(a, b, x) >= 0.0 && orient(b, c, x) >= 0.0 && orient(c, a, x) >= 0.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry;

    /// Sum of the triangles' areas: for a simple planar polygon, the polygon's area.
    fn triangles_area(positions: &[Vec3], tris: &[[u32; 3]]) -> f64 {
        tris.iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| positions[v as usize]);
                geometry::norm(geometry::triangle_area_vector(a, b, c))
            })
            .sum()
    }

    fn run(points: &[[f64; 2]]) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let pos: Vec<Vec3> = points.iter().map(|p| [p[0], p[1], 0.0]).collect();
        let poly: Vec<u32> = (0..pos.len() as u32).collect();
        let mut out = Vec::new();
        Triangulator::new().triangulate(&pos, &poly, &mut out);
        (pos, out)
    }

    fn shoelace(points: &[[f64; 2]]) -> f64 {
        let n = points.len();
        (0..n)
            .map(|i| {
                let (a, b) = (points[i], points[(i + 1) % n]);
                a[0] * b[1] - a[1] * b[0]
            })
            .sum::<f64>()
            / 2.0
    }

    fn assert_valid(points: &[[f64; 2]]) {
        let (pos, tris) = run(points);
        assert_eq!(tris.len(), points.len() - 2);
        let area = triangles_area(&pos, &tris);
        assert!(
            (area - shoelace(points).abs()).abs() < 1e-9,
            "area {area} vs {}",
            shoelace(points)
        );
        // same orientation as the polygon: every triangle's z normal has the polygon's sign
        let sign = shoelace(points).signum();
        for t in &tris {
            let [a, b, c] = t.map(|v| pos[v as usize]);
            let z = geometry::triangle_area_vector(a, b, c)[2];
            assert!(z * sign >= 0.0, "flipped triangle {t:?}");
        }
    }

    #[test]
    fn convex_polygons_are_fans() {
        let (_, tris) = run(&[[0., 0.], [1., 0.], [1., 1.], [0., 1.]]);
        assert_eq!(tris, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn non_convex_quad_cuts_at_the_reflex_vertex() {
        // reflex vertex 0: the fan from 0 would be wrong; ear clipping must use diagonal 0-2
        assert_valid(&[[0.5, 0.3], [0., 0.], [0.5, 1.], [1., 0.]]);
        assert_valid(&[[0., 0.], [2., 0.], [2., 2.], [1., 0.5], [0., 2.]]);
    }

    #[test]
    fn comb_and_spiral_cover_their_area() {
        let mut comb = vec![[0., 0.], [7., 0.]];
        for k in (0..7).rev() {
            let x = k as f64;
            comb.push([x + 1.0, 3.0]);
            comb.push([x + 0.5, 1.0]);
        }
        comb.push([0., 3.]);
        assert_valid(&comb);
        let rev: Vec<_> = comb.iter().rev().copied().collect();
        assert_valid(&rev);
        // an L shape in 3D, tilted
        let pos: Vec<Vec3> = [[0., 0.], [2., 0.], [2., 1.], [1., 1.], [1., 2.], [0., 2.]]
            .iter()
            .map(|p| [p[0], p[1] * 0.6, p[1] * 0.8])
            .collect();
        let mut out = Vec::new();
        Triangulator::new().triangulate(&pos, &[0, 1, 2, 3, 4, 5], &mut out);
        assert!((triangles_area(&pos, &out) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn degenerate_polygons_still_give_n_minus_2_triangles() {
        // collinear, coincident, repeated and self-intersecting (bow tie, pentagram)
        for pts in [
            vec![[0., 0.], [1., 0.], [2., 0.], [3., 0.]],
            vec![[0., 0.]; 5],
            vec![[0., 0.], [1., 0.], [1., 0.], [1., 1.], [0., 1.]],
            vec![[0., 0.], [1., 1.], [1., 0.], [0., 1.]],
            vec![
                [0., 1.],
                [0.59, -0.81],
                [-0.95, 0.31],
                [0.95, 0.31],
                [-0.59, -0.81],
            ],
        ] {
            let (_, tris) = run(&pts);
            assert_eq!(tris.len(), pts.len() - 2, "{pts:?}");
        }
    }

    #[test]
    fn big_combs_and_hostile_stars_stay_correct_and_bounded() {
        let teeth = 400;
        let mut comb = vec![[0., 0.], [teeth as f64, 0.]];
        for k in (0..teeth).rev() {
            comb.push([k as f64 + 1.0, 3.0]);
            comb.push([k as f64 + 0.5, 1.0]);
        }
        comb.push([0., 3.]);
        assert_valid(&comb);
        // a star polygon {1000/499}: every turn the same way, wildly self-intersecting
        let n = 1000;
        let star: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                let a = (i * 499 % n) as f64 * std::f64::consts::TAU / n as f64;
                [a.cos(), a.sin()]
            })
            .collect();
        let (_, tris) = run(&star);
        assert_eq!(tris.len(), n - 2);
    }
}
