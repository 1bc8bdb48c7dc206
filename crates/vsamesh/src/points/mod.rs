//! Point clouds (the paper's §5 extension "with local approximation of connectivity"): VSA on
//! unorganised points, each point standing for the small patch of surface around it.
//!
//! Pipeline of [`partition_points`]:
//! 1. [`PointCloud`] — validated positions (finite), optional normals (finite, non-zero,
//!    normalised) and colours; [`io`] reads PLY without faces and XYZ/PTS text.
//! 2. Exact duplicates (same coordinates) are merged into their first occurrence: a duplicate
//!    adds no surface, would put a zero distance among the neighbours (a zero density area)
//!    and double the weight of its spot. Every input point still gets a label: its
//!    representative's.
//! 3. [`knn`] — the k nearest neighbours of every point (kd-tree), and the symmetrised kNN
//!    graph: the connectivity the flood, teleportation and merges use.
//! 4. [`normals`] — the file's normals, or PCA over the k neighbours oriented consistently by
//!    propagation along a minimum spanning tree (Hoppe et al. 1992).
//! 5. Area weights from the local density: point i stands for `a_i = π r_i² / k`, with `r_i`
//!    the distance to its k-th nearest neighbour (the disc of radius `r_i` around it holds k
//!    other points, so each of them owns about `1/k` of it). The metrics integrate over area,
//!    not over points: a part sampled ten times more densely weighs the same as it would
//!    sparsely sampled, so uneven sampling does not pull the proxies towards dense areas —
//!    the argument of the paper's Fig. 4 for area-weighted metrics on irregular meshes. With
//!    [`PointOptions::density_weights`] off every point weighs 1 (then errors count points,
//!    not area). User weights ([`crate::ModelOptions::weights`], one per input point) multiply
//!    the area.
//! 6. The Lloyd loop of [`crate::lloyd`] over these elements (each point a face of centroid
//!    `p_i`, normal `n_i`, area `a_i`, its neighbours those of the graph): the same L² / L²,¹
//!    metrics, seeding, teleportation, merging and distortion target as for meshes.
//! 7. Per proxy ([`PointProxy`]): its plane, the RMS and largest distance of its points to
//!    it, and its extent ([`extent`]: the convex hull of its points projected on the plane).
//!
//! Errors ([`PointError`]) for every input that cannot be partitioned: no point, a non-finite
//! value, fewer than 3 distinct points, all points coincident or collinear, a neighbour count
//! out of range, k above the number of distinct points.

pub mod extent;
pub mod io;
pub mod knn;
pub mod normals;
mod pipeline;

pub use pipeline::{partition_points, partition_points_with_cancel};

use crate::geometry::{self, Vec3};
use crate::graph::{self, Neighbours};
use crate::lloyd::{ApproxError, PartitionOptions};
use crate::mesh::io::IoError;
use crate::mesh::topology::NO_FACE;
use crate::metric::{MetricKind, Plane};
use nalgebra::{Matrix3, SymmetricEigen};
use std::time::Instant;
use thiserror::Error;

/// Default number of nearest neighbours ([`PointOptions::neighbors`]).
pub const DEFAULT_NEIGHBORS: usize = 10;
/// Least number of nearest neighbours: a PCA normal needs a point and two others.
pub const MIN_NEIGHBORS: usize = 2;

