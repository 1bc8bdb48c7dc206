//! Direct triangulation of a region's chord polygon in its proxy plane: the repair used where
//! the discrete construction fails (thin regions, colour patterns without a triangle, flipped
//! or duplicate triangles).
//!
//! Algorithm (ear clipping, in the style of Eberly's "Triangulation by Ear Clipping" and
//! mapbox/earcut, written here because the polygon needs our own vertex identities, forbidden
//! diagonals and acceptance rules):
//! 1. Project the anchors onto the plane of the proxy normal `N`. A triangle that is
//!    counter-clockwise in this projection has a 3D normal facing `N` (the projection of an
//!    area vector onto `N` is the signed projected area), so ear clipping cannot flip.
//! 2. Accept only a clean configuration: one counter-clockwise outer loop, clockwise holes
//!    inside it, no anchor used twice, no two chords crossing or touching.
//! 3. Bridge each hole (rightmost first) to the nearest visible outer vertex.
//! 4. Clip ears: a convex corner whose triangle contains no other polygon vertex and whose new
//!    diagonal is neither forbidden (used by another region) nor already present.
//!
//! Cost: O(n²) for the checks and the bridges, O(n²) typical (O(n³) worst) for the clipping,
//! with n the number of anchors on the region's loops.

use crate::geometry::{self, Vec3};
use crate::meshing::edge_key;
use crate::meshing::FastSet;

/// A point in the projection plane.
pub(crate) type P2 = [f64; 2];

#[inline]
fn orient(a: P2, b: P2, c: P2) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// An orthonormal basis `(u, v)` of the plane orthogonal to the unit vector `n`, with
/// `u × v = n`.
pub(crate) fn plane_basis(n: Vec3) -> (Vec3, Vec3) {
    let helper = if n[0].abs() < 0.6 {
        [1.0, 0.0, 0.0]
    } else if n[1].abs() < 0.6 {
        [0.0, 1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    let u = geometry::normalize(geometry::cross(helper, n)).unwrap_or([1.0, 0.0, 0.0]);
    let v = geometry::cross(n, u);
    (u, v)
}

/// Whether segments `ab` and `cd` intersect or touch (closed segments).
fn segments_meet(a: P2, b: P2, c: P2, d: P2) -> bool {
    let (d1, d2) = (orient(a, b, c), orient(a, b, d));
    let (d3, d4) = (orient(c, d, a), orient(c, d, b));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |p: P2, q: P2, r: P2, o: f64| {
        o == 0.0
            && r[0] >= p[0].min(q[0])
            && r[0] <= p[0].max(q[0])
            && r[1] >= p[1].min(q[1])
            && r[1] <= p[1].max(q[1])
    };
    on(a, b, c, d1) || on(a, b, d, d2) || on(c, d, a, d3) || on(c, d, b, d4)
}

/// Whether `p` lies inside or on the counter-clockwise triangle `abc`.
fn in_triangle(p: P2, a: P2, b: P2, c: P2) -> bool {
    orient(a, b, p) >= 0.0 && orient(b, c, p) >= 0.0 && orient(c, a, p) >= 0.0
}

/// Point in polygon (even–odd rule).
fn inside(p: P2, poly: &[P2]) -> bool {
    let mut c = false;
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p[0] < x {
                c = !c;
            }
        }
    }
    c
}

