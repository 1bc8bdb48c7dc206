//! The L² metric (paper eq. 1 and 3): the exact integral of the squared distance of the
//! triangle to the proxy plane, `E(T, P) = |T|/6 · (d1² + d2² + d3² + d1d2 + d1d3 + d2d3)` with
//! the *signed* distances `d_i` of the corners (so triangles crossing the plane are exact).
//!
//! Best fit (appendix B): `X` = area-weighted barycenter, `N` = eigenvector of the smallest
//! eigenvalue of the covariance `C = ∫ x xᵀ dA − A X Xᵀ`; the region error is that eigenvalue.

use super::{FaceData, Fit, Metric, MetricKind, Moments, Plane};
use crate::geometry;
use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// Packed L² face: with corner offsets `e_i = v_i − g` from the barycenter `g` (so `Σ e_i = 0`)
/// and `d_i = a + δ_i` (`a` the barycenter's signed distance, `δ_i = N·e_i`), the exact
/// integral reduces to `E = |T| (a² + Σδ_i²/12) = |T| a² + Nᵀ q N` with `q = |T|/12 Σ e_i e_iᵀ`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct L2Face {
    /// Barycenter (relative to [`FaceData::origin`]).
    pub g: [f32; 3],
    /// Weighted area.
    pub area: f32,
    /// `|T|/12 Σ e_i e_iᵀ` as `[xx, xy, xz, yy, yz, zz]`.
    pub q: [f32; 6],
}

/// The L² (squared distance) metric.
#[derive(Debug, Clone, Copy, Default)]
pub struct L2;

impl Metric for L2 {
    const KIND: MetricKind = MetricKind::L2;

    #[inline]
    fn face_error(data: &FaceData, f: usize, plane: &Plane) -> f64 {
        let [p, q, r] = data.corners(f);
        let d1 = plane.signed_distance(p);
        let d2 = plane.signed_distance(q);
        let d3 = plane.signed_distance(r);
        // the quadratic form is positive semi-definite; clamp rounding below zero
        (data.area[f] / 6.0 * (d1 * d1 + d2 * d2 + d3 * d3 + d1 * d2 + d1 * d3 + d2 * d3)).max(0.0)
    }

    type Packed = L2Face;
    /// `[nx, ny, nz, N·X]`.
    type PackedProxy = [f32; 4];

    #[inline]
    fn pack_face(data: &FaceData, f: usize) -> L2Face {
        let g = data.centroid[f];
        let a = data.area[f];
        let e = data.corners(f).map(|p| geometry::sub(p, g));
        let c = a / 12.0;
        let m = |i: usize, j: usize| {
            (c * (e[0][i] * e[0][j] + e[1][i] * e[1][j] + e[2][i] * e[2][j])) as f32
        };
        L2Face {
            g: g.map(|x| x as f32),
            area: a as f32,
            q: [m(0, 0), m(0, 1), m(0, 2), m(1, 1), m(1, 2), m(2, 2)],
        }
    }

    #[inline]
    fn pack_proxy(plane: &Plane) -> [f32; 4] {
        let n = plane.normal;
        [
            n[0] as f32,
            n[1] as f32,
            n[2] as f32,
            geometry::dot(n, plane.point) as f32,
        ]
    }

    #[inline]
    fn packed_error(face: &L2Face, p: &[f32; 4]) -> f32 {
        let (g, q) = (face.g, face.q);
        let a = p[0] * g[0] + p[1] * g[1] + p[2] * g[2] - p[3];
        let quad = q[0] * p[0] * p[0]
            + q[3] * p[1] * p[1]
            + q[5] * p[2] * p[2]
            + 2.0 * (q[1] * p[0] * p[1] + q[2] * p[0] * p[2] + q[4] * p[1] * p[2]);
        (face.area * a * a + quad).max(0.0)
    }