/// Why a point cloud cannot be partitioned.
#[derive(Debug, Error)]
pub enum PointError {
    /// No point at all.
    #[error("the point cloud is empty")]
    Empty,
    /// A coordinate is NaN or infinite.
    #[error("point {point} has a non-finite coordinate ({value})")]
    NonFinite {
        /// Point index (input order).
        point: usize,
        /// The offending value.
        value: f64,
    },
    /// The normals array does not have one entry per point.
    #[error("expected {expected} normals (one per point), got {got}")]
    NormalsLength {
        /// Number of points.
        expected: usize,
        /// Number of normals given.
        got: usize,
    },
    /// The colours array does not have one entry per point.
    #[error("expected {expected} colours (one per point), got {got}")]
    ColorsLength {
        /// Number of points.
        expected: usize,
        /// Number of colours given.
        got: usize,
    },
    /// A given normal is zero or not finite.
    #[error("the normal of point {point} is {normal:?}: normals must be finite and non-zero")]
    InvalidNormal {
        /// Point index (input order).
        point: usize,
        /// The offending normal.
        normal: Vec3,
    },
    /// Fewer than 3 distinct points (duplicates merged).
    #[error(
        "{points} point(s) with {distinct} distinct position(s): at least 3 distinct points are \
         needed to fit a plane"
    )]
    TooFewPoints {
        /// Number of input points.
        points: usize,
        /// Number of distinct positions.
        distinct: usize,
    },
    /// More distinct points than the engine can index.
    #[error("{points} distinct points: at most {max} are supported")]
    TooManyPoints {
        /// Number of distinct points.
        points: usize,
        /// The most supported.
        max: usize,
    },
    /// All points lie on one line: no plane is defined.
    #[error("all {points} distinct points are collinear: no plane is defined")]
    Collinear {
        /// Number of distinct points.
        points: usize,
    },
    /// The neighbour count is out of range.
    #[error(
        "neighbors = {neighbors} is invalid: expected {min} ..= {max} (the number of distinct \
         points minus one)"
    )]
    InvalidNeighbors {
        /// Requested neighbour count.
        neighbors: usize,
        /// Least accepted.
        min: usize,
        /// Most accepted.
        max: usize,
    },
    /// More proxies than distinct points.
    #[error("k = {k} exceeds the number of distinct points ({points})")]
    KExceedsPoints {
        /// Requested k.
        k: usize,
        /// Number of distinct points.
        points: usize,
    },
    /// Fewer proxies than connected parts of the kNN graph.
    #[error(
        "k = {k} is below the number of separate parts of the point cloud's {neighbors}-nearest-\
         neighbour graph ({components}): every part needs its own proxy (use k >= \
         {components}, raise the neighbour count, or --raise-k / raise_k)"
    )]
    KBelowComponents {
        /// Requested k.
        k: usize,
        /// Number of graph components.
        components: usize,
        /// The neighbour count the graph was built with.
        neighbors: usize,
    },
    /// The weights array does not have one entry per point.
    #[error("expected {expected} weights (one per point), got {got}")]
    WeightsLength {
        /// Number of points.
        expected: usize,
        /// Number of weights given.
        got: usize,
    },
    /// A weight is negative or not finite.
    #[error("weight of point {point} is {value}; weights must be finite and >= 0")]
    InvalidWeight {
        /// Point index (input order).
        point: usize,
        /// The offending value.
        value: f64,
    },
    /// The engine refused the request (options out of range, cancelled, …).
    #[error(transparent)]
    Approx(#[from] ApproxError),
    /// A point file could not be read.
    #[error(transparent)]
    Io(#[from] IoError),
}

/// A validated point cloud: positions, and optionally unit normals and colours.
#[derive(Debug, Clone, PartialEq)]
pub struct PointCloud {
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    colors: Option<Vec<[u8; 3]>>,
}

impl PointCloud {
    /// `#P` positions and optionally `#P` normals (normalised here).
    ///
    /// # Errors
    /// [`PointError::Empty`], [`PointError::NonFinite`], [`PointError::NormalsLength`],
    /// [`PointError::InvalidNormal`].
    pub fn new(positions: Vec<Vec3>, normals: Option<Vec<Vec3>>) -> Result<Self, PointError> {
        if positions.is_empty() {
            return Err(PointError::Empty);
        }
        for (point, p) in positions.iter().enumerate() {
            if let Some(&value) = p.iter().find(|v| !v.is_finite()) {
                return Err(PointError::NonFinite { point, value });
            }
        }
        let normals = match normals {
            None => None,
            Some(n) => {
                if n.len() != positions.len() {
                    return Err(PointError::NormalsLength {
                        expected: positions.len(),
                        got: n.len(),
                    });
                }
                let mut out = Vec::with_capacity(n.len());
                for (point, normal) in n.into_iter().enumerate() {
                    let unit = normal
                        .iter()
                        .all(|v| v.is_finite())
                        .then(|| geometry::normalize(normal))
                        .flatten()
                        .ok_or(PointError::InvalidNormal { point, normal })?;
                    out.push(unit);
                }
                Some(out)
            }
        };
        Ok(Self {
            positions,
            normals,
            colors: None,
        })
    }

    /// The cloud with per-point colours (`#P`, or `None` for none).
    ///
    /// # Errors
    /// [`PointError::ColorsLength`].
    pub fn with_colors(mut self, colors: Option<Vec<[u8; 3]>>) -> Result<Self, PointError> {
        if let Some(c) = &colors {
            if c.len() != self.positions.len() {
                return Err(PointError::ColorsLength {
                    expected: self.positions.len(),
                    got: c.len(),
                });
            }
        }
        self.colors = colors;
        Ok(self)
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Always false (a cloud has at least one point).
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// `#P` positions.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// `#P` unit normals, when given.
    pub fn normals(&self) -> Option<&[Vec3]> {
        self.normals.as_deref()
    }

    /// `#P` colours, when given.
    pub fn colors(&self) -> Option<&[[u8; 3]]> {
        self.colors.as_deref()
    }
}

/// Where the point normals come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum NormalSource {
    /// The cloud's normals when it has them, else estimated. The default.
    #[default]
    Auto,
    /// Always estimated (PCA + orientation), ignoring the cloud's.
    Estimate,
}

/// Options of [`partition_points`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PointOptions {
    /// The partition options (k, metric, seeding, iterations, teleportation, distortion target,
    /// per-point weights in `model.weights`: `#P` in input order). Normal smoothing is not
    /// available for points (refused).
    pub partition: PartitionOptions,
    /// Nearest neighbours per point, for the normals, the density and the graph. Default
    /// [`DEFAULT_NEIGHBORS`]; range [`MIN_NEIGHBORS`] ..= distinct points − 1.
    pub neighbors: usize,
    /// Where normals come from. Default [`NormalSource::Auto`].
    pub normals: NormalSource,
    /// Weigh each point by the area it stands for (`π r_k² / k`, module doc); off: every
    /// point weighs 1. Default on.
    pub density_weights: bool,
}

