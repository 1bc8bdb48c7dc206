//! Distortion of labelled meshes: known answers, agreement with the approximator, invariances.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use vsamesh::eval::{self, EvalError};
use vsamesh::geometry;
use vsamesh::{shapes, Approximator, MetricKind, ModelOptions, Seeding, TriMesh};

const METRICS: [MetricKind; 2] = [MetricKind::L21, MetricKind::L2];

/// Label each face of an axis-aligned box by the side it lies on.
fn side_labels(mesh: &TriMesh) -> Vec<u32> {
    (0..mesh.num_faces())
        .map(|f| {
            let [a, b, c] = mesh.corners(f);
            let n = geometry::cross(geometry::sub(b, a), geometry::sub(c, a));
            let axis = (0..3)
                .max_by(|&i, &j| n[i].abs().total_cmp(&n[j].abs()))
                .unwrap();
            (2 * axis + usize::from(n[axis] > 0.0)) as u32
        })
        .collect()
}

#[test]
fn a_cube_labelled_by_sides_has_zero_distortion() {
    let mesh = shapes::cube(3);
    let labels = side_labels(&mesh);
    for m in METRICS {
        let r = eval::distortion(&mesh, &labels, m).unwrap();
        assert_eq!(r.regions.len(), 6);
        assert!(r.error < 1e-12, "{m}: {}", r.error);
        assert!((r.area - 6.0).abs() < 1e-12);
        for reg in &r.regions {
            assert_eq!(reg.faces, 18);
            assert!((reg.area - 1.0).abs() < 1e-12);
        }
    }
}

#[test]
fn one_label_gives_the_known_single_proxy_error() {
    // two unit squares meeting at a right angle: L2,1 with one proxy at the mean normal
    // (1, 0, 1)/√2 gives 2 · |n − N|² = 2 (2 − √2)
    let p = vec![
        [0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 1.0, 1.0],
    ];
    // z = 0 square with normal +z, x = 0 square with normal +x
    let t = vec![[0, 2, 3], [0, 3, 1], [0, 1, 5], [0, 5, 4]];
    let mesh = TriMesh::new(p, t).unwrap();
    let r = eval::distortion(&mesh, &[9; 4], MetricKind::L21).unwrap();
    assert!(
        (r.error - 2.0 * (2.0 - 2f64.sqrt())).abs() < 1e-12,
        "{}",
        r.error
    );
    let n = r.regions[0].proxy.normal;
    assert!((n[0] - 0.5f64.sqrt()).abs() < 1e-12 && (n[2] - 0.5f64.sqrt()).abs() < 1e-12);
    // L2: the covariance about the barycenter (1/4, 1/2, 1/4) has eigenvalues 1/12 (normal
    // (1, 0, 1)/√2), 1/6 (y) and 1/3; the error is the smallest
    let l2 = eval::distortion(&mesh, &[0; 4], MetricKind::L2).unwrap();
    assert!((l2.error - 1.0 / 12.0).abs() < 1e-12, "{}", l2.error);
    let n = l2.regions[0].proxy.normal;
    assert!((n[0] - 0.5f64.sqrt()).abs() < 1e-9 && (n[2] - 0.5f64.sqrt()).abs() < 1e-9);
    let x = l2.regions[0].proxy.point;
    assert!((x[0] - 0.25).abs() < 1e-12 && (x[1] - 0.5).abs() < 1e-12);
}

#[test]
fn agrees_with_the_approximator_on_its_own_partition() {
    for (mesh, k) in [
        (shapes::icosphere(3), 24),
        (shapes::torus(2.0, 0.6, 32, 16), 40),
        (shapes::translated(&shapes::cube(4), [1e6, -2e6, 5e5]), 11),
    ] {
        for m in METRICS {
            let mut ap = Approximator::new(&mesh, &{
                let mut model = ModelOptions::default();
                model.metric = m;
                model
            })
            .unwrap();
            ap.seed(k, Seeding::Hierarchical, 1).unwrap();
            ap.run(5).unwrap();
            let r = eval::distortion(&mesh, &ap.labels(), m).unwrap();
            let want = ap.error();
            assert_eq!(r.regions.len(), k);
            assert!(
                (r.error - want).abs() <= 1e-9 * want.max(1e-12) + 1e-12,
                "{m} k={k}: {} vs {want}",
                r.error
            );
        }
    }
}

#[test]
fn invariant_under_relabelling_face_order_and_translation() {
    let mesh = shapes::torus(1.0, 0.4, 24, 12);
    let mut ap = Approximator::new(&mesh, &ModelOptions::default()).unwrap();
    ap.seed(15, Seeding::Random, 3).unwrap();
    ap.run(3).unwrap();
    let labels = ap.labels();
    // arbitrary sparse label values
    let sparse: Vec<u32> = labels
        .iter()
        .map(|&l| l.wrapping_mul(2_654_435_761) ^ 0xdead)
        .collect();
    // reversed face order
    let (p, t) = mesh.clone().into_parts();
    let rev = TriMesh::new(p, t.iter().rev().copied().collect()).unwrap();
    let rev_labels: Vec<u32> = labels.iter().rev().copied().collect();
    let moved = shapes::translated(&mesh, [123.0, -45.0, 6.0]);
    for m in METRICS {
        let base = eval::distortion(&mesh, &labels, m).unwrap().error;
        for other in [
            eval::distortion(&mesh, &sparse, m).unwrap().error,
            eval::distortion(&rev, &rev_labels, m).unwrap().error,
            eval::distortion(&moved, &labels, m).unwrap().error,
        ] {
            assert!(
                (other - base).abs() <= 1e-9 * base,
                "{m}: {other} vs {base}"
            );
        }
    }
}

#[test]
fn label_count_mismatch_and_degenerate_faces() {
    let mesh = shapes::grid(2);
    assert_eq!(
        eval::distortion(&mesh, &[0; 3], MetricKind::L2),
        Err(EvalError::LabelCount {
            expected: 8,
            got: 3
        })
    );
    // a zero-area face alone in its region contributes nothing and does not poison the rest
    let p = vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [2.0, 0.0, 0.0]];
    let m = TriMesh::new(p, vec![[0, 1, 2], [0, 1, 3]]).unwrap();
    for metric in METRICS {
        let r = eval::distortion(&m, &[0, 1], metric).unwrap();
        assert_eq!(r.error, 0.0);
        assert!(r
            .regions
            .iter()
            .all(|g| g.proxy.normal.iter().all(|c| c.is_finite())));
    }
}
