//! Distortion metrics (paper §2.3, appendix B): the error of a face against a planar proxy, and
//! the best-fitting proxy of a region from its additive moments.
//!
//! Every metric works on the same per-face data ([`FaceData`]) and the same additive region
//! statistics ([`Moments`]): region moments are sums of face moments, so the best proxy and the
//! error of a union of regions (the cost of a merge) is computed in O(1), without visiting
//! faces. Per-face weights (the paper's "painting", §3.5) multiply the face area everywhere.
//!
//! A new metric is a new file implementing [`Metric`] plus a [`MetricKind`] variant.

mod l2;
mod l21;

pub use l2::{L2Face, L2};
pub use l21::L21;

pub use crate::geometry::Plane;
use crate::geometry::{self, Vec3};
use std::fmt;
use std::str::FromStr;

/// Per-face data every metric reads, in one flat array per quantity (`#F` entries each).
///
/// Positions are stored relative to [`FaceData::origin`] (the bounding-box center of the
/// input) so that second moments do not lose precision on meshes far from the origin.
#[derive(Debug, Clone, Default)]
pub struct FaceData {
    /// Translation subtracted from every input position.
    pub origin: Vec3,
    /// Weighted area `w_f · |T_f|` (zero for degenerate faces or zero weights).
    pub area: Vec<f64>,
    /// Unit normal (possibly smoothed, §3.5); zero vector for zero-area faces.
    pub normal: Vec<Vec3>,
    /// Barycenter `(v1 + v2 + v3) / 3`, relative to `origin`.
    pub centroid: Vec<Vec3>,
    /// Vertex positions, relative to `origin` (indexed by [`FaceData::triangles`]).
    pub positions: Vec<Vec3>,
    /// The three corner vertex ids of each face, into `positions` (`#F` entries); shared
    /// vertices are stored once, which keeps this a third the size of per-face corners.
    pub triangles: Vec<[u32; 3]>,
}

impl FaceData {
    /// Per-face data of `mesh` for the metrics: unweighted areas, unit normals, centroids and
    /// corners relative to the bounding-box center, in input face order (the quantities the
    /// approximator uses, unsmoothed and unweighted).
    pub fn from_mesh(mesh: &crate::mesh::TriMesh) -> FaceData {
        let (lo, hi) = mesh.bounding_box();
        let origin = geometry::scale(geometry::add(lo, hi), 0.5);
        let nf = mesh.num_faces();
        let mut data = FaceData {
            origin,
            area: Vec::with_capacity(nf),
            normal: Vec::with_capacity(nf),
            centroid: Vec::with_capacity(nf),
            positions: mesh
                .positions()
                .iter()
                .map(|&p| geometry::sub(p, origin))
                .collect(),
            triangles: mesh.triangles().to_vec(),
        };
        for f in 0..nf {
            let c = data.corners(f);
            let av = geometry::triangle_area_vector(c[0], c[1], c[2]);
            let area = geometry::norm(av);
            data.area.push(area);
            data.normal.push(if area > 0.0 {
                geometry::normalize(av).unwrap_or([0.0; 3])
            } else {
                [0.0; 3]
            });
            data.centroid.push(geometry::scale(
                geometry::add(geometry::add(c[0], c[1]), c[2]),
                1.0 / 3.0,
            ));
        }
        data
    }

    /// Number of faces.
    pub fn len(&self) -> usize {
        self.area.len()
    }

    /// Whether there are no faces.
    pub fn is_empty(&self) -> bool {
        self.area.is_empty()
    }

    /// The corner positions of face `f`, relative to `origin`.
    #[inline]
    pub fn corners(&self, f: usize) -> [Vec3; 3] {
        self.triangles[f].map(|v| self.positions[v as usize])
    }