impl Default for PointOptions {
    fn default() -> Self {
        Self {
            partition: PartitionOptions::default(),
            neighbors: DEFAULT_NEIGHBORS,
            normals: NormalSource::Auto,
            density_weights: true,
        }
    }
}

/// A point cloud prepared for partitioning: duplicates merged, neighbours, normals, areas,
/// graph. Every array is over the distinct points unless said otherwise.
#[derive(Debug, Clone)]
pub struct PreparedCloud {
    /// `#P` entries: input point → its distinct point.
    pub map: Vec<u32>,
    /// Distinct point → its first input point.
    pub first: Vec<u32>,
    /// Distinct positions.
    pub positions: Vec<Vec3>,
    /// Unit normals, oriented.
    pub normals: Vec<Vec3>,
    /// Area each point stands for (all 1 without density weights).
    pub areas: Vec<f64>,
    /// User weights per distinct point (the mean of its copies'), when given.
    pub weights: Option<Vec<f64>>,
    /// The neighbour count used.
    pub neighbors: usize,
    /// The symmetrised kNN graph.
    pub graph: Neighbours,
    /// Connected components of the graph.
    pub components: usize,
    /// Whether normals were estimated (else taken from the cloud).
    pub estimated_normals: bool,
    /// Points whose neighbourhood was collinear (normal inherited), when estimated.
    pub degenerate_neighborhoods: usize,
    /// Seconds spent on neighbours, normals and the graph.
    pub prepare_s: f64,
}

impl PreparedCloud {
    /// Number of distinct points.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there is no point (never, once built).
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Input points merged into an earlier one.
    pub fn duplicates(&self) -> usize {
        self.map.len() - self.positions.len()
    }

