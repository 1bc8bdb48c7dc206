//! Proxies drawn as ellipses (the paper's Fig. 1): each region summarised by the ellipse of
//! the same second moments in its proxy's plane.

use super::Approximator;
use crate::geometry::{self, Vec3};

/// A region's ellipse in its proxy's plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProxyEllipse {
    /// The region's (unweighted) area barycenter, in input coordinates.
    pub center: Vec3,
    /// The proxy's unit normal.
    pub normal: Vec3,
    /// Unit in-plane axis directions, major first (both orthogonal to `normal`).
    pub axes: [Vec3; 2],
    /// Semi-axis lengths, major first (`radii[0] >= radii[1] >= 0`): twice the standard
    /// deviations of the region's area along `axes`, so that a flat disc or ellipse region
    /// gets its own outline back.
    pub radii: [f64; 2],
}

/// A unit vector orthogonal to the unit vector `n`.
fn perpendicular(n: Vec3) -> Vec3 {
    let a = if n[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    geometry::normalize(geometry::cross(n, a)).unwrap_or([0.0, 0.0, 1.0])
}

impl Approximator {
    /// One ellipse per proxy, in label order (empty before seeding): the region's triangles'
    /// exact area second moments (`∫ x xᵀ dA = A/12 (Σ vᵢvᵢᵀ + s sᵀ)`, `s = Σ vᵢ`), projected
    /// into the proxy plane and diagonalised. Unweighted by painting. O(F + k).
    pub fn proxy_ellipses(&self) -> Vec<ProxyEllipse> {
        let k = self.num_proxies();
        // per region: area, ∫x dA, ∫x xᵀ dA (xx, yy, zz, xy, xz, yz)
        let mut acc = vec![[0.0f64; 10]; k];
        let (data, area) = (&self.data, self.raw_area());
        for (f, &l) in self.labels.iter().enumerate() {
            let a = area[f];
            if a <= 0.0 {
                continue;
            }
            let v = data.triangles[f].map(|i| data.positions[i as usize]);
            let s = geometry::add(geometry::add(v[0], v[1]), v[2]);
            let m = |i: usize, j: usize| {
                (v[0][i] * v[0][j] + v[1][i] * v[1][j] + v[2][i] * v[2][j] + s[i] * s[j]) * a / 12.0
            };
            let r = &mut acc[l as usize];
            r[0] += a;
            for (d, &sd) in s.iter().enumerate() {
                r[1 + d] += a * sd / 3.0;
            }
            r[4] += m(0, 0);
            r[5] += m(1, 1);
            r[6] += m(2, 2);
            r[7] += m(0, 1);
            r[8] += m(0, 2);
            r[9] += m(1, 2);
        }
        self.planes
            .iter()
            .zip(&acc)
            .map(|(plane, r)| {
                let n = plane.normal;
                let u = perpendicular(n);
                let w = geometry::cross(n, u);
                if r[0] <= 0.0 {
                    return ProxyEllipse {
                        center: geometry::add(plane.point, self.data.origin),
                        normal: n,
                        axes: [u, w],
                        radii: [0.0; 2],
                    };
                }
                let c = [r[1] / r[0], r[2] / r[0], r[3] / r[0]];
                // covariance about the barycenter
                let cov = |i: usize, j: usize| {
                    let idx = match (i.min(j), i.max(j)) {
                        (0, 0) => 4,
                        (1, 1) => 5,
                        (2, 2) => 6,
                        (0, 1) => 7,
                        (0, 2) => 8,
                        _ => 9,
                    };
                    r[idx] / r[0] - c[i] * c[j]
                };
                let quad = |a: Vec3, b: Vec3| {
                    let mut q = 0.0;
                    for (i, &ai) in a.iter().enumerate() {
                        for (j, &bj) in b.iter().enumerate() {
                            q += ai * cov(i, j) * bj;
                        }
                    }
                    q
                };
                let (a, b, d) = (quad(u, u), quad(u, w), quad(w, w));
                let mean = 0.5 * (a + d);
                let rad = (0.25 * (a - d) * (a - d) + b * b).sqrt();
                let theta = 0.5 * (2.0 * b).atan2(a - d);
                let (cs, sn) = (theta.cos(), theta.sin());
                let major = geometry::add(geometry::scale(u, cs), geometry::scale(w, sn));
                let minor = geometry::cross(n, major);
                ProxyEllipse {
                    center: geometry::add(c, self.data.origin),
                    normal: n,
                    axes: [major, minor],
                    radii: [
                        2.0 * (mean + rad).max(0.0).sqrt(),
                        2.0 * (mean - rad).max(0.0).sqrt(),
                    ],
                }
            })
            .collect()
    }
}
