//! Point normals: principal component analysis over each point's k nearest neighbours, then a
//! consistent orientation by propagation along a minimum spanning tree (H. Hoppe, T. DeRose,
//! T. Duchamp, J. McDonald, W. Stuetzle, "Surface reconstruction from unorganized points",
//! SIGGRAPH 1992, §3.3–3.4).
//!
//! 1. PCA: the normal of point i is the eigenvector of least eigenvalue of the covariance of
//!    `{p_i} ∪ kNN(i)` about their mean. A neighbourhood whose two largest eigenvalues are not
//!    both clearly positive (points on a line, e.g. one scan line) defines no plane: its point
//!    is *degenerate* and gets its normal from its tree parent in step 2 (projected
//!    perpendicular to its line).
//! 2. Orientation: on the symmetrised kNN graph weighted by `1 − |n_i · n_j|` (edges between
//!    near-parallel normals are cheap, so propagation goes along smooth parts first and crosses
//!    creases last), a minimum spanning tree is grown (Prim) in each connected component from
//!    its point of largest z, whose normal is turned to +z (for a closed surface the topmost
//!    point's outward normal points up); each point then takes the sign that agrees with its
//!    parent. Ties are broken by point id, so the result is deterministic.
//!
//! Cost: O(n k) for the covariances (in parallel), O(E log E) for the tree (E ≈ n k edges).
//! Limitation: like every propagation scheme, two sheets closer than the neighbourhood size
//! (a thin plate sampled on both sides) can receive the same orientation.

use super::knn::Neighborhoods;
use crate::geometry::{self, Vec3};
use crate::graph::Neighbours;
use nalgebra::{Matrix3, SymmetricEigen};
use rayon::prelude::*;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// A neighbourhood is degenerate when its middle eigenvalue is below this fraction of the
/// largest (its points lie on a line to within ~1e-6 of their spread).
const LINE_RATIO: f64 = 1e-12;

/// The PCA normal (unit, unoriented) of every point and whether its neighbourhood was
/// degenerate (its normal is then only a placeholder perpendicular to the line).
pub fn pca_normals(positions: &[Vec3], nb: &Neighborhoods) -> (Vec<Vec3>, Vec<bool>) {
    (0..positions.len())
        .into_par_iter()
        .map(|i| {
            let (normal, largest, line) = least_eigenvector(covariance(positions, nb, i));
            (normal, largest.is_none() || line)
        })
        .unzip()
}

/// The covariance (unnormalised scatter) of point `i` and its neighbours about their mean.
fn covariance(positions: &[Vec3], nb: &Neighborhoods, i: usize) -> Matrix3<f64> {
    let p = positions[i];
    let row = nb.of(i);
    let mut mean = p;
    for &j in row {
        mean = geometry::add(mean, positions[j as usize]);
    }
    let mean = geometry::scale(mean, 1.0 / (row.len() + 1) as f64);
    let mut c = Matrix3::<f64>::zeros();
    for q in std::iter::once(p).chain(row.iter().map(|&j| positions[j as usize])) {
        let d = geometry::sub(q, mean);
        for a in 0..3 {
            for b in 0..3 {
                c[(a, b)] += d[a] * d[b];
            }
        }
    }
    c
}

/// Eigen-decomposition of a symmetric 3×3 matrix: the unit eigenvector of least eigenvalue,
/// the unit eigenvector of the largest (`None` when the matrix is zero), and whether the
/// middle eigenvalue is negligible against the largest.
fn least_eigenvector(c: Matrix3<f64>) -> (Vec3, Option<Vec3>, bool) {
    let eig = SymmetricEigen::new(c);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let col = |i: usize| {
        let v = eig.eigenvectors.column(i);
        geometry::normalize([v[0], v[1], v[2]]).unwrap_or([0.0, 0.0, 1.0])
    };
    let (mid, hi) = (eig.eigenvalues[order[1]], eig.eigenvalues[order[2]]);
    if hi.is_nan() || hi <= 0.0 {
        return ([0.0, 0.0, 1.0], None, true);
    }
    (col(order[0]), Some(col(order[2])), mid <= LINE_RATIO * hi)
}

/// The direction of the line a degenerate neighbourhood lies on (its largest eigenvector).
fn line_direction(positions: &[Vec3], nb: &Neighborhoods, i: usize) -> Option<Vec3> {
    least_eigenvector(covariance(positions, nb, i)).1
}