    /// Prepares `cloud` for partitioning (steps 2–5 of the module doc). Cost O(n k log n).
    ///
    /// # Errors
    /// [`PointError::TooFewPoints`], [`PointError::Collinear`],
    /// [`PointError::InvalidNeighbors`], [`PointError::WeightsLength`],
    /// [`PointError::InvalidWeight`].
    pub fn new(cloud: &PointCloud, options: &PointOptions) -> Result<Self, PointError> {
        let t0 = Instant::now();
        let n_in = cloud.len();
        if let Some(w) = &options.partition.model.weights {
            if w.len() != n_in {
                return Err(PointError::WeightsLength {
                    expected: n_in,
                    got: w.len(),
                });
            }
            if let Some((point, &value)) = w
                .iter()
                .enumerate()
                .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
            {
                return Err(PointError::InvalidWeight { point, value });
            }
        }
        let (map, first) = dedupe(cloud.positions());
        let n = first.len();
        if n < 3 {
            return Err(PointError::TooFewPoints {
                points: n_in,
                distinct: n,
            });
        }
        let positions: Vec<Vec3> = first
            .iter()
            .map(|&i| cloud.positions()[i as usize])
            .collect();
        if collinear(&positions) {
            return Err(PointError::Collinear { points: n });
        }
        if n > graph::MAX_ELEMENTS {
            return Err(PointError::TooManyPoints {
                points: n,
                max: graph::MAX_ELEMENTS,
            });
        }
        let k = options.neighbors;
        if k < MIN_NEIGHBORS || k >= n {
            return Err(PointError::InvalidNeighbors {
                neighbors: k,
                min: MIN_NEIGHBORS,
                max: n - 1,
            });
        }
        let nb = knn::k_nearest(&positions, k);
        let graph = knn::knn_graph(&nb).map_err(|_| PointError::TooManyPoints {
            points: n,
            max: graph::MAX_ELEMENTS,
        })?;
        let (_, components) = graph::components(&vec![[NO_FACE; 3]; n], &graph);
        let given = match options.normals {
            NormalSource::Auto => cloud.normals(),
            NormalSource::Estimate => None,
        };
        let (normals, degenerate_neighborhoods) = match given {
            Some(given) => (first.iter().map(|&i| given[i as usize]).collect(), 0),
            None => {
                let (mut nrm, degenerate) = normals::pca_normals(&positions, &nb);
                let count = normals::orient(&positions, &nb, &graph, &mut nrm, &degenerate);
                (nrm, count)
            }
        };
        let areas: Vec<f64> = if options.density_weights {
            (0..n)
                .map(|i| {
                    let r = nb.distances_of(i)[k - 1];
                    std::f64::consts::PI * r * r / k as f64
                })
                .collect()
        } else {
            vec![1.0; n]
        };
        // a merged point stands for one spot: it takes the mean of its copies' weights
        let weights = options.partition.model.weights.as_ref().map(|w| {
            let mut sum = vec![0.0; n];
            let mut count = vec![0u32; n];
            for (i, &d) in map.iter().enumerate() {
                sum[d as usize] += w[i];
                count[d as usize] += 1;
            }
            sum.iter()
                .zip(&count)
                .map(|(s, &c)| s / f64::from(c))
                .collect()
        });
        Ok(Self {
            map,
            first,
            positions,
            normals,
            areas,
            weights,
            neighbors: k,
            graph,
            components,
            estimated_normals: given.is_none(),
            degenerate_neighborhoods,
            prepare_s: t0.elapsed().as_secs_f64(),
        })
    }
}

/// Input point → distinct point, and distinct point → first input point (in input order).
/// `-0.0` and `0.0` are the same position.
fn dedupe(positions: &[Vec3]) -> (Vec<u32>, Vec<u32>) {
    let key = |p: &Vec3| p.map(|v| (v + 0.0).to_bits());
    let mut order: Vec<u32> = (0..positions.len() as u32).collect();
    order.sort_unstable_by(|&a, &b| {
        key(&positions[a as usize])
            .cmp(&key(&positions[b as usize]))
            .then(a.cmp(&b))
    });
    // representative of each input point: the first of its run in sorted order (smallest id)
    let mut rep = vec![0u32; positions.len()];
    let mut run_first = 0u32;
    for (r, &i) in order.iter().enumerate() {
        if r == 0 || key(&positions[i as usize]) != key(&positions[order[r - 1] as usize]) {
            run_first = i;
        }
        rep[i as usize] = run_first;
    }
    let mut map = vec![0u32; positions.len()];
    let mut first = Vec::new();
    for i in 0..positions.len() {
        if rep[i] as usize == i {
            map[i] = first.len() as u32;
            first.push(i as u32);
        } else {
            map[i] = map[rep[i] as usize];
        }
    }
    (map, first)
}

