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
//! Cost: O((F_A + F_B) log F + (V + 2n) log F) per side; samples are processed in parallel in
//! fixed chunks and reduced in chunk order, so results do not depend on the number of threads.

use super::bvh::Bvh;
use super::sampling::{referenced_vertices, sample_edges, sample_surface};
use super::EvalError;
use crate::geometry::Vec3;
use crate::mesh::TriMesh;
use rayon::prelude::*;
use std::fmt;
use std::str::FromStr;

/// Samples per parallel work unit (also the reduction granularity).
const CHUNK: usize = 1024;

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
}

impl Default for DistanceOptions {
    fn default() -> Self {
        Self {
            samples: DEFAULT_SAMPLES,
            seed: 0,
            include_vertices: true,
            sampling: Sampling::Metro,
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
}

/// Result of [`hausdorff`]: both one-sided distances and their symmetric combination.
///
/// Symmetric values: `hausdorff = max(a_to_b.max, b_to_a.max)`; `mean` and `rms` are taken over
/// the union of both sides' area samples (with equal sample counts, the average of the two
/// means, and the root of the average of the two mean squares).
#[derive(Debug, Clone, Copy, PartialEq)]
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
    let ab = one_sided(a, &bvh_b, options, diagonal).map_err(|e| e.on_mesh("A"))?;
    let ba = one_sided(b, &bvh_a, options, diagonal).map_err(|e| e.on_mesh("B"))?;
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
    options.validate()?;
    let faces = sample_surface(from, options.samples, options.seed)?.points;
    let vertices = if options.include_vertices {
        referenced_vertices(from)
    } else {
        Vec::new()
    };
    let edges = match options.sampling {
        Sampling::Metro => sample_edges(from, options.samples, options.seed)?,
        Sampling::Faces => Vec::new(),
    };
    let on_faces = scan(&faces, to);
    let mut max = (on_faces.max, faces[on_faces.arg], SampleKind::Face);
    for (points, kind) in [(&vertices, SampleKind::Vertex), (&edges, SampleKind::Edge)] {
        if points.is_empty() {
            continue;
        }
        let s = scan(points, to);
        if s.max > max.0 {
            max = (s.max, points[s.arg], kind);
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
        edge_samples: edges.len(),
        max_at: max.1,
        max_on: max.2,
    })
}

/// Distances from a list of points to a surface: the largest (and its first index), their sum
/// and the sum of their squares.
#[derive(Debug, Clone, Copy)]
struct Scan {
    max: f64,
    arg: usize,
    sum: f64,
    sum2: f64,
}

/// [`Scan`] of `points` (non-empty) against `to`, in parallel chunks reduced in chunk order
/// (the same result for any number of threads); within a chunk each query is hinted with the
/// previous answer's face (samples are generated in spatially coherent order).
fn scan(points: &[Vec3], to: &Bvh) -> Scan {
    let empty = Scan {
        max: f64::NEG_INFINITY,
        arg: 0,
        sum: 0.0,
        sum2: 0.0,
    };
    let partial: Vec<Scan> = points
        .par_chunks(CHUNK)
        .enumerate()
        .map(|(c, pts)| {
            let mut acc = empty;
            let mut hint = None;
            for (i, &p) in pts.iter().enumerate() {
                let q = to.closest(p, hint);
                hint = Some(q.face);
                let d = q.distance2.sqrt();
                if d > acc.max {
                    acc.max = d;
                    acc.arg = c * CHUNK + i;
                }
                acc.sum += d;
                acc.sum2 += q.distance2;
            }
            acc
        })
        .collect();
    partial.into_iter().fold(empty, |mut acc, s| {
        if s.max > acc.max {
            acc.max = s.max;
            acc.arg = s.arg;
        }
        acc.sum += s.sum;
        acc.sum2 += s.sum2;
        acc
    })
}

/// `x / diagonal` (the diagonal is positive: both surfaces were sampled, so have area).
fn relative(x: f64, diagonal: f64) -> f64 {
    x / diagonal
}
