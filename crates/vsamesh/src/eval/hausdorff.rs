//! Hausdorff, mean and RMS surface distances between two meshes, by sampling (the method of
//! Metro: P. Cignoni, C. Rocchini, R. Scopigno, "Metro: measuring error on simplified surfaces",
//! 1998).
//!
//! Each surface is sampled ([`super::sampling`]) and for every sample the exact distance to the
//! other surface is found through a [`Bvh`]. The samples are, as Metro and MeshLab's Hausdorff
//! filter take them ([`Sampling::Metro`], the default): every vertex, `n` points evenly spaced
//! along the edges (by length) and `n` area-uniform points on the faces. The one-sided maximum
//! over all of them estimates `max_{x∈A} d(x, B)` from below; the mean and RMS over the face
//! samples estimate `(1/|A|) ∫_A d(x, B) dx` and `((1/|A|) ∫_A d(x, B)² dx)^½` (vertex and edge
//! samples are not area-weighted, so they are left out of those).
//!
//! Why edges: a decimated mesh's largest deviations lie on its vertices and edges (a long edge
//! cutting across a concave crease, a vertex moved off a corner), a set of area zero that face
//! samples find only approximately. On fandisk against its quadric decimation to 10 % of the
//! faces, 10⁵ face samples (with the vertices) read H 4.5 % low; the edge samples find it.
//!
//! The distance along an edge is 1-Lipschitz, so between two edge samples `h = L / n` apart a
//! narrow peak (the typical maximum: a kink where the closest feature changes) reads up to
//! `h / 2` low — 1 % of H at `n = 10⁵` on fertility against its decimation to 50 %. Metro
//! sampling therefore also searches the edge around the 32 largest edge samples, on grids
//! narrowing to `h / 8⁴` (4 × 17 queries each): the estimate then no longer depends on `n`
//! (within 0.01 % from `n = 3·10⁴` to `10⁶` on the meshes of the README), and `n` matters for
//! the mean and RMS only.
//!
//! Cost: O((F_A + F_B) log F + (V + 2n) log F) per side; samples are processed in parallel in
//! fixed chunks and reduced in chunk order, so results do not depend on the number of threads.

use super::bound::upper_bound;
use super::bvh::Bvh;
use super::sampling::{lerp, referenced_vertices, sample_edges, sample_surface, EdgeSamples};
use super::EvalError;
use crate::flood::order::morton_order;
use crate::geometry::{self, Vec3};
use crate::mesh::TriMesh;
use rayon::prelude::*;
use std::fmt;
use std::str::FromStr;

/// Samples per parallel work unit (also the reduction granularity).
const CHUNK: usize = 1024;
/// With [`Sampling::Metro`], the edge samples of largest distance whose neighbourhood along
/// their edge is searched again, finer.
const POLISHED: usize = 32;
/// Points per round of that search; each round spans two grid steps of the previous one
/// around its best point (the first: the sample ± the edge sample spacing).
const POLISH_POINTS: usize = 17;
/// Rounds of that search: the last one's grid step is `spacing / 8⁴`.
const POLISH_ROUNDS: usize = 4;

/// With [`DistanceOptions::upper_bound`], the refinement stops once every triangle's bound is
/// within this fraction above the estimate.
pub const UPPER_BOUND_TOLERANCE: f64 = 0.01;
/// With [`DistanceOptions::upper_bound`], triangles split at most per side, per face of the two
/// meshes (plus [`UPPER_BOUND_SPLITS`]); past it the bound stays valid, only looser. Each split
/// costs three queries and about 240 bytes while its level is pending.
const SPLITS_PER_FACE: usize = 2;
/// See [`SPLITS_PER_FACE`].
const UPPER_BOUND_SPLITS: usize = 1 << 20;

/// Default of [`DistanceOptions::samples`] (and of `vsamesh eval --samples`): face samples,
/// and as many edge samples, per surface.
pub const DEFAULT_SAMPLES: usize = 100_000;

/// Which points of a surface are samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Sampling {
    /// Metro's: `samples` area-uniform points on the faces and `samples` points evenly spaced
    /// along the distinct edges (with [`DistanceOptions::include_vertices`], the default, also
    /// every vertex). The default.
    #[default]
    Metro,
    /// `samples` area-uniform points on the faces only (with
    /// [`DistanceOptions::include_vertices`], also every vertex).
    Faces,
}