    /// The moments of the single face `f`.
    pub fn face_moments(&self, f: usize) -> Moments {
        let a = self.area[f];
        let [p, q, r] = self.corners(f);
        let s = geometry::add(geometry::add(p, q), r);
        // ∫_T x xᵀ dA = |T|/12 · (Σ v vᵀ + s sᵀ)  (exact for a linear triangle)
        let c = a / 12.0;
        let m = |i: usize, j: usize| c * (p[i] * p[j] + q[i] * q[j] + r[i] * r[j] + s[i] * s[j]);
        Moments {
            area: a,
            normal_sum: geometry::scale(self.normal[f], a),
            first: geometry::scale(self.centroid[f], a),
            second: [m(0, 0), m(0, 1), m(0, 2), m(1, 1), m(1, 2), m(2, 2)],
        }
    }

    /// The plane of face `f` itself (its barycenter and normal): the proxy a seed face starts
    /// with. A zero-area face gets the normal `fallback`.
    pub fn face_plane(&self, f: usize, fallback: Vec3) -> Plane {
        let n = self.normal[f];
        Plane {
            point: self.centroid[f],
            normal: if geometry::norm2(n) > 0.0 {
                n
            } else {
                fallback
            },
        }
    }
}

/// Additive statistics of a set of faces, enough to fit either metric's best proxy.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Moments {
    /// `Σ a_f` (weighted area).
    pub area: f64,
    /// `Σ a_f n_f`.
    pub normal_sum: Vec3,
    /// `Σ a_f g_f` (first moment).
    pub first: Vec3,
    /// `Σ ∫_T x xᵀ dA` (second moment, weighted), as `[xx, xy, xz, yy, yz, zz]`.
    pub second: [f64; 6],
}

impl Moments {
    /// Adds `other` into `self`.
    #[inline]
    pub fn add(&mut self, other: &Moments) {
        self.area += other.area;
        for d in 0..3 {
            self.normal_sum[d] += other.normal_sum[d];
            self.first[d] += other.first[d];
        }
        for d in 0..6 {
            self.second[d] += other.second[d];
        }
    }

    /// Subtracts `other` from `self` (the moments of a face leaving a region).
    #[inline]
    pub fn sub(&mut self, other: &Moments) {
        self.area -= other.area;
        for d in 0..3 {
            self.normal_sum[d] -= other.normal_sum[d];
            self.first[d] -= other.first[d];
        }
        for d in 0..6 {
            self.second[d] -= other.second[d];
        }
    }

    /// `self + other`.
    #[inline]
    pub fn merged(&self, other: &Moments) -> Moments {
        let mut m = *self;
        m.add(other);
        m
    }

    /// Area-weighted barycenter, or `None` for zero area.
    pub fn barycenter(&self) -> Option<Vec3> {
        (self.area > 0.0).then(|| geometry::scale(self.first, 1.0 / self.area))
    }
}

/// A fitted proxy and the error of its region against it, as computed from moments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit {
    /// The best plane.
    pub plane: Plane,
    /// The region's distortion against `plane` (from moments; ≥ 0).
    pub error: f64,
}

