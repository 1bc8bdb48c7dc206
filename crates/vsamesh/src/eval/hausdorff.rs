//! Hausdorff, mean and RMS surface distances between two meshes, by sampling (the method of
//! Metro: P. Cignoni, C. Rocchini, R. Scopigno, "Metro: measuring error on simplified surfaces",
//! 1998).
//!
//! Each surface is sampled area-uniformly ([`super::sampling`]); for every sample the exact
//! distance to the other surface is found through a [`Bvh`]. The one-sided maximum, mean and RMS
//! of those distances estimate `max_{x∈A} d(x, B)`, `(1/|A|) ∫_A d(x, B) dx` and
//! `((1/|A|) ∫_A d(x, B)² dx)^½`; optionally every vertex is a sample for the maximum too
//! (a decimated mesh's largest deviations are often at its vertices).
//!
//! Cost: O((F_A + F_B) log F + n log F) for `n` samples per side; samples are processed in
//! parallel in fixed chunks and reduced in chunk order, so results do not depend on the number
//! of threads.

use super::bvh::Bvh;
use super::sampling::{referenced_vertices, sample_surface};
use super::EvalError;
use crate::geometry::Vec3;
use crate::mesh::TriMesh;
use rayon::prelude::*;

/// Samples per parallel work unit (also the reduction granularity).
const CHUNK: usize = 1024;

/// Options of [`hausdorff`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DistanceOptions {
    /// Area-uniform samples on each surface. Default 1,000,000. Range ≥ 1.
    pub samples: usize,
    /// Random seed of the sampling (both surfaces use it). Default 0.
    pub seed: u64,
    /// Also use every referenced vertex of each surface as a sample for the maximum (not for
    /// the mean and RMS, which stay area-weighted). Default true.
    pub include_vertices: bool,
}

impl Default for DistanceOptions {
    fn default() -> Self {
        Self {
            samples: 1_000_000,
            seed: 0,
            include_vertices: true,
        }
    }
}

/// Distances from the samples of one surface to the other surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OneSided {
    /// Largest sample distance (area samples and, if enabled, vertices).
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
    /// Number of area samples.
    pub samples: usize,
    /// Number of vertex samples (0 unless `include_vertices`).
    pub vertex_samples: usize,
    /// The sample at which `max` is attained.
    pub max_at: Vec3,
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
    if options.samples == 0 {
        return Err(EvalError::InvalidOption {
            name: "samples",
            value: 0.0,
            expected: "at least 1",
        });
    }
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
pub fn one_sided(
    from: &TriMesh,
    to: &Bvh,
    options: &DistanceOptions,
    diagonal: f64,
) -> Result<OneSided, EvalError> {
    let samples = sample_surface(from, options.samples, options.seed)?;
    // per chunk: (max, index of max, Σd, Σd²); the hint is the previous sample's closest face
    let partial: Vec<(f64, usize, f64, f64)> = samples
        .points
        .par_chunks(CHUNK)
        .enumerate()
        .map(|(c, pts)| {
            let mut acc = (f64::NEG_INFINITY, 0usize, 0.0, 0.0);
            let mut hint = None;
            for (i, &p) in pts.iter().enumerate() {
                let q = to.closest(p, hint);
                hint = Some(q.face);
                let d = q.distance2.sqrt();
                if d > acc.0 {
                    acc.0 = d;
                    acc.1 = c * CHUNK + i;
                }
                acc.2 += d;
                acc.3 += q.distance2;
            }
            acc
        })
        .collect();
    let (mut max, mut arg, mut sum, mut sum2) = (f64::NEG_INFINITY, 0usize, 0.0, 0.0);
    for (m, i, s, s2) in partial {
        if m > max {
            max = m;
            arg = i;
        }
        sum += s;
        sum2 += s2;
    }
    let mut max_at = samples.points[arg];
    let mut vertex_samples = 0;
    if options.include_vertices {
        let verts = referenced_vertices(from);
        vertex_samples = verts.len();
        let best = verts
            .par_chunks(CHUNK)
            .enumerate()
            .map(|(c, pts)| {
                let mut acc = (f64::NEG_INFINITY, 0usize);
                let mut hint = None;
                for (i, &p) in pts.iter().enumerate() {
                    let q = to.closest(p, hint);
                    hint = Some(q.face);
                    if q.distance2 > acc.0 {
                        acc = (q.distance2, c * CHUNK + i);
                    }
                }
                acc
            })
            .collect::<Vec<_>>()
            .into_iter()
            .fold(
                (f64::NEG_INFINITY, 0usize),
                |b, x| if x.0 > b.0 { x } else { b },
            );
        let d = best.0.sqrt();
        if d > max {
            max = d;
            max_at = verts[best.1];
        }
    }
    let n = samples.points.len() as f64;
    let mean = sum / n;
    let rms = (sum2 / n).sqrt();
    Ok(OneSided {
        max,
        mean,
        rms,
        max_relative: relative(max, diagonal),
        mean_relative: relative(mean, diagonal),
        rms_relative: relative(rms, diagonal),
        samples: samples.points.len(),
        vertex_samples,
        max_at,
    })
}

/// `x / diagonal` (the diagonal is positive: both surfaces were sampled, so have area).
fn relative(x: f64, diagonal: f64) -> f64 {
    x / diagonal
}