impl Sampling {
    /// Canonical lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Sampling::Metro => "metro",
            Sampling::Faces => "faces",
        }
    }
}

impl fmt::Display for Sampling {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The error of parsing an unknown sampling name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown sampling {0:?}: expected \"metro\" or \"faces\"")]
pub struct UnknownSampling(pub String);

impl FromStr for Sampling {
    type Err = UnknownSampling;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "metro" => Ok(Sampling::Metro),
            "faces" => Ok(Sampling::Faces),
            _ => Err(UnknownSampling(s.to_string())),
        }
    }
}

/// Where a sample lies: what kind of sample attains a maximum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SampleKind {
    /// A vertex of the mesh.
    Vertex,
    /// A point on an edge.
    Edge,
    /// An area-uniform point on a face.
    Face,
}

impl SampleKind {
    /// Lower-case name: `"vertex"`, `"edge"` or `"face"`.
    pub fn name(self) -> &'static str {
        match self {
            SampleKind::Vertex => "vertex",
            SampleKind::Edge => "edge",
            SampleKind::Face => "face",
        }
    }
}

/// Options of [`hausdorff`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub struct DistanceOptions {
    /// Area-uniform samples on each surface, and as many edge samples with
    /// [`Sampling::Metro`]. Default [`DEFAULT_SAMPLES`]. Range ≥ 1.
    pub samples: usize,
    /// Random seed of the sampling (both surfaces use it). Default 0.
    pub seed: u64,
    /// Also use every referenced vertex of each surface as a sample for the maximum (not for
    /// the mean and RMS, which stay area-weighted). Default true.
    pub include_vertices: bool,
    /// Which points are samples. Default [`Sampling::Metro`].
    pub sampling: Sampling,
    /// Also compute a certified upper bound on each one-sided distance (branch and bound over
    /// the triangles, `bound` module), refined to [`UPPER_BOUND_TOLERANCE`] above the symmetric
    /// estimate. Default false.
    pub upper_bound: bool,
}

impl Default for DistanceOptions {
    fn default() -> Self {
        Self {
            samples: DEFAULT_SAMPLES,
            seed: 0,
            include_vertices: true,
            sampling: Sampling::Metro,
            upper_bound: false,
        }
    }
}

impl DistanceOptions {
    /// Checks the ranges: `samples ≥ 1`.
    pub fn validate(&self) -> Result<(), EvalError> {
        if self.samples == 0 {
            return Err(EvalError::InvalidOption {
                name: "samples",
                value: 0.0,
                expected: "at least 1",
            });
        }
        Ok(())
    }
}

/// Distances from the samples of one surface to the other surface.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[non_exhaustive]
pub struct OneSided {
    /// Largest sample distance (over the face, edge and vertex samples).
    pub max: f64,
    /// Mean distance over the area samples.
    pub mean: f64,
    /// Root mean square distance over the area samples.
    pub rms: f64,
    /// `max` divided by the diagonal of A's bounding box.
    pub max_relative: f64,
    /// `mean` divided by the diagonal of A's bounding box.
    pub mean_relative: f64,
    /// `rms` divided by the diagonal of A's bounding box.
    pub rms_relative: f64,
    /// Number of area (face) samples.
    pub samples: usize,
    /// Number of vertex samples (0 unless `include_vertices`).
    pub vertex_samples: usize,
    /// Number of edge samples (0 unless [`Sampling::Metro`]).
    pub edge_samples: usize,
    /// The sample at which `max` is attained.
    pub max_at: Vec3,
    /// What kind of sample `max_at` is (the first kind in the order face, vertex, edge to
    /// attain `max`).
    pub max_on: SampleKind,
    /// With [`DistanceOptions::upper_bound`]: a certified upper bound on the one-sided
    /// distance `sup_{x∈A} d(x, B)` (up to floating-point rounding), else `None`.
    pub max_upper: Option<f64>,
}