/// Triangulates the polygon whose loops (anchor ids, in the region's orientation) are given,
/// in the plane of `normal`; `forbidden(a, b)` rejects diagonals. Returns counter-clockwise
/// triangles of anchor ids, or why not: the configuration is not clean (step 2), a hole has
/// no bridge, or no ear can be found.
pub(crate) fn triangulate(
    loops: &[&[u32]],
    pos: &[Vec3],
    normal: Vec3,
    forbidden: &dyn Fn(u32, u32) -> bool,
) -> Result<Vec<[u32; 3]>, &'static str> {
    let (u, v) = plane_basis(normal);
    let to2 = |a: u32| {
        let p = pos[a as usize];
        [geometry::dot(p, u), geometry::dot(p, v)]
    };
    let pts: Vec<Vec<P2>> = loops
        .iter()
        .map(|l| l.iter().map(|&a| to2(a)).collect())
        .collect();
    let outer = clean_configuration(loops, &pts)?;

    // step 3: one polygon, holes bridged (rightmost hole first)
    let mut poly: Vec<(u32, P2)> = loops[outer]
        .iter()
        .copied()
        .zip(pts[outer].iter().copied())
        .collect();
    let mut holes: Vec<usize> = (0..loops.len()).filter(|&h| h != outer).collect();
    let rightmost = |h: usize| {
        (0..pts[h].len())
            .max_by(|&a, &b| pts[h][a][0].total_cmp(&pts[h][b][0]))
            .unwrap_or(0)
    };
    holes.sort_by(|&a, &b| pts[b][rightmost(b)][0].total_cmp(&pts[a][rightmost(a)][0]));
    let mut used: FastSet<u64> = loops
        .iter()
        .flat_map(|l| (0..l.len()).map(move |i| edge_key(l[i], l[(i + 1) % l.len()])))
        .collect();
    // holes touching the polygon at an anchor are spliced in there, in the corner's sector
    loop {
        let mut spliced_one = false;
        'holes: for (idx, &h) in holes.iter().enumerate() {
            let m = loops[h].len();
            for pi in 0..poly.len() {
                let Some(j) = loops[h].iter().position(|&a| a == poly[pi].0) else {
                    continue;
                };
                let n = poly.len();
                let (pp, pn) = (poly[(pi + n - 1) % n].1, poly[(pi + 1) % n].1);
                if !in_cone(pp, poly[pi].1, pn, pts[h][(j + 1) % m]) {
                    continue;
                }
                let mut spliced = Vec::with_capacity(n + m);
                spliced.extend_from_slice(&poly[..=pi]);
                for t in 1..=m {
                    let i = (j + t) % m;
                    spliced.push((loops[h][i], pts[h][i]));
                }
                spliced.extend_from_slice(&poly[pi + 1..]);
                poly = spliced;
                holes.remove(idx);
                spliced_one = true;
                break 'holes;
            }
        }
        if !spliced_one {
            break;
        }
    }
    for (hi, &h) in holes.iter().enumerate() {
        let r = rightmost(h);
        let hp = pts[h][r];
        let mut order: Vec<usize> = (0..poly.len()).collect();
        order.sort_by(|&a, &b| {
            let (pa, pb) = (poly[a].1, poly[b].1);
            norm2d(sub2(pa, hp)).total_cmp(&norm2d(sub2(pb, hp)))
        });
        let mut bridge = None;
        'candidates: for &o in &order {
            let (oi, op) = poly[o];
            if forbidden(oi, loops[h][r]) || used.contains(&edge_key(oi, loops[h][r])) {
                continue;
            }
            // inside the cone of the polygon corner at o
            let n = poly.len();
            let (pp, pn) = (poly[(o + n - 1) % n].1, poly[(o + 1) % n].1);
            if !in_cone(pp, op, pn, hp) {
                continue;
            }
            // crossing nothing: polygon so far, this hole, the holes still to bridge
            for i in 0..n {
                let (a, b) = (poly[i], poly[(i + 1) % n]);
                if a.0 == oi || b.0 == oi {
                    continue;
                }
                if segments_meet(op, hp, a.1, b.1) {
                    continue 'candidates;
                }
            }
            for &g in &holes[hi..] {
                let m = loops[g].len();
                for i in 0..m {
                    if g == h && (i == r || (i + 1) % m == r) {
                        continue;
                    }
                    if segments_meet(op, hp, pts[g][i], pts[g][(i + 1) % m]) {
                        continue 'candidates;
                    }
                }
            }
            bridge = Some(o);
            break;
        }
        let o = bridge.ok_or("no bridge")?;
        used.insert(edge_key(poly[o].0, loops[h][r]));
        let m = loops[h].len();
        let mut spliced = Vec::with_capacity(poly.len() + m + 2);
        spliced.extend_from_slice(&poly[..=o]);
        for t in 0..=m {
            let i = (r + t) % m;
            spliced.push((loops[h][i], pts[h][i]));
        }
        spliced.push(poly[o]);
        spliced.extend_from_slice(&poly[o + 1..]);
        poly = spliced;
    }

    // step 4: ear clipping on a doubly linked ring
    let n = poly.len();
    let mut nxt: Vec<usize> = (0..n).map(|i| (i + 1) % n).collect();
    let mut prv: Vec<usize> = (0..n).map(|i| (i + n - 1) % n).collect();
    let mut alive = vec![true; n];
    let mut remaining = n;
    let mut tris = Vec::with_capacity(n.saturating_sub(2));
    let mut cur = 0;
    let mut failures = 0;
    while remaining > 3 {
        let (p, q) = (prv[cur], nxt[cur]);
        if is_ear(&poly, &nxt, &alive, p, cur, q) && {
            let (a, b) = (poly[p].0, poly[q].0);
            a != b && !forbidden(a, b) && !used.contains(&edge_key(a, b))
        } {
            used.insert(edge_key(poly[p].0, poly[q].0));
            tris.push([poly[p].0, poly[cur].0, poly[q].0]);
            alive[cur] = false;
            nxt[p] = q;
            prv[q] = p;
            remaining -= 1;
            failures = 0;
            cur = q;
        } else {
            failures += 1;
            if failures > remaining {
                return Err("no ear");
            }
            cur = q;
        }
    }
    let (p, q) = (prv[cur], nxt[cur]);
    if orient(poly[p].1, poly[cur].1, poly[q].1) <= 0.0 {
        return Err("last ear");
    }
    tris.push([poly[p].0, poly[cur].0, poly[q].0]);
    Ok(tris)
}