/// Whether the points lie on one line (to within ~1e-6 of their spread).
fn collinear(positions: &[Vec3]) -> bool {
    let n = positions.len() as f64;
    let mut mean = [0.0; 3];
    for p in positions {
        mean = geometry::add(mean, *p);
    }
    let mean = geometry::scale(mean, 1.0 / n);
    let mut c = Matrix3::<f64>::zeros();
    for p in positions {
        let d = geometry::sub(*p, mean);
        for a in 0..3 {
            for b in 0..3 {
                c[(a, b)] += d[a] * d[b];
            }
        }
    }
    let mut ev: Vec<f64> = SymmetricEigen::new(c).eigenvalues.iter().copied().collect();
    ev.sort_by(f64::total_cmp);
    ev[1].is_nan() || ev[1] <= 1e-12 * ev[2]
}

/// One region of a partitioned point cloud and its plane.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[non_exhaustive]
pub struct PointProxy {
    /// A point of the plane: the region's area-weighted barycenter.
    pub center: Vec3,
    /// Unit normal of the plane, oriented like the region's mean point normal.
    pub normal: Vec3,
    /// The area the region's points stand for (the sum of their density areas, unweighted by
    /// user weights; with density weights off, the number of points).
    pub area: f64,
    /// The region's distortion in the chosen metric.
    pub error: f64,
    /// Number of input points labelled with this proxy (duplicates included).
    pub points: usize,
    /// Root mean square distance of the region's input points to the plane (unweighted: each
    /// input point counts once).
    pub rms: f64,
    /// Largest distance of a region's point to the plane.
    pub max_distance: f64,
    /// The extent polygon: the convex hull of the region's points projected on the plane,
    /// counter-clockwise seen from the side the normal points to (3D points on the plane).
    pub extent: Vec<Vec3>,
    /// Area of the extent polygon.
    pub extent_area: f64,
}

impl PointProxy {
    /// The plane `(center, normal)`.
    pub fn plane(&self) -> Plane {
        Plane {
            point: self.center,
            normal: self.normal,
        }
    }
}

/// A partitioned point cloud.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PointPartition {
    /// `#P` labels in `0..k`, in input order (duplicates get their first copy's label).
    pub labels: Vec<u32>,
    /// `k` proxies; `proxies[l]` is the plane of the points labelled `l`.
    pub proxies: Vec<PointProxy>,
    /// `#P` unit normals used (given or estimated), in input order.
    pub normals: Vec<Vec3>,
    /// `#P` density areas (`π r_k² / k`, or 1 with density weights off), in input order; a
    /// duplicate has its first copy's, which stands for all copies.
    pub areas: Vec<f64>,
    /// Total distortion.
    pub error: f64,
    /// Distortion right after seeding.
    pub seeding_error: f64,
    /// Distortion after each Lloyd iteration.
    pub history: Vec<f64>,
    /// The metric used.
    pub metric: MetricKind,
    /// `Some(k)` when the requested k was raised to the number of graph components.
    pub k_raised_from: Option<usize>,
    /// The distortion target, when one was set (see [`crate::Partition::target_error`]).
    pub target_error: Option<f64>,
    /// Whether the target was met (see [`crate::Partition::target_met`]).
    pub target_met: Option<bool>,
    /// Input points merged into an earlier identical one.
    pub duplicates: usize,
    /// Neighbours per point used.
    pub neighbors: usize,
    /// Connected components of the kNN graph.
    pub components: usize,
    /// Whether the normals were estimated.
    pub estimated_normals: bool,
    /// Points whose neighbourhood was collinear (normal inherited from a neighbour).
    pub degenerate_neighborhoods: usize,
    /// Seconds spent on duplicates, neighbours, normals and the graph.
    pub prepare_s: f64,
    /// Seconds spent seeding.
    pub seeding_s: f64,
    /// Seconds spent iterating.
    pub iterations_s: f64,
}

impl PointPartition {
    /// Number of proxies.
    pub fn k(&self) -> usize {
        self.proxies.len()
    }
}