/// Result of [`hausdorff`]: both one-sided distances and their symmetric combination.
///
/// Symmetric values: `hausdorff = max(a_to_b.max, b_to_a.max)`; `mean` and `rms` are taken over
/// the union of both sides' area samples (with equal sample counts, the average of the two
/// means, and the root of the average of the two mean squares).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct DistanceReport {
    /// Symmetric Hausdorff distance.
    pub hausdorff: f64,
    /// Symmetric mean distance.
    pub mean: f64,
    /// Symmetric RMS distance.
    pub rms: f64,
    /// `hausdorff / diagonal`.
    pub hausdorff_relative: f64,
    /// `mean / diagonal`.
    pub mean_relative: f64,
    /// `rms / diagonal`.
    pub rms_relative: f64,
    /// Diagonal of A's bounding box (the unit of every `*_relative` value).
    pub diagonal: f64,
    /// From samples of A to the surface B.
    pub a_to_b: OneSided,
    /// From samples of B to the surface A.
    pub b_to_a: OneSided,
    /// With [`DistanceOptions::upper_bound`]: a certified upper bound on the symmetric
    /// Hausdorff distance (the larger one-sided bound), else `None`. The true distance lies in
    /// `[hausdorff, hausdorff_upper]`.
    pub hausdorff_upper: Option<f64>,
    /// With [`DistanceOptions::upper_bound`]: whether the refinement brought every bound
    /// within [`UPPER_BOUND_TOLERANCE`] of the estimate inside its budget (if not,
    /// `hausdorff_upper` is still a bound, only looser), else `None`.
    pub upper_converged: Option<bool>,
}

/// Symmetric Hausdorff, mean and RMS distances between the surfaces `a` and `b`, absolute and
/// relative to the diagonal of `a`'s bounding box. Deterministic in `options.seed`.
///
/// Fails when `options.samples` is 0 or when a surface has zero area.
pub fn hausdorff(
    a: &TriMesh,
    b: &TriMesh,
    options: &DistanceOptions,
) -> Result<DistanceReport, EvalError> {
    options.validate()?;
    let diagonal = a.diagonal();
    let (bvh_a, bvh_b) = rayon::join(|| Bvh::new(a), || Bvh::new(b));
    let mut ab = one_sided(a, &bvh_b, options, diagonal).map_err(|e| e.on_mesh("A"))?;
    let mut ba = one_sided(b, &bvh_a, options, diagonal).map_err(|e| e.on_mesh("B"))?;
    let mut hausdorff_upper = None;
    let mut upper_converged = None;
    if options.upper_bound {
        // both sides refined to the symmetric estimate: the nearer side rarely needs a split
        let target = (1.0 + UPPER_BOUND_TOLERANCE) * ab.max.max(ba.max);
        let budget = SPLITS_PER_FACE * (a.num_faces() + b.num_faces()) + UPPER_BOUND_SPLITS;
        let (u_ab, u_ba) = rayon::join(
            || upper_bound(a, &bvh_b, target, UPPER_BOUND_TOLERANCE, budget),
            || upper_bound(b, &bvh_a, target, UPPER_BOUND_TOLERANCE, budget),
        );
        ab.max_upper = Some(u_ab.value);
        ba.max_upper = Some(u_ba.value);
        hausdorff_upper = Some(u_ab.value.max(u_ba.value));
        upper_converged = Some(u_ab.converged && u_ba.converged);
    }
    let n = (ab.samples + ba.samples) as f64;
    let mean = (ab.mean * ab.samples as f64 + ba.mean * ba.samples as f64) / n;
    let rms =
        ((ab.rms * ab.rms * ab.samples as f64 + ba.rms * ba.rms * ba.samples as f64) / n).sqrt();
    let hausdorff = ab.max.max(ba.max);
    let rel = |x: f64| relative(x, diagonal);
    Ok(DistanceReport {
        hausdorff,
        mean,
        rms,
        hausdorff_relative: rel(hausdorff),
        mean_relative: rel(mean),
        rms_relative: rel(rms),
        diagonal,
        a_to_b: ab,
        b_to_a: ba,
        hausdorff_upper,
        upper_converged,
    })
}