/// Step 2: whether the loops (vertex ids `loops`, 2D points `pts`) form one counter-clockwise
/// outer loop with clockwise holes inside it, and no two edges cross or touch except edges
/// sharing a vertex id at that vertex (a vertex may repeat: loops touching at an anchor, or a
/// loop pinched there). Returns the outer loop's index.
/// O(n²).
pub(crate) fn clean_configuration(
    loops: &[&[u32]],
    pts: &[Vec<P2>],
) -> Result<usize, &'static str> {
    if loops.iter().any(|l| l.len() < 3) {
        return Err("short loop");
    }
    let area = |p: &[P2]| {
        let n = p.len();
        (0..n)
            .map(|i| p[i][0] * p[(i + 1) % n][1] - p[(i + 1) % n][0] * p[i][1])
            .sum::<f64>()
            / 2.0
    };
    let areas: Vec<f64> = pts.iter().map(|p| area(p)).collect();
    let outer = match areas.iter().filter(|&&a| a > 0.0).count() {
        1 => areas.iter().position(|&a| a > 0.0).unwrap_or(0),
        _ => return Err("outer loops"),
    };
    if !crossing_segments(loops, pts, true).is_empty() {
        return Err("crossing");
    }
    for (h, p) in pts.iter().enumerate() {
        if h != outer && !inside(p[0], &pts[outer]) {
            return Err("hole outside");
        }
    }
    Ok(outer)
}

