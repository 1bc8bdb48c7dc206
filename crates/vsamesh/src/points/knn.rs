//! k nearest neighbours of every point (a kd-tree, the `kiddo` crate's `ImmutableKdTree`) and
//! the symmetrised kNN graph the flood runs on.
//!
//! The kNN relation is not symmetric (a point in a sparse area is the neighbour of points in a
//! dense one without having them among its own k): the flood graph holds the pair `{i, j}`
//! whenever either is among the other's k nearest, so that it is undirected, every point has
//! at least k neighbours, and regions are connected in one sense only.
//!
//! Cost: O(n log n) to build the tree, O(n · k log n) for the queries (in parallel, each
//! point's answer independent of the others, so the result does not depend on the number of
//! threads), O(n k log(n k)) for the graph.

use crate::geometry::Vec3;
use crate::graph::{GraphError, Neighbours};
use kiddo::immutable::float::kdtree::ImmutableKdTree;
use kiddo::SquaredEuclidean;
use rayon::prelude::*;
use std::num::NonZero;

/// Points per kd-tree leaf.
const BUCKET: usize = 32;

/// The `k` nearest other points of every point, nearest first.
#[derive(Debug, Clone, PartialEq)]
pub struct Neighborhoods {
    /// Neighbours per point.
    pub k: usize,
    /// `n · k` point ids: row `i` (`i·k .. (i+1)·k`) is point `i`'s neighbours by increasing
    /// distance (ties by increasing id).
    pub indices: Vec<u32>,
    /// `n · k` distances (not squared), aligned with `indices`.
    pub distances: Vec<f64>,
}

impl Neighborhoods {
    /// The neighbours of point `i`.
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.indices[i * self.k..(i + 1) * self.k]
    }

    /// The distances of point `i`'s neighbours.
    #[inline]
    pub fn distances_of(&self, i: usize) -> &[f64] {
        &self.distances[i * self.k..(i + 1) * self.k]
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.indices.len().checked_div(self.k).unwrap_or(0)
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }
}

/// The `k` nearest neighbours of each of `positions` (`#P` distinct points, `1 <= k < #P`; the
/// caller checks both, and that the points are distinct so that a point is its own only
/// neighbour at distance 0).
pub fn k_nearest(positions: &[Vec3], k: usize) -> Neighborhoods {
    debug_assert!(k >= 1 && k < positions.len());
    let tree: ImmutableKdTree<f64, u32, 3, BUCKET> = ImmutableKdTree::new_from_slice(positions);
    // one more than needed (and the point itself): a tie at the k-th distance shows as an
    // equal (k+1)-th, and only then are all points at that distance gathered, so that ties
    // are cut by id, not by the tree's layout
    let want = NonZero::new(k + 2).unwrap_or(NonZero::<usize>::MIN);
    let rows: Vec<Vec<(f64, u32)>> = positions
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let mut found = tree.nearest_n::<SquaredEuclidean>(p, want);
            found.retain(|n| n.item as usize != i);
            if found.len() > k && found[k].distance == found[k - 1].distance {
                found = tree.nearest_n_within::<SquaredEuclidean>(
                    p,
                    found[k - 1].distance,
                    NonZero::<usize>::MAX,
                    false,
                );
                found.retain(|n| n.item as usize != i);
            }
            let mut row: Vec<(f64, u32)> =
                found.into_iter().map(|n| (n.distance, n.item)).collect();
            row.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            row.truncate(k);
            row
        })
        .collect();
    let mut indices = Vec::with_capacity(positions.len() * k);
    let mut distances = Vec::with_capacity(positions.len() * k);
    for row in rows {
        debug_assert_eq!(row.len(), k);
        for (d2, j) in row {
            indices.push(j);
            distances.push(d2.sqrt());
        }
    }
    Neighborhoods {
        k,
        indices,
        distances,
    }
}

/// The symmetrised kNN graph as the engine's neighbour list: `{i, j}` is an edge when
/// either point is among the other's nearest.
///
/// # Errors
/// [`GraphError::TooManyElements`] beyond the engine's element ids.
pub fn knn_graph(nb: &Neighborhoods) -> Result<Neighbours, GraphError> {
    let n = nb.len();
    Neighbours::from_pairs(
        n,
        (0..n).flat_map(|i| nb.of(i).iter().map(move |&j| (i as u32, j))),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute-force kNN for checking.
    fn brute(positions: &[Vec3], k: usize) -> Vec<Vec<u32>> {
        (0..positions.len())
            .map(|i| {
                let mut d: Vec<(f64, u32)> = (0..positions.len())
                    .filter(|&j| j != i)
                    .map(|j| {
                        let v = crate::geometry::sub(positions[i], positions[j]);
                        (crate::geometry::norm2(v), j as u32)
                    })
                    .collect();
                d.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                d.into_iter().take(k).map(|x| x.1).collect()
            })
            .collect()
    }

    #[test]
    fn knn_matches_brute_force_on_a_plane_grid_and_random_points() {
        // an axis-aligned grid: many equal coordinates and many distance ties
        let mut grid = Vec::new();
        for i in 0..12 {
            for j in 0..9 {
                grid.push([i as f64, j as f64, 0.0]);
            }
        }
        // pseudo-random points
        let mut s = 7u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let random: Vec<Vec3> = (0..300).map(|_| [rnd(), rnd(), rnd()]).collect();
        for pts in [grid, random] {
            for k in [1, 4, 10] {
                let nb = k_nearest(&pts, k);
                let want = brute(&pts, k);
                for (i, row) in want.iter().enumerate() {
                    assert_eq!(nb.of(i), &row[..], "point {i}, k = {k}");
                }
            }
        }
    }

    #[test]
    fn knn_graph_is_undirected_and_holds_every_knn_pair() {
        let pts: Vec<Vec3> = (0..50)
            .map(|i| [(i as f64).powf(1.7), (i % 7) as f64, 0.0])
            .collect();
        let nb = k_nearest(&pts, 3);
        let g = knn_graph(&nb).unwrap();
        for i in 0..50 {
            let row = g.of(i);
            assert!(row.windows(2).all(|w| w[0] < w[1]));
            assert!(!row.contains(&(i as u32)));
            assert!(row.len() >= 3);
            for &j in row {
                assert!(g.of(j as usize).contains(&(i as u32)));
            }
            for &j in nb.of(i) {
                assert!(row.contains(&j));
            }
        }
    }
}