/// Distances from samples of `from` to the surface indexed by `to`; `*_relative` values are
/// divided by `diagonal`.
///
/// Fails when `options.samples` is 0, when `from` has zero area (or, with [`Sampling::Metro`],
/// no finite edge length).
pub fn one_sided(
    from: &TriMesh,
    to: &Bvh,
    options: &DistanceOptions,
    diagonal: f64,
) -> Result<OneSided, EvalError> {
    let SurfaceSamples {
        faces,
        vertices,
        edges,
    } = SurfaceSamples::new(from, options)?;
    let on_faces = scan(&faces, to, 0, None);
    let mut max = (on_faces.max, faces[on_faces.arg], SampleKind::Face);
    if !vertices.is_empty() {
        let s = scan(&vertices, to, 0, None);
        if s.max > max.0 {
            max = (s.max, vertices[s.arg], SampleKind::Vertex);
        }
    }
    if !edges.points.is_empty() {
        let s = scan(&edges.points, to, POLISHED, None);
        let (d, at) = polish(&edges, &s.top, to);
        if d > max.0 {
            max = (d, at, SampleKind::Edge);
        }
    }
    let n = faces.len() as f64;
    let mean = on_faces.sum / n;
    let rms = (on_faces.sum2 / n).sqrt();
    Ok(OneSided {
        max: max.0,
        mean,
        rms,
        max_relative: relative(max.0, diagonal),
        mean_relative: relative(mean, diagonal),
        rms_relative: relative(rms, diagonal),
        samples: faces.len(),
        vertex_samples: vertices.len(),
        edge_samples: edges.points.len(),
        max_at: max.1,
        max_on: max.2,
        max_upper: None,
    })
}

/// The samples [`one_sided`] takes on a surface under some [`DistanceOptions`]: area-uniform
/// points, the vertices (with `include_vertices`) and the edge points (with
/// [`Sampling::Metro`]).
#[derive(Debug, Clone)]
pub(crate) struct SurfaceSamples {
    faces: Vec<Vec3>,
    vertices: Vec<Vec3>,
    edges: EdgeSamples,
}

impl SurfaceSamples {
    /// Samples `from`. Fails as [`one_sided`] does.
    pub(crate) fn new(from: &TriMesh, options: &DistanceOptions) -> Result<Self, EvalError> {
        options.validate()?;
        let faces = sample_surface(from, options.samples, options.seed)?.points;
        let vertices = if options.include_vertices {
            referenced_vertices(from)
        } else {
            Vec::new()
        };
        let edges = match options.sampling {
            Sampling::Metro => sample_edges(from, options.samples, options.seed)?,
            Sampling::Faces => EdgeSamples::default(),
        };
        Ok(Self {
            faces,
            vertices,
            edges,
        })
    }

    /// The same samples with the area and vertex points in Morton order, for
    /// [`one_sided_max`]: consecutive queries then lie close together, so the previous answer
    /// is a good hint (area samples come face by face, spread over each face, which on a
    /// coarse mesh leaves consecutive points far apart). Edge points keep their order (along
    /// each edge), which the polished search refers to.
    pub(crate) fn coherent(self) -> Self {
        let reorder = |points: Vec<Vec3>| -> Vec<Vec3> {
            morton_order(&points)
                .into_iter()
                .map(|i| points[i as usize])
                .collect()
        };
        Self {
            faces: reorder(self.faces),
            vertices: reorder(self.vertices),
            edges: self.edges,
        }
    }
}

/// The largest distance from `samples` to the surface indexed by `to`, or `floor` (a distance
/// known to be attained elsewhere, ≥ 0) if that is larger, found without the mean and RMS: a
/// sample no farther than the largest distance so far needs only a triangle within that
/// distance (usually its hinted first one) instead of its closest point. For a deviation test,
/// where most samples lie well within the maximum, this is many times faster than
/// [`one_sided`].
///
/// The result is `one_sided(…).max.max(floor)` or, rarely, above it and still a distance
/// attained on the surface: the polished edge search may look around a sample that
/// [`one_sided`]'s list of the largest edge samples leaves out (one within a spacing of the
/// maximum that another chunk's list would have outranked).
pub(crate) fn one_sided_max(samples: &SurfaceSamples, to: &Bvh, floor: f64) -> f64 {
    let mut max = floor;
    for points in [&samples.vertices, &samples.faces] {
        if !points.is_empty() {
            max = max.max(scan(points, to, 0, Some((max, 0.0))).max);
        }
    }
    let edges = &samples.edges;
    if !edges.points.is_empty() {
        // the polished search looks no farther than one spacing along the edge from a
        // sample, and distances are 1-Lipschitz along it: only samples within one spacing of
        // the maximum can raise it, and among those the largest are polished
        let s = scan(&edges.points, to, POLISHED, Some((max, edges.spacing)));
        max = max.max(polish(edges, &s.top, to).0);
    }
    max
}

/// A squared distance whose square root is below `d`: a point within it is strictly nearer
/// than `d`, whatever the rounding of `d²` (`-1`, which nothing is within, for `d ≤ 0`).
fn below2(d: f64) -> f64 {
    if d > 0.0 {
        d * d * (1.0 - 1e-12)
    } else {
        -1.0
    }
}

