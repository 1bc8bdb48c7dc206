//! Distortion of a labelled mesh (paper §2.3): for a partition given as one label per face,
//! fit each region's best proxy under the chosen metric and sum the exact face errors,
//! `E = Σ_i Σ_{T ∈ R_i} E(T, P_i)`.
//!
//! The labels can come from anywhere — a PLY `proxy` face property, a labels file
//! ([`parse_labels`]), another program — so they need not be contiguous, and regions need not
//! be connected: the figure is the distortion the partition would have with optimal proxies,
//! the quantity VSA minimizes, and so comparable across tools.

use super::EvalError;
use crate::geometry;
use crate::mesh::TriMesh;
use crate::metric::{self, FaceData, MetricKind, Moments, Plane};

/// One region of a labelled mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct RegionDistortion {
    /// The label shared by the region's faces.
    pub label: u32,
    /// Number of faces.
    pub faces: usize,
    /// Total area.
    pub area: f64,
    /// `Σ_{T ∈ R} E(T, P)` against the region's best proxy `P`.
    pub error: f64,
    /// The best proxy, in input coordinates.
    pub proxy: Plane,
}

/// Result of [`distortion`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct DistortionReport {
    /// The metric used.
    pub metric: MetricKind,
    /// Total distortion: the sum of the regions' errors. L²,¹ in units of area, L² in units of
    /// area × length².
    pub error: f64,
    /// Total surface area.
    pub area: f64,
    /// The regions, by increasing label.
    pub regions: Vec<RegionDistortion>,
}

/// Distortion of the partition of `mesh` given by `labels` (`#F` entries, any `u32` values,
/// one region per distinct value) under `metric`. O(F log k).
///
/// Fails with [`EvalError::LabelCount`] when `labels.len()` differs from the face count.
pub fn distortion(
    mesh: &TriMesh,
    labels: &[u32],
    metric: MetricKind,
) -> Result<DistortionReport, EvalError> {
    let nf = mesh.num_faces();
    if labels.len() != nf {
        return Err(EvalError::LabelCount {
            expected: nf,
            got: labels.len(),
        });
    }
    let data = FaceData::from_mesh(mesh);
    let mut distinct = labels.to_vec();
    distinct.sort_unstable();
    distinct.dedup();
    let region: Vec<usize> = labels
        .iter()
        .map(|l| distinct.partition_point(|d| d < l))
        .collect();
    let k = distinct.len();

    let mut moments = vec![Moments::default(); k];
    let mut faces = vec![0usize; k];
    // the largest face of each region: its plane is the fit's fallback
    let mut largest: Vec<Option<usize>> = vec![None; k];
    for (f, &r) in region.iter().enumerate() {
        moments[r].add(&data.face_moments(f));
        faces[r] += 1;
        if largest[r].is_none_or(|g| data.area[f] > data.area[g]) {
            largest[r] = Some(f);
        }
    }
    let planes: Vec<Plane> = (0..k)
        .map(|r| {
            let fallback = match largest[r] {
                Some(f) => data.face_plane(f, [0.0, 0.0, 1.0]),
                None => Plane {
                    point: [0.0; 3],
                    normal: [0.0, 0.0, 1.0],
                },
            };
            metric::fit(metric, &moments[r], &fallback).plane
        })
        .collect();
    let mut error = vec![0.0; k];
    for (f, &r) in region.iter().enumerate() {
        error[r] += metric::face_error(metric, &data, f, &planes[r]);
    }
    let regions: Vec<RegionDistortion> = (0..k)
        .map(|r| RegionDistortion {
            label: distinct[r],
            faces: faces[r],
            area: moments[r].area,
            error: error[r],
            proxy: Plane {
                point: geometry::add(planes[r].point, data.origin),
                normal: planes[r].normal,
            },
        })
        .collect();
    Ok(DistortionReport {
        metric,
        error: error.iter().sum(),
        area: data.area.iter().sum(),
        regions,
    })
}

/// Parses a labels file ([`crate::mesh::per_face`]'s grammar: non-negative integers (< 2³²)
/// separated by whitespace or commas, one per face in face order; `#` starts a comment that
/// runs to the end of the line).
pub fn parse_labels(text: &str) -> Result<Vec<u32>, EvalError> {
    crate::mesh::per_face::parse_labels(text).map_err(|e| match e {
        crate::mesh::per_face::PerFaceError::BadToken { line, token, .. } => {
            EvalError::BadLabel { line, token }
        }
        // labels have no other failure
        other => EvalError::BadLabel {
            line: 0,
            token: other.to_string(),
        },
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::shapes;

    #[test]
    fn labels_file_syntax() {
        assert_eq!(
            parse_labels("0 1,2\n# comment\n3 # four\n\n 4\t5").unwrap(),
            vec![0, 1, 2, 3, 4, 5]
        );
        assert!(matches!(
            parse_labels("0\n1 -2"),
            Err(EvalError::BadLabel { line: 2, .. })
        ));
        assert!(matches!(
            parse_labels("4294967296"),
            Err(EvalError::BadLabel { line: 1, .. })
        ));
    }

    #[test]
    fn one_label_per_face_has_zero_error_and_counts_are_checked() {
        let mesh = shapes::icosphere(1);
        let labels: Vec<u32> = (0..mesh.num_faces() as u32).map(|f| 7 * f + 3).collect();
        for m in [MetricKind::L21, MetricKind::L2] {
            let r = distortion(&mesh, &labels, m).unwrap();
            assert_eq!(r.regions.len(), mesh.num_faces());
            assert!(r.error < 1e-12, "{m}: {}", r.error);
        }
        assert!(matches!(
            distortion(&mesh, &labels[1..], MetricKind::L21),
            Err(EvalError::LabelCount { .. })
        ));
    }
}