    /// The least eigenvalue of the covariance: Newton's method on the characteristic cubic
    /// from 0 (below the least root, where the cubic is concave and increasing, so the
    /// iterates rise to it without overshooting; two or three steps for the flat regions VSA
    /// makes), with the trigonometric solution where two eigenvalues nearly coincide and
    /// Newton slows down.
    fn energy(m: &Moments) -> f64 {
        if m.area <= 0.0 {
            return 0.0;
        }
        let (s, f, a) = (m.second, m.first, m.area);
        let c = [
            s[0] - f[0] * f[0] / a,
            s[1] - f[0] * f[1] / a,
            s[2] - f[0] * f[2] / a,
            s[3] - f[1] * f[1] / a,
            s[4] - f[1] * f[2] / a,
            s[5] - f[2] * f[2] / a,
        ];
        // λ³ − tλ² + mλ − d, with t the trace, m the sum of the principal 2×2 minors, d the
        // determinant
        let t = c[0] + c[3] + c[5];
        let minors =
            c[0] * c[3] - c[1] * c[1] + c[0] * c[5] - c[2] * c[2] + c[3] * c[5] - c[4] * c[4];
        let det = c[0] * (c[3] * c[5] - c[4] * c[4]) - c[1] * (c[1] * c[5] - c[4] * c[2])
            + c[2] * (c[1] * c[4] - c[3] * c[2]);
        if t <= 0.0 || det <= 0.0 {
            return 0.0;
        }
        let mut x = 0.0f64;
        for _ in 0..8 {
            let g = ((x - t) * x + minors) * x - det;
            let slope = (3.0 * x - 2.0 * t) * x + minors;
            if slope <= 0.0 {
                break;
            }
            let step = -g / slope;
            x += step;
            if step <= 1e-15 * t {
                return x.max(0.0);
            }
        }
        trigonometric_least_eigenvalue(&c)
    }

    #[inline]
    fn energy_noise(m: &Moments) -> f64 {
        1e-12 * (m.second[0] + m.second[3] + m.second[5]).abs()
    }

    /// [`L2::fit`]'s error from the eigenvalues alone: the same decomposition without the
    /// eigenvectors' accumulation gives the same eigenvalues bit for bit, at about half the
    /// cost.
    fn fit_error(m: &Moments, _fallback: &Plane) -> f64 {
        let Some(x) = m.barycenter() else {
            return 0.0;
        };
        let eigenvalues = covariance(m, x).symmetric_eigenvalues();
        eigenvalues[least(&eigenvalues)].max(0.0)
    }

    /// §3.4: the barycenter `X` and the eigenvector of the covariance (appendix B) with the
    /// least eigenvalue as `N`; the error is that eigenvalue.
    fn fit(m: &Moments, fallback: &Plane) -> Fit {
        let Some(x) = m.barycenter() else {
            return Fit {
                plane: *fallback,
                error: 0.0,
            };
        };
        let eig = SymmetricEigen::new(covariance(m, x));
        let best = least(&eig.eigenvalues);
        let v = eig.eigenvectors.column(best);
        let mut normal = [v[0], v[1], v[2]];
        // the eigenvector's sign is arbitrary: orient it like the region's mean face normal,
        // falling back to the previous proxy's normal (keeps proxies and output orientable)
        let reference = if geometry::norm(m.normal_sum) > 1e-12 * m.area {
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

/// The covariance `∫ x xᵀ dA − A X Xᵀ` of moments `m` with barycenter `x`.
fn covariance(m: &Moments, x: [f64; 3]) -> Matrix3<f64> {
    let s = m.second;
    let a = m.area;
    Matrix3::new(
        s[0] - a * x[0] * x[0],
        s[1] - a * x[0] * x[1],
        s[2] - a * x[0] * x[2],
        s[1] - a * x[0] * x[1],
        s[3] - a * x[1] * x[1],
        s[4] - a * x[1] * x[2],
        s[2] - a * x[0] * x[2],
        s[4] - a * x[1] * x[2],
        s[5] - a * x[2] * x[2],
    )
}

/// The index of the least of three eigenvalues (the first of equals).
fn least(eigenvalues: &Vector3<f64>) -> usize {
    let mut best = 0;
    for i in 1..3 {
        if eigenvalues[i] < eigenvalues[best] {
            best = i;
        }
    }
    best
}

/// The least eigenvalue of the symmetric 3×3 matrix `[xx, xy, xz, yy, yz, zz]`, by the
/// trigonometric solution of its characteristic cubic (clamped at 0).
fn trigonometric_least_eigenvalue(c: &[f64; 6]) -> f64 {
    let off = c[1] * c[1] + c[2] * c[2] + c[4] * c[4];
    let q = (c[0] + c[3] + c[5]) / 3.0;
    let (d0, d1, d2) = (c[0] - q, c[3] - q, c[5] - q);
    let p2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * off;
    if p2 <= 0.0 {
        return q.max(0.0);
    }
    let p = (p2 / 6.0).sqrt();
    // det((C − qI) / p) / 2
    let det = d0 * (d1 * d2 - c[4] * c[4]) - c[1] * (c[1] * d2 - c[4] * c[2])
        + c[2] * (c[1] * c[4] - d1 * c[2]);
    let r = (det / (2.0 * p * p * p)).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    (q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos()).max(0.0)
}