/// Distances from a list of points to a surface: the largest (and its first index), their sum
/// and the sum of their squares, and the largest few with their indices.
#[derive(Debug, Clone)]
struct Scan {
    max: f64,
    arg: usize,
    sum: f64,
    sum2: f64,
    /// `(distance, index)` of the `top` largest distances, by decreasing distance (then
    /// increasing index).
    top: Vec<(f64, usize)>,
}

impl Scan {
    fn new() -> Self {
        Scan {
            max: f64::NEG_INFINITY,
            arg: 0,
            sum: 0.0,
            sum2: 0.0,
            top: Vec::new(),
        }
    }
}

/// Orders `(distance, index)` pairs by decreasing distance, then increasing index.
fn by_distance(x: &(f64, usize), y: &(f64, usize)) -> std::cmp::Ordering {
    y.0.total_cmp(&x.0).then(x.1.cmp(&y.1))
}

/// [`Scan`] of `points` (non-empty) against `to`, keeping the `top` largest distances, in
/// parallel chunks reduced in chunk order (the same result for any number of threads); within
/// a chunk each query is hinted with the previous answer's face (samples are generated in
/// spatially coherent order).
///
/// With `floor = (f, slack)` (`f` a distance attained elsewhere), only the maximum and the
/// `top` list are computed, over the points that may be farther than `max(f, chunk maximum so
/// far) − slack` (and, with a full `top` list, than its smallest distance): any other point
/// stops at the first triangle within that distance and is left out (the sums are then
/// partial, and `max` is `-∞` when no point is farther than `f − slack`).
fn scan(points: &[Vec3], to: &Bvh, top: usize, floor: Option<(f64, f64)>) -> Scan {
    let partial: Vec<Scan> = points
        .par_chunks(CHUNK)
        .enumerate()
        .map(|(c, pts)| {
            let mut acc = Scan::new();
            let mut hint = None;
            for (i, &p) in pts.iter().enumerate() {
                let stop2 = match floor {
                    None => -1.0,
                    Some((f, slack)) => {
                        let mut stop2 = below2(f.max(acc.max) - slack);
                        if top > 0 && acc.top.len() == top {
                            stop2 = stop2.max(below2(acc.top[top - 1].0));
                        }
                        stop2
                    }
                };
                let q = to.closest_or_within(p, hint, stop2);
                hint = Some(q.face);
                if q.distance2 <= stop2 {
                    continue;
                }
                let d = q.distance2.sqrt();
                let j = c * CHUNK + i;
                if d > acc.max {
                    acc.max = d;
                    acc.arg = j;
                }
                acc.sum += d;
                acc.sum2 += q.distance2;
                // indices increase within the chunk, so ties keep the earlier sample
                if top > 0 && (acc.top.len() < top || d > acc.top[top - 1].0) {
                    let at = acc.top.partition_point(|x| x.0 >= d);
                    acc.top.insert(at, (d, j));
                    acc.top.truncate(top);
                }
            }
            acc
        })
        .collect();
    let mut out = partial.into_iter().fold(Scan::new(), |mut acc, s| {
        if s.max > acc.max {
            acc.max = s.max;
            acc.arg = s.arg;
        }
        acc.sum += s.sum;
        acc.sum2 += s.sum2;
        acc.top.extend(s.top);
        acc
    });
    out.top.sort_by(by_distance);
    out.top.truncate(top);
    out
}

