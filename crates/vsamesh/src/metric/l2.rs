//! The L² metric (paper eq. 1 and 3): the exact integral of the squared distance of the
//! triangle to the proxy plane, `E(T, P) = |T|/6 · (d1² + d2² + d3² + d1d2 + d1d3 + d2d3)` with
//! the *signed* distances `d_i` of the corners (so triangles crossing the plane are exact).
//!
//! Best fit (appendix B): `X` = area-weighted barycenter, `N` = eigenvector of the smallest
//! eigenvalue of the covariance `C = ∫ x xᵀ dA − A X Xᵀ`; the region error is that eigenvalue.

use super::{FaceData, Fit, Metric, MetricKind, Moments, Plane};
use crate::geometry;
use nalgebra::{Matrix3, SymmetricEigen};

/// The L² (squared distance) metric.
#[derive(Debug, Clone, Copy, Default)]
pub struct L2;

impl Metric for L2 {
    const KIND: MetricKind = MetricKind::L2;

    #[inline]
    fn face_error(data: &FaceData, f: usize, plane: &Plane) -> f64 {
        let [p, q, r] = data.corners[f];
        let d1 = plane.signed_distance(p);
        let d2 = plane.signed_distance(q);
        let d3 = plane.signed_distance(r);
        // the quadratic form is positive semi-definite; clamp rounding below zero
        (data.area[f] / 6.0 * (d1 * d1 + d2 * d2 + d3 * d3 + d1 * d2 + d1 * d3 + d2 * d3)).max(0.0)
    }

    fn fit(m: &Moments, fallback: &Plane) -> Fit {
        let Some(x) = m.barycenter() else {
            return Fit {
                plane: *fallback,
                error: 0.0,
            };
        };
        let s = m.second;
        let a = m.area;
        let c = Matrix3::new(
            s[0] - a * x[0] * x[0],
            s[1] - a * x[0] * x[1],
            s[2] - a * x[0] * x[2],
            s[1] - a * x[0] * x[1],
            s[3] - a * x[1] * x[1],
            s[4] - a * x[1] * x[2],
            s[2] - a * x[0] * x[2],
            s[4] - a * x[1] * x[2],
            s[5] - a * x[2] * x[2],
        );
        let eig = SymmetricEigen::new(c);
        let mut best = 0;
        for i in 1..3 {
            if eig.eigenvalues[i] < eig.eigenvalues[best] {
                best = i;
            }
        }
        let v = eig.eigenvectors.column(best);
        let mut normal = [v[0], v[1], v[2]];
        // the eigenvector's sign is arbitrary: orient it like the region's mean face normal,
        // falling back to the previous proxy's normal (keeps proxies and output orientable)
        let reference = if geometry::norm(m.normal_sum) > 1e-12 * a {
            m.normal_sum
        } else {
            fallback.normal
        };
        if geometry::dot(normal, reference) < 0.0 {
            normal = geometry::scale(normal, -1.0);
        }
        let normal = geometry::normalize(normal).unwrap_or(fallback.normal);
        Fit {
            plane: Plane { point: x, normal },
            error: eig.eigenvalues[best].max(0.0),
        }
    }
}