/// Orients `normals` consistently in place (step 2 of the module doc); degenerate points take
/// their parent's normal, projected perpendicular to their line. Returns how many points were
/// degenerate.
pub fn orient(
    positions: &[Vec3],
    nb: &Neighborhoods,
    graph: &Neighbours,
    normals: &mut [Vec3],
    degenerate: &[bool],
) -> usize {
    let n = positions.len();
    // weights as ordered integers: 1 − |cos| in [0, 1], scaled to u64 keys; a degenerate
    // point's edges cost the most, so it is reached from a good neighbour when one exists
    // (|cos| does not change when a normal is flipped, and degenerate normals are not read)
    fn weight(normals: &[Vec3], degenerate: &[bool], i: usize, j: usize) -> u64 {
        if degenerate[i] || degenerate[j] {
            return u64::MAX >> 1;
        }
        let c = geometry::dot(normals[i], normals[j]).abs().min(1.0);
        ((1.0 - c) * (1u64 << 52) as f64) as u64
    }
    let mut done = vec![false; n];
    // Prim from the highest point not reached yet: by then every point above it is in an
    // earlier tree, so it is the topmost point of its component (ties: the smaller id)
    let mut by_height: Vec<u32> = (0..n as u32).collect();
    by_height.sort_by(|&a, &b| {
        positions[b as usize][2]
            .total_cmp(&positions[a as usize][2])
            .then(a.cmp(&b))
    });
    let mut heap: BinaryHeap<Reverse<(u64, u32, u32)>> = BinaryHeap::new();
    for r in by_height {
        let r = r as usize;
        if done[r] {
            continue;
        }
        if degenerate[r] {
            // perpendicular to its line, as close to +z as possible
            let up = [0.0, 0.0, 1.0];
            let dir = line_direction(positions, nb, r);
            normals[r] = dir
                .and_then(|d| {
                    geometry::normalize(geometry::sub(up, geometry::scale(d, geometry::dot(up, d))))
                })
                .unwrap_or_else(|| dir.map_or(up, |d| super::extent::plane_basis(d).0));
        } else if normals[r][2] < 0.0 {
            normals[r] = geometry::scale(normals[r], -1.0);
        }
        done[r] = true;
        for &j in graph.of(r) {
            heap.push(Reverse((
                weight(normals, degenerate, r, j as usize),
                j,
                r as u32,
            )));
        }
        while let Some(Reverse((_, v, parent))) = heap.pop() {
            let (v, parent) = (v as usize, parent as usize);
            if done[v] {
                continue;
            }
            done[v] = true;
            let pn = normals[parent];
            if degenerate[v] {
                // perpendicular to the point's line, as close to the parent's as possible
                let dir = line_direction(positions, nb, v);
                let projected = dir.and_then(|d| {
                    geometry::normalize(geometry::sub(pn, geometry::scale(d, geometry::dot(pn, d))))
                });
                normals[v] = projected.unwrap_or(pn);
            } else if geometry::dot(normals[v], pn) < 0.0 {
                normals[v] = geometry::scale(normals[v], -1.0);
            }
            for &j in graph.of(v) {
                if !done[j as usize] {
                    heap.push(Reverse((
                        weight(normals, degenerate, v, j as usize),
                        j,
                        v as u32,
                    )));
                }
            }
        }
    }
    degenerate.iter().filter(|&&d| d).count()
}

#[cfg(test)]
mod tests {
    use super::super::knn::k_nearest;
    use super::*;

    /// A sphere of radius 1, Fibonacci-sampled.
    fn sphere(n: usize) -> Vec<Vec3> {
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        (0..n)
            .map(|i| {
                let y = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
                let r = (1.0 - y * y).sqrt();
                let t = golden * i as f64;
                [r * t.cos(), r * t.sin(), y]
            })
            .collect()
    }

    #[test]
    fn sphere_normals_point_outwards_everywhere() {
        let pts = sphere(2000);
        let nb = k_nearest(&pts, 10);
        let g = super::super::knn::knn_graph(&nb).unwrap();
        let (mut normals, degenerate) = pca_normals(&pts, &nb);
        assert!(degenerate.iter().all(|&d| !d));
        orient(&pts, &nb, &g, &mut normals, &degenerate);
        for (p, n) in pts.iter().zip(&normals) {
            // radial to within the PCA's discretisation error, and outwards
            assert!(geometry::dot(*p, *n) > 0.99, "{p:?} {n:?}");
        }
    }

    #[test]
    fn a_scan_line_inherits_the_normal_of_its_plane() {
        // a plane z = 0 and a line of points leaving it along -x: with k = 4 the points of
        // the line far from the plane have collinear neighbourhoods
        let mut pts = Vec::new();
        for i in 0..20 {
            for j in 0..20 {
                pts.push([i as f64, j as f64, 0.0]);
            }
        }
        for i in 1..=10 {
            pts.push([-(i as f64), 10.0, 0.0]);
        }
        let nb = k_nearest(&pts, 4);
        let g = super::super::knn::knn_graph(&nb).unwrap();
        let (mut normals, degenerate) = pca_normals(&pts, &nb);
        assert!(degenerate.iter().filter(|&&d| d).count() >= 5);
        orient(&pts, &nb, &g, &mut normals, &degenerate);
        for n in &normals {
            assert!(n[2] > 0.999, "{n:?}");
        }
    }
}