/// The largest distance to `to` found by searching, finer, the edge around each of the `top`
/// edge samples (`(distance, index)`): the distance function is 1-Lipschitz along an edge, so
/// a narrow peak between two samples (an edge crossing a concave crease, the tip of a fin)
/// reads up to `spacing / 2` low at the samples; a grid over the sample ± `spacing`, then
/// grids of the same size around the best point each spanning two steps of the previous one,
/// find it to `spacing / 8⁴`. Returns the best distance and point, starting from the samples'
/// own (`(-∞, origin)` when `top` is empty). Deterministic: candidates are reduced in order.
fn polish(edges: &EdgeSamples, top: &[(f64, usize)], to: &Bvh) -> (f64, Vec3) {
    let found: Vec<(f64, Vec3)> = top
        .par_iter()
        .map(|&(d, j)| {
            let p = edges.points[j];
            let [a, b] = edges.edges[edges.edge_of[j] as usize];
            let length = geometry::distance(a, b);
            let mut best = (d, geometry::distance(p, a) / length, p);
            if length.is_nan() || length <= 0.0 {
                return (best.0, best.2);
            }
            let mut half = edges.spacing / length;
            let mut hint = None;
            for _ in 0..POLISH_ROUNDS {
                let lo = (best.1 - half).max(0.0);
                let hi = (best.1 + half).min(1.0);
                let step = (hi - lo) / (POLISH_POINTS - 1) as f64;
                for i in 0..POLISH_POINTS {
                    let t = lo + step * i as f64;
                    let x = lerp(a, b, t);
                    let q = to.closest(x, hint);
                    hint = Some(q.face);
                    let d = q.distance2.sqrt();
                    if d > best.0 {
                        best = (d, t, x);
                    }
                }
                half = step;
            }
            (best.0, best.2)
        })
        .collect();
    found
        .into_iter()
        .fold((f64::NEG_INFINITY, [0.0; 3]), |acc, x| {
            if x.0 > acc.0 {
                x
            } else {
                acc
            }
        })
}

/// `x / diagonal` (the diagonal is positive: both surfaces were sampled, so have area).
fn relative(x: f64, diagonal: f64) -> f64 {
    x / diagonal
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::shapes;

    #[test]
    fn the_maximum_alone_equals_the_full_measure() {
        let pairs = [
            (shapes::icosphere(3), shapes::icosphere(1)),
            (
                shapes::torus(1.0, 0.3, 40, 16),
                shapes::torus(1.0, 0.28, 9, 5),
            ),
            (shapes::cube(6), shapes::box_mesh(1.0, 1.1, 0.9, 2)),
            (
                shapes::grid(12),
                shapes::translated(&shapes::grid(3), [0.0, 0.0, 0.05]),
            ),
        ];
        for (a, b) in &pairs {
            for (options, include_vertices) in [
                (Sampling::Metro, true),
                (Sampling::Metro, false),
                (Sampling::Faces, true),
            ] {
                let options = DistanceOptions {
                    samples: 5000,
                    sampling: options,
                    include_vertices,
                    ..Default::default()
                };
                let full = hausdorff(a, b, &options).unwrap();
                let (ta, tb) = (Bvh::new(a), Bvh::new(b));
                let (sa, sb) = (
                    SurfaceSamples::new(a, &options).unwrap().coherent(),
                    SurfaceSamples::new(b, &options).unwrap(),
                );
                assert_eq!(one_sided_max(&sa, &tb, 0.0), full.a_to_b.max);
                assert_eq!(one_sided_max(&sb, &ta, 0.0), full.b_to_a.max);
                let h = one_sided_max(&sb, &ta, one_sided_max(&sa, &tb, 0.0));
                assert_eq!(h, full.hausdorff);
            }
        }
    }

    #[test]
    fn scan_keeps_the_largest_distances_in_order() {
        let to = Bvh::new(&shapes::grid(3));
        // more points than one chunk, with repeated distances (ties keep the lower index)
        let points: Vec<Vec3> = (0..3000)
            .map(|i| [(i % 7) as f64 * 0.1, 0.5, ((i * 37) % 101) as f64 * 0.01])
            .collect();
        let s = scan(&points, &to, 10, None);
        let mut all: Vec<(f64, usize)> = points
            .iter()
            .enumerate()
            .map(|(i, &p)| (to.closest(p, None).distance2.sqrt(), i))
            .collect();
        all.sort_by(by_distance);
        assert_eq!(s.top, all[..10].to_vec());
        assert_eq!((s.max, s.arg), all[0]);
        let sum: f64 = all.iter().map(|x| x.0).sum();
        assert!((s.sum - sum).abs() < 1e-9 * sum);
        assert!(scan(&points, &to, 0, None).top.is_empty());
        // the maximum-only scan finds the same maximum and list, from any floor below them
        for floor in [0.0, 0.5 * all[0].0] {
            let m = scan(&points, &to, 0, Some((floor, 0.0)));
            assert_eq!(m.max, all[0].0);
            assert_eq!(
                scan(&points, &to, 10, Some((floor, 0.0))).top,
                all[..10].to_vec()
            );
        }
        let far = Some((2.0 * all[0].0, 0.0));
        assert_eq!(scan(&points, &to, 0, far).max, f64::NEG_INFINITY);
    }
}