/// Indices of the loop edges (numbered loop after loop) that cross or touch another edge, or
/// overlap an adjacent one; with `first_only`, stops at the first such pair. Edges sharing a
/// vertex id may meet at that vertex. A sweep over x: O(n log n + pairs overlapping in x).
pub(crate) fn crossing_segments(loops: &[&[u32]], pts: &[Vec<P2>], first_only: bool) -> Vec<usize> {
    let segs: Vec<(P2, P2, u32, u32)> = loops
        .iter()
        .zip(pts)
        .flat_map(|(l, p)| {
            let n = l.len();
            (0..n).map(move |i| (p[i], p[(i + 1) % n], l[i], l[(i + 1) % n]))
        })
        .collect();
    let mut order: Vec<usize> = (0..segs.len()).collect();
    let min_x = |s: &(P2, P2, u32, u32)| s.0[0].min(s.1[0]);
    let max_x = |s: &(P2, P2, u32, u32)| s.0[0].max(s.1[0]);
    order.sort_by(|&a, &b| min_x(&segs[a]).total_cmp(&min_x(&segs[b])));
    let mut out = Vec::new();
    for (k, &i) in order.iter().enumerate() {
        let (a, b, ia, ib) = segs[i];
        let reach = max_x(&segs[i]);
        for &j in &order[k + 1..] {
            if min_x(&segs[j]) > reach {
                break;
            }
            let (c, d, ic, id) = segs[j];
            let bad = if ia == ic || ia == id || ib == ic || ib == id {
                // adjacent edges may only meet at their common vertex
                let (p, q, r) = if ib == ic {
                    (a, b, d)
                } else if ia == id {
                    (c, a, b)
                } else {
                    continue;
                };
                orient(p, q, r) == 0.0 && geometry::dot(sub2(p, q), sub2(r, q)) > 0.0
            } else {
                segments_meet(a, b, c, d)
            };
            if bad {
                out.push(i);
                out.push(j);
                if first_only {
                    return out;
                }
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

#[inline]
fn sub2(a: P2, b: P2) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], 0.0]
}

#[inline]
fn norm2d(a: Vec3) -> f64 {
    a[0] * a[0] + a[1] * a[1]
}

/// Whether `p` lies strictly inside the interior angle at `o` of a counter-clockwise polygon
/// with neighbours `prev`, `next`.
fn in_cone(prev: P2, o: P2, next: P2, p: P2) -> bool {
    if orient(prev, o, next) >= 0.0 {
        // convex corner
        orient(o, next, p) > 0.0 && orient(prev, o, p) > 0.0
    } else {
        // reflex corner
        !(orient(o, next, p) <= 0.0 && orient(prev, o, p) <= 0.0)
    }
}

/// Whether corner `c` (between `p` and `q`) is an ear: strictly convex, and no other live
/// vertex with a different anchor id inside or on its triangle.
fn is_ear(poly: &[(u32, P2)], nxt: &[usize], alive: &[bool], p: usize, c: usize, q: usize) -> bool {
    let (a, b, d) = (poly[p].1, poly[c].1, poly[q].1);
    if orient(a, b, d) <= 0.0 {
        return false;
    }
    let ids = [poly[p].0, poly[c].0, poly[q].0];
    let mut i = nxt[q];
    while i != p {
        if alive[i] && !ids.contains(&poly[i].0) && in_triangle(poly[i].1, a, b, d) {
            return false;
        }
        i = nxt[i];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_with_hole() {
        let pos = vec![
            [0.0, 0.0, 0.0],
            [4.0, 0.0, 0.0],
            [4.0, 4.0, 0.0],
            [0.0, 4.0, 0.0],
            [1.0, 1.0, 0.0],
            [1.0, 3.0, 0.0],
            [3.0, 3.0, 0.0],
            [3.0, 1.0, 0.0],
        ];
        let outer = [0u32, 1, 2, 3];
        let hole = [4u32, 5, 6, 7];
        let t = triangulate(&[&outer, &hole], &pos, [0.0, 0.0, 1.0], &|_, _| false).unwrap();
        assert_eq!(t.len(), 8);
        let area: f64 = t
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| pos[i as usize]);
                geometry::triangle_area_vector(a, b, c)[2]
            })
            .sum();
        assert!((area - 12.0).abs() < 1e-12);
    }

    #[test]
    fn concave_polygon_and_forbidden_diagonal() {
        // an L shape
        let pos = vec![
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [2.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
            [1.0, 2.0, 0.0],
            [0.0, 2.0, 0.0],
        ];
        let l = [0u32, 1, 2, 3, 4, 5];
        let t = triangulate(&[&l], &pos, [0.0, 0.0, 1.0], &|_, _| false).unwrap();
        assert_eq!(t.len(), 4);
        // the reflex corner 3 needs a diagonal: forbidding all of them leaves no triangulation
        assert!(triangulate(&[&l], &pos, [0.0, 0.0, 1.0], &|a, b| a == 3 || b == 3).is_err());
        // forbidding one diagonal gives a triangulation without it
        let t = triangulate(&[&l], &pos, [0.0, 0.0, 1.0], &|a, b| {
            (a.min(b), a.max(b)) == (1, 3)
        })
        .unwrap();
        assert_eq!(t.len(), 4);
        assert!(!t.iter().any(|t| t.contains(&1) && t.contains(&3)));
        // seen from below it is clockwise: rejected
        assert!(triangulate(&[&l], &pos, [0.0, 0.0, -1.0], &|_, _| false).is_err());
    }
}
