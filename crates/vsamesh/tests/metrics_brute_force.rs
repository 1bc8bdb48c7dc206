//! Metric formulas and best fits checked against brute force.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::{Matrix3, SymmetricEigen};
use rand::{Rng as _, SeedableRng};
use rand_pcg::Pcg64Mcg;
use vsamesh::geometry::{self, Vec3};
use vsamesh::metric::{self, FaceData, Metric, MetricKind, Moments, Plane, L2, L21};

fn rng(seed: u64) -> Pcg64Mcg {
    Pcg64Mcg::seed_from_u64(seed)
}

fn uniform(r: &mut Pcg64Mcg) -> f64 {
    (r.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

fn random_point(r: &mut Pcg64Mcg, scale: f64) -> Vec3 {
    [0, 1, 2].map(|_| (uniform(r) * 2.0 - 1.0) * scale)
}

/// Face data for a soup of triangles (no adjacency needed).
fn face_data(tris: &[[Vec3; 3]]) -> FaceData {
    let mut d = FaceData::default();
    for t in tris {
        let av = geometry::triangle_area_vector(t[0], t[1], t[2]);
        let a = geometry::norm(av);
        d.area.push(a);
        d.normal.push(geometry::normalize(av).unwrap_or([0.0; 3]));
        d.centroid.push(geometry::scale(
            geometry::add(geometry::add(t[0], t[1]), t[2]),
            1.0 / 3.0,
        ));
        let v = d.positions.len() as u32;
        d.positions.extend_from_slice(t);
        d.triangles.push([v, v + 1, v + 2]);
    }
    d
}

/// ∫_T d(x)² dA by subdividing T into n² congruent triangles and the centroid rule.
fn integrate_sq_distance(t: &[Vec3; 3], plane: &Plane, n: usize) -> f64 {
    let area = geometry::norm(geometry::triangle_area_vector(t[0], t[1], t[2]));
    let small = area / (n * n) as f64;
    let at = |i: f64, j: f64| {
        let (u, v) = (i / n as f64, j / n as f64);
        [0, 1, 2].map(|d| t[0][d] + u * (t[1][d] - t[0][d]) + v * (t[2][d] - t[0][d]))
    };
    let mut sum = 0.0;
    for i in 0..n {
        for j in 0..n - i {
            let (fi, fj) = (i as f64, j as f64);
            // upright sub-triangle centroid
            let c = at(fi + 1.0 / 3.0, fj + 1.0 / 3.0);
            sum += plane.signed_distance(c).powi(2) * small;
            if i + j + 1 < n {
                // inverted sub-triangle centroid
                let c = at(fi + 2.0 / 3.0, fj + 2.0 / 3.0);
                sum += plane.signed_distance(c).powi(2) * small;
            }
        }
    }
    sum
}

#[test]
fn l2_face_error_matches_numeric_integration_including_crossing_triangles() {
    let mut r = rng(1);
    let mut crossing = 0;
    for _ in 0..200 {
        let t = [
            random_point(&mut r, 1.0),
            random_point(&mut r, 1.0),
            random_point(&mut r, 1.0),
        ];
        let plane = Plane {
            point: random_point(&mut r, 0.3),
            normal: geometry::normalize(random_point(&mut r, 1.0)).unwrap(),
        };
        let d: Vec<f64> = t.iter().map(|&p| plane.signed_distance(p)).collect();
        if d.iter().any(|&x| x > 0.0) && d.iter().any(|&x| x < 0.0) {
            crossing += 1;
        }
        let data = face_data(&[t]);
        let exact = L2::face_error(&data, 0, &plane);
        let numeric = integrate_sq_distance(&t, &plane, 200);
        let scale = data.area[0] * d.iter().map(|x| x * x).fold(0.0, f64::max);
        assert!(
            (exact - numeric).abs() <= 1e-4 * scale + 1e-14,
            "exact {exact} numeric {numeric}"
        );
    }
    assert!(
        crossing > 40,
        "too few plane-crossing triangles tested: {crossing}"
    );
}

fn random_region(r: &mut Pcg64Mcg, n: usize) -> Vec<[Vec3; 3]> {
    // a noisy, roughly planar patch (tilted), with very unequal triangle sizes
    (0..n)
        .map(|_| {
            let c = [uniform(r) * 4.0 - 2.0, uniform(r) * 2.0 - 1.0, 0.0];
            let s = 0.05 + uniform(r) * uniform(r) * 0.8;
            let mut t = [0; 3].map(|_| {
                let p = geometry::add(c, geometry::scale(random_point(r, 1.0), s));
                [p[0], p[1], 0.3 * p[0] - 0.2 * p[1] + 0.1 * p[2]]
            });
            t.swap(0, 1);
            t
        })
        .collect()
}

fn moments_of(data: &FaceData) -> Moments {
    let mut m = Moments::default();
    for f in 0..data.len() {
        m.add(&data.face_moments(f));
    }
    m
}

#[test]
fn l2_fit_equals_pca_of_dense_area_uniform_sampling() {
    let mut r = rng(2);
    for trial in 0..5 {
        let tris = random_region(&mut r, 40);
        let data = face_data(&tris);
        let fallback = Plane {
            point: [0.0; 3],
            normal: [0.0, 0.0, 1.0],
        };
        let fit = L2::fit(&moments_of(&data), &fallback);
        // sample ~200k points area-uniformly
        let total: f64 = data.area.iter().sum();
        let mut pts = Vec::new();
        for (f, t) in tris.iter().enumerate() {
            let n = (data.area[f] / total * 200_000.0).round() as usize;
            for _ in 0..n {
                let (mut u, mut v) = (uniform(&mut r), uniform(&mut r));
                if u + v > 1.0 {
                    u = 1.0 - u;
                    v = 1.0 - v;
                }
                pts.push(
                    [0, 1, 2].map(|d| t[0][d] + u * (t[1][d] - t[0][d]) + v * (t[2][d] - t[0][d])),
                );
            }
        }
        let n = pts.len() as f64;
        let mean = [0, 1, 2].map(|d| pts.iter().map(|p| p[d]).sum::<f64>() / n);
        let mut c = Matrix3::zeros();
        for p in &pts {
            let q = geometry::sub(*p, mean);
            for i in 0..3 {
                for j in 0..3 {
                    c[(i, j)] += q[i] * q[j] / n;
                }
            }
        }
        let eig = SymmetricEigen::new(c);
        let i = eig.eigenvalues.imin();
        let v = eig.eigenvectors.column(i);
        let pca = [v[0], v[1], v[2]];
        let cos = geometry::dot(pca, fit.plane.normal).abs();
        assert!(cos > 1.0 - 1e-4, "trial {trial}: cos {cos}");
        assert!(
            geometry::distance(mean, fit.plane.point) < 1e-2,
            "trial {trial}"
        );
        // the moment error equals the exact sum of face errors against the fitted plane
        let direct: f64 = (0..data.len())
            .map(|f| L2::face_error(&data, f, &fit.plane))
            .sum();
        assert!(
            (direct - fit.error).abs() <= 1e-9 * direct.max(1e-12),
            "{direct} vs {}",
            fit.error
        );
        // and the fitted plane beats perturbed planes
        for _ in 0..50 {
            let p = Plane {
                point: geometry::add(fit.plane.point, random_point(&mut r, 1e-2)),
                normal: geometry::normalize(geometry::add(
                    fit.plane.normal,
                    random_point(&mut r, 1e-2),
                ))
                .unwrap(),
            };
            let e: f64 = (0..data.len()).map(|f| L2::face_error(&data, f, &p)).sum();
            assert!(e >= direct - 1e-12 * direct);
        }
    }
}

#[test]
fn l21_fit_minimizes_error_and_matches_moments() {
    let mut r = rng(3);
    for _ in 0..10 {
        let tris: Vec<[Vec3; 3]> = (0..30)
            .map(|_| {
                [
                    random_point(&mut r, 1.0),
                    random_point(&mut r, 1.0),
                    random_point(&mut r, 1.0),
                ]
            })
            .collect();
        let data = face_data(&tris);
        let fallback = Plane {
            point: [0.0; 3],
            normal: [0.0, 0.0, 1.0],
        };
        let fit = L21::fit(&moments_of(&data), &fallback);
        let err = |p: &Plane| {
            (0..data.len())
                .map(|f| L21::face_error(&data, f, p))
                .sum::<f64>()
        };
        let direct = err(&fit.plane);
        assert!((direct - fit.error).abs() <= 1e-9 * direct);
        for _ in 0..200 {
            let p = Plane {
                point: fit.plane.point,
                normal: geometry::normalize(geometry::add(
                    fit.plane.normal,
                    random_point(&mut r, 0.05),
                ))
                .unwrap(),
            };
            assert!(err(&p) >= direct - 1e-12);
        }
    }
}

#[test]
fn merged_moments_give_the_union_fit() {
    let mut r = rng(4);
    let a = random_region(&mut r, 20);
    let b = random_region(&mut r, 25);
    let (da, db) = (face_data(&a), face_data(&b));
    let all: Vec<_> = a.iter().chain(&b).copied().collect();
    let dab = face_data(&all);
    let fallback = Plane {
        point: [0.0; 3],
        normal: [0.0, 0.0, 1.0],
    };
    for kind in [MetricKind::L21, MetricKind::L2] {
        let merged = metric::fit(kind, &moments_of(&da).merged(&moments_of(&db)), &fallback);
        let union = metric::fit(kind, &moments_of(&dab), &fallback);
        assert!((merged.error - union.error).abs() <= 1e-10 * union.error.max(1e-12));
        assert!(geometry::dot(merged.plane.normal, union.plane.normal) > 1.0 - 1e-12);
    }
}

#[test]
fn zero_area_faces_never_produce_nan() {
    let t = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
    let data = face_data(&[t, t]);
    let fallback = Plane {
        point: [0.0; 3],
        normal: [0.0, 0.0, 1.0],
    };
    for kind in [MetricKind::L21, MetricKind::L2] {
        let fit = metric::fit(kind, &moments_of(&data), &fallback);
        assert!(fit.error.is_finite() && fit.error == 0.0);
        assert!(fit.plane.normal.iter().all(|c| c.is_finite()));
        assert!(fit.plane.point.iter().all(|c| c.is_finite()));
        assert_eq!(metric::face_error(kind, &data, 0, &fit.plane), 0.0);
    }
}

/// The closed-form least distortion (used to decide boundary moves) against the fitted
/// proxy's error, on random, nearly flat, curved and degenerate regions; and the fit's error
/// alone (merge costs) is the fit's, bit for bit.
#[test]
fn closed_form_energy_equals_the_fit_error() {
    let mut r = rng(7);
    let fallback = Plane {
        point: [0.0; 3],
        normal: [0.0, 0.0, 1.0],
    };
    let check = |m: &Moments, what: &str| {
        for (alone, fit) in [
            (L21::fit_error(m, &fallback), L21::fit(m, &fallback).error),
            (L2::fit_error(m, &fallback), L2::fit(m, &fallback).error),
        ] {
            assert_eq!(
                alone.to_bits(),
                fit.to_bits(),
                "{what}: {alone:e} vs {fit:e}"
            );
        }
        for (e, fit, noise) in [
            (
                L21::energy(m),
                L21::fit(m, &fallback).error,
                L21::energy_noise(m),
            ),
            (
                L2::energy(m),
                L2::fit(m, &fallback).error,
                L2::energy_noise(m),
            ),
        ] {
            assert!(
                (e - fit).abs() <= noise.max(1e-9 * fit),
                "{what}: closed form {e:e} vs fit {fit:e} (noise {noise:e})"
            );
        }
    };
    for trial in 0..40 {
        let n = 1 + trial % 13 * 5;
        let tris = random_region(&mut r, n);
        check(&moments_of(&face_data(&tris)), &format!("flat {trial}"));
        // a curved patch: points on a sphere of radius 1.5, far from the origin
        let curved: Vec<[Vec3; 3]> = (0..n)
            .map(|_| {
                let c = random_point(&mut r, 1.0);
                [0; 3].map(|_| {
                    let p = geometry::add(c, random_point(&mut r, 0.2));
                    let p = geometry::normalize(p).unwrap_or([1.0, 0.0, 0.0]);
                    geometry::add(geometry::scale(p, 1.5), [40.0, -7.0, 3.0])
                })
            })
            .collect();
        check(&moments_of(&face_data(&curved)), &format!("curved {trial}"));
    }
    // exactly planar (zero energy), a single triangle, nothing
    let plane: Vec<[Vec3; 3]> = (0..9)
        .map(|i| {
            let x = i as f64;
            [[x, 0.0, 2.0], [x + 1.0, 0.0, 2.0], [x, 1.0, 2.0]]
        })
        .collect();
    check(&moments_of(&face_data(&plane)), "plane");
    // a thin strip (two nearly equal least eigenvalues: Newton's slow case) and a round
    // blob (all three nearly equal)
    let strip: Vec<[Vec3; 3]> = (0..30)
        .map(|i| {
            let x = i as f64 * 0.3;
            let w = 1e-3 * (1.0 + (i % 3) as f64);
            [[x, 0.0, 0.0], [x + 0.3, w, 0.0], [x + 0.1, 0.0, w]]
        })
        .collect();
    check(&moments_of(&face_data(&strip)), "strip");
    let blob: Vec<[Vec3; 3]> = (0..60)
        .map(|_| [0; 3].map(|_| random_point(&mut r, 1.0)))
        .collect();
    check(&moments_of(&face_data(&blob)), "blob");
    check(&moments_of(&face_data(&plane[..1])), "one triangle");
    check(&Moments::default(), "empty");
}
