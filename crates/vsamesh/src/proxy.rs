//! Proxies as the library reports them.

use crate::geometry::{Plane, Vec3};

/// A region's planar proxy and its quality.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Proxy {
    /// `X_i`: a point of the plane — the region's (weighted) area barycenter, in input
    /// coordinates.
    pub center: Vec3,
    /// `N_i`: unit normal, oriented like the region's mean face normal.
    pub normal: Vec3,
    /// Total (unweighted) area of the region's faces.
    pub area: f64,
    /// The region's distortion `E(R_i, P_i)` in the chosen metric (weighted).
    pub error: f64,
    /// Number of faces in the region.
    pub faces: usize,
}

impl Proxy {
    /// The proxy's plane: through [`Proxy::center`] with normal [`Proxy::normal`].
    pub fn plane(&self) -> Plane {
        Plane {
            point: self.center,
            normal: self.normal,
        }
    }
}