/// A distortion metric.
pub trait Metric: Send + Sync + 'static {
    /// Which metric this is.
    const KIND: MetricKind;

    /// Error `E(T_f, P)` of face `f` against proxy `plane`; always ≥ 0 and finite for finite
    /// input.
    fn face_error(data: &FaceData, f: usize, plane: &Plane) -> f64;

    /// Best proxy of a region with moments `m` and its error (paper §3.4, "Proxy Fitting":
    /// L²,¹ takes the area-weighted mean normal through the barycenter, L² the plane through
    /// the barycenter normal to the least eigenvector of the covariance, appendix B's closed
    /// forms). `fallback` is used where the
    /// moments do not determine a plane (zero area, or a normal sum that vanishes); it is
    /// typically the region's previous proxy or its seed face's plane.
    fn fit(m: &Moments, fallback: &Plane) -> Fit;

    /// The error of [`Metric::fit`]'s proxy alone, bit for bit `fit(m, fallback).error`, for
    /// callers that need no plane (merge costs); a metric overrides it where the plane costs
    /// more than the error (L²: the eigenvalues without the eigenvectors).
    #[inline]
    fn fit_error(m: &Moments, fallback: &Plane) -> f64 {
        Self::fit(m, fallback).error
    }

    /// The least distortion of a region with moments `m` (the error of [`Metric::fit`]'s
    /// proxy), computed in closed form without the proxy; rounding makes it differ from
    /// `fit(m).error` by a few units of `1e-16 · m.area` (L²,¹) or of the second moment's
    /// trace (L²).
    fn energy(m: &Moments) -> f64;

    /// How far [`Metric::energy`] can be off through rounding alone, for moments `m`.
    fn energy_noise(m: &Moments) -> f64;

    /// The moments of face `f` as far as [`Metric::fit`] and [`Metric::energy`] read them:
    /// all of [`FaceData::face_moments`] by default; a metric whose fit does not read the
    /// second moments leaves them zero (they are the costly part).
    #[inline]
    fn face_moments(data: &FaceData, f: usize) -> Moments {
        data.face_moments(f)
    }

    /// Compact per-face record the flood reads. Single precision: flood priorities are `f32`
    /// keys anyway, and reported errors are always recomputed in `f64` by
    /// [`Metric::face_error`].
    type Packed: Copy + Send + Sync + Default + 'static;
    /// Compact proxy the flood compares packed faces against.
    type PackedProxy: Copy + Send + Sync + 'static;
    /// Packs face `f`.
    fn pack_face(data: &FaceData, f: usize) -> Self::Packed;
    /// Packs a proxy.
    fn pack_proxy(plane: &Plane) -> Self::PackedProxy;
    /// The face's error against the proxy, from packed data (≥ 0).
    fn packed_error(face: &Self::Packed, proxy: &Self::PackedProxy) -> f32;
}

/// Runtime choice of metric.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum MetricKind {
    /// L²,¹: `|T| · ‖n − N‖²`, the normal-field metric (the default, as in the paper's results).
    #[default]
    L21,
    /// L²: the integral of the squared distance to the proxy plane.
    L2,
}

impl MetricKind {
    /// Canonical lower-case name (`"l21"` or `"l2"`), as used by the CLI and JSON.
    pub fn name(self) -> &'static str {
        match self {
            MetricKind::L21 => "l21",
            MetricKind::L2 => "l2",
        }
    }
}

impl fmt::Display for MetricKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The error of parsing an unknown metric name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown metric {0:?}: expected \"l21\" or \"l2\"")]
pub struct UnknownMetric(pub String);

impl FromStr for MetricKind {
    type Err = UnknownMetric;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s
            .to_ascii_lowercase()
            .replace([',', '_', '-', ' '], "")
            .as_str()
        {
            "l21" => Ok(MetricKind::L21),
            "l2" => Ok(MetricKind::L2),
            _ => Err(UnknownMetric(s.to_string())),
        }
    }
}

/// Calls `$body` with the type alias `$m` bound to the metric type of `$kind`, so generic
/// (monomorphized) code can be driven by a runtime [`MetricKind`].
#[macro_export]
#[doc(hidden)]
macro_rules! with_metric {
    ($kind:expr, $m:ident => $body:expr) => {
        match $kind {
            $crate::metric::MetricKind::L21 => {
                type $m = $crate::metric::L21;
                $body
            }
            $crate::metric::MetricKind::L2 => {
                type $m = $crate::metric::L2;
                $body
            }
        }
    };
}

/// Error of face `f` against `plane` for a runtime metric.
pub fn face_error(kind: MetricKind, data: &FaceData, f: usize, plane: &Plane) -> f64 {
    with_metric!(kind, M => M::face_error(data, f, plane))
}

/// Best proxy from moments for a runtime metric.
pub fn fit(kind: MetricKind, m: &Moments, fallback: &Plane) -> Fit {
    with_metric!(kind, M => M::fit(m, fallback))
}

/// [`Metric::fit_error`] for a runtime metric.
pub fn fit_error(kind: MetricKind, m: &Moments, fallback: &Plane) -> f64 {
    with_metric!(kind, M => M::fit_error(m, fallback))
}
