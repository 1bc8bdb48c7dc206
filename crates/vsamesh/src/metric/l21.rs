//! The L²,¹ metric (paper eq. 2 and 4): `E(T, P) = |T| · ‖n_T − N‖²`.
//!
//! Best fit: `N = Σ|T| n_T / ‖Σ|T| n_T‖` (the area-weighted mean normal); `X`, irrelevant to the
//! error, is the barycenter. With unit normals the region error is `2A − 2‖Σ|T| n_T‖`, which is
//! what the moments give for merge costs.

use super::{FaceData, Fit, Metric, MetricKind, Moments, Plane};
use crate::geometry;

/// The L²,¹ (normal deviation) metric.
#[derive(Debug, Clone, Copy, Default)]
pub struct L21;

impl Metric for L21 {
    const KIND: MetricKind = MetricKind::L21;

    #[inline]
    fn face_error(data: &FaceData, f: usize, plane: &Plane) -> f64 {
        let n = data.normal[f];
        let d = geometry::sub(n, plane.normal);
        data.area[f] * geometry::norm2(d)
    }

    /// Area, normal sum and first moment only: the fit reads no second moments.
    #[inline]
    fn face_moments(data: &FaceData, f: usize) -> Moments {
        let a = data.area[f];
        Moments {
            area: a,
            normal_sum: geometry::scale(data.normal[f], a),
            first: geometry::scale(data.centroid[f], a),
            second: [0.0; 6],
        }
    }

    /// `[nx, ny, nz, area]`.
    type Packed = [f32; 4];
    /// The proxy normal.
    type PackedProxy = [f32; 3];

    #[inline]
    fn pack_face(data: &FaceData, f: usize) -> [f32; 4] {
        let n = data.normal[f];
        [n[0] as f32, n[1] as f32, n[2] as f32, data.area[f] as f32]
    }

    #[inline]
    fn pack_proxy(plane: &Plane) -> [f32; 3] {
        plane.normal.map(|c| c as f32)
    }

    #[inline]
    fn packed_error(face: &[f32; 4], proxy: &[f32; 3]) -> f32 {
        let (x, y, z) = (face[0] - proxy[0], face[1] - proxy[1], face[2] - proxy[2]);
        face[3] * (x * x + y * y + z * z)
    }

    #[inline]
    fn energy(m: &Moments) -> f64 {
        (2.0 * m.area - 2.0 * geometry::norm(m.normal_sum)).max(0.0)
    }

    #[inline]
    fn energy_noise(m: &Moments) -> f64 {
        1e-13 * m.area
    }

    /// §3.4: `N` is the normalised area-weighted sum of the face normals, `X` the barycenter;
    /// the error is `2·area − 2·|Σ |T| n|`.
    fn fit(m: &Moments, fallback: &Plane) -> Fit {
        let len = geometry::norm(m.normal_sum);
        // Below this the direction of the normal sum is rounding noise (e.g. a whole closed
        // surface, whose normals sum to zero): every unit normal is then equally good.
        let normal = if len > 1e-12 * m.area {
            geometry::scale(m.normal_sum, 1.0 / len)
        } else {
            fallback.normal
        };
        let point = m.barycenter().unwrap_or(fallback.point);
        let error = (2.0 * m.area - 2.0 * geometry::dot(m.normal_sum, normal)).max(0.0);
        Fit {
            plane: Plane { point, normal },
            error,
        }
    }
}