/// Per-proxy statistics of labelled points: `(points, rms, max_distance, extent, extent_area)`
/// for each plane, over the input points (`labels` and `positions` in input order).
pub fn proxy_statistics(
    positions: &[Vec3],
    labels: &[u32],
    planes: &[Plane],
) -> Vec<(usize, f64, f64, Vec<Vec3>, f64)> {
    let k = planes.len();
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); k];
    for (i, &l) in labels.iter().enumerate() {
        if let Some(m) = members.get_mut(l as usize) {
            m.push(i as u32);
        }
    }
    use rayon::prelude::*;
    members
        .par_iter()
        .zip(planes.par_iter())
        .map(|(ids, plane)| {
            let mut sum2 = 0.0;
            let mut max: f64 = 0.0;
            for &i in ids {
                let d = plane.signed_distance(positions[i as usize]);
                sum2 += d * d;
                max = max.max(d.abs());
            }
            let rms = if ids.is_empty() {
                0.0
            } else {
                (sum2 / ids.len() as f64).sqrt()
            };
            let (poly, area) = extent::extent(positions, ids, plane);
            (ids.len(), rms, max, poly, area)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dedupe_keeps_first_occurrences_in_order() {
        let p = vec![
            [1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [-0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
        ];
        let (map, first) = dedupe(&p);
        assert_eq!(first, vec![0, 1, 4]);
        assert_eq!(map, vec![0, 1, 0, 1, 2]);
    }

    #[test]
    fn bad_clouds_are_clear_errors() {
        let e = |p: Vec<Vec3>| {
            let c = PointCloud::new(p, None)?;
            PreparedCloud::new(&c, &PointOptions::default()).map(|_| ())
        };
        assert!(matches!(e(vec![]), Err(PointError::Empty)));
        assert!(matches!(
            e(vec![[0.0, f64::NAN, 0.0]]),
            Err(PointError::NonFinite { point: 0, .. })
        ));
        assert!(matches!(
            e(vec![[1.0, 2.0, 3.0]]),
            Err(PointError::TooFewPoints {
                points: 1,
                distinct: 1
            })
        ));
        assert!(matches!(
            e(vec![[1.0, 2.0, 3.0]; 50]),
            Err(PointError::TooFewPoints {
                points: 50,
                distinct: 1
            })
        ));
        let line: Vec<Vec3> = (0..40).map(|i| [i as f64, 2.0 * i as f64, 1.0]).collect();
        assert!(matches!(e(line), Err(PointError::Collinear { points: 40 })));
        let few: Vec<Vec3> = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ];
        let msg = e(few).unwrap_err().to_string();
        assert!(
            msg.contains("neighbors = 10 is invalid: expected 2 ..= 3"),
            "{msg}"
        );
        let bad_normal = PointCloud::new(vec![[0.0; 3]], Some(vec![[0.0; 3]]));
        assert!(matches!(
            bad_normal,
            Err(PointError::InvalidNormal { point: 0, .. })
        ));
        let short = PointCloud::new(vec![[0.0; 3]; 2], Some(vec![[0.0, 0.0, 1.0]]));
        assert!(matches!(
            short,
            Err(PointError::NormalsLength {
                expected: 2,
                got: 1
            })
        ));
    }

    #[test]
    fn density_areas_undo_uneven_sampling() {
        // the unit square, its left half sampled 16x more densely than its right half
        let mut seed = 3u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut p = Vec::new();
        for _ in 0..3200 {
            p.push([0.5 * rnd(), rnd(), 0.0]);
        }
        for _ in 0..200 {
            p.push([0.5 + 0.5 * rnd(), rnd(), 0.0]);
        }
        let c = PointCloud::new(p, None).unwrap();
        let prep = PreparedCloud::new(&c, &PointOptions::default()).unwrap();
        let (mut left, mut right, mut mx) = (0.0, 0.0, 0.0);
        for (q, a) in prep.positions.iter().zip(&prep.areas) {
            if q[0] < 0.5 {
                left += a;
            } else {
                right += a;
            }
            mx += a * q[0];
        }
        let total = left + right;
        // the unweighted mean x is 0.28; the area-weighted one is the square's centre
        assert!((mx / total - 0.5).abs() < 0.03, "{}", mx / total);
        assert!((left / right - 1.0).abs() < 0.15, "{left} {right}");
        // the total estimates the square's area (boundary points overestimate a little)
        assert!(total > 0.9 && total < 1.3, "{total}");
    }
}
