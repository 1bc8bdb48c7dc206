//! Surface distances: closed forms, brute-force agreement, determinism.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use proptest::prelude::*;
use vsamesh::eval::{self, distance, Bvh, DistanceOptions, EvalError, SampleKind, Sampling};
use vsamesh::geometry::{self, Vec3};
use vsamesh::{shapes, TriMesh};

fn opts(samples: usize) -> DistanceOptions {
    let mut distance = DistanceOptions::default();
    distance.samples = samples;
    distance
}

fn scaled_about(mesh: &TriMesh, center: Vec3, s: f64) -> TriMesh {
    let p = mesh
        .positions()
        .iter()
        .map(|&p| geometry::add(center, geometry::scale(geometry::sub(p, center), s)))
        .collect();
    TriMesh::new(p, mesh.triangles().to_vec()).unwrap()
}

#[test]
fn parallel_unit_squares_at_distance_h() {
    let a = shapes::grid(8);
    for h in [1e-3, 0.25, 3.0] {
        let b = shapes::translated(&a, [0.0, 0.0, h]);
        let r = eval::hausdorff(&a, &b, &opts(20_000)).unwrap();
        for v in [r.hausdorff, r.mean, r.rms, r.a_to_b.max, r.b_to_a.mean] {
            assert!((v - h).abs() < 1e-12 * (1.0 + h), "h = {h}: got {v}");
        }
        assert!((r.hausdorff_relative - h / 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(r.a_to_b.samples, 20_000);
        assert_eq!(r.a_to_b.vertex_samples, 81);
        assert_eq!(r.a_to_b.edge_samples, 20_000);
        assert_eq!(r.hausdorff_upper, None);
        let mut bounded = opts(20_000);
        bounded.upper_bound = true;
        let u = eval::hausdorff(&a, &b, &bounded)
            .unwrap()
            .hausdorff_upper
            .unwrap();
        assert!((u - h).abs() < 1e-12 * (1.0 + h), "h = {h}: upper {u}");
        let mut faces = opts(20_000);
        faces.sampling = Sampling::Faces;
        let f = eval::hausdorff(&a, &b, &faces).unwrap();
        assert!((f.hausdorff - h).abs() < 1e-12 * (1.0 + h));
        assert_eq!(f.a_to_b.edge_samples, 0);
    }
}

#[test]
fn a_pyramid_apex_is_missed_by_face_samples_and_found_exactly_at_its_vertex() {
    // A: a square pyramid of height 1 (base included) over B, the unit square. The farthest
    // point of A from B is the apex, at distance exactly 1: a vertex, which no face sample
    // hits (the edge search of the Metro sampling reaches it too, up to rounding).
    let apex = [0.5, 0.5, 1.0];
    let p = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        apex,
    ];
    let t = vec![
        [0, 2, 1],
        [0, 3, 2],
        [0, 1, 4],
        [1, 2, 4],
        [2, 3, 4],
        [3, 0, 4],
    ];
    let a = TriMesh::new(p, t).unwrap();
    let b = shapes::grid(4);
    for sampling in [Sampling::Metro, Sampling::Faces] {
        let mut o = opts(10_000);
        o.sampling = sampling;
        let r = eval::hausdorff(&a, &b, &o).unwrap();
        assert_eq!(r.a_to_b.max, 1.0, "{sampling}");
        assert_eq!(r.a_to_b.max_at, apex);
        assert_eq!(r.a_to_b.max_on, SampleKind::Vertex);
        assert_eq!(r.hausdorff, 1.0);
    }
    let mut bare = opts(10_000);
    bare.include_vertices = false;
    bare.sampling = Sampling::Faces;
    let r = eval::hausdorff(&a, &b, &bare).unwrap();
    assert!(r.a_to_b.max < 1.0 && r.a_to_b.max > 0.9, "{}", r.a_to_b.max);
    assert_eq!(r.a_to_b.max_on, SampleKind::Face);
    let mut edges = opts(10_000);
    edges.include_vertices = false;
    let r = eval::hausdorff(&a, &b, &edges).unwrap();
    assert!((r.a_to_b.max - 1.0).abs() < 1e-15, "{}", r.a_to_b.max);
    assert_eq!(r.a_to_b.max_on, SampleKind::Edge);
}

#[test]
fn a_zero_area_needle_is_seen_by_edge_samples_only() {
    // B: the unit square plus a needle (a zero-area face) up to z = 1 at its center; A: the
    // square and its copy at z = 1. Along the needle the distance to A is min(z, 1 − z), largest
    // (1/2) at its middle: no face sample lies on the needle, its vertices are at distance 0,
    // and only the edge samples find it.
    let n = 4;
    let square = shapes::grid(n);
    let a = shapes::concat(&[square.clone(), shapes::translated(&square, [0.0, 0.0, 1.0])]);
    let (mut p, mut t) = square.into_parts();
    let base = p.iter().position(|q| *q == [0.5, 0.5, 0.0]).unwrap() as u32;
    p.push([0.5, 0.5, 1.0]);
    let tip = p.len() as u32 - 1;
    t.push([base, tip, tip]);
    let b = TriMesh::new(p, t).unwrap();
    let samples = 20_000;
    let mut faces = opts(samples);
    faces.sampling = Sampling::Faces;
    assert!(eval::hausdorff(&a, &b, &faces).unwrap().b_to_a.max < 1e-12);
    let r = eval::hausdorff(&a, &b, &opts(samples)).unwrap();
    // edges of the n × n grid: 2 n (n + 1) sides of length 1 / n and n² diagonals
    let length = 2.0 * (n * (n + 1)) as f64 / n as f64 + (n * n) as f64 * 2f64.sqrt() / n as f64;
    let spacing = (length + 1.0) / samples as f64;
    // the samples come within spacing / 2 of the middle, the search around the largest ones
    // within spacing / 8⁴
    assert!(
        r.b_to_a.max <= 0.5 && r.b_to_a.max >= 0.5 - spacing / 4096.0,
        "{}",
        r.b_to_a.max
    );
    assert_eq!(r.b_to_a.max_on, SampleKind::Edge);
}

#[test]
fn a_mesh_against_itself_is_at_distance_zero() {
    for mesh in [
        shapes::icosphere(3),
        shapes::torus(2.0, 0.5, 24, 12),
        shapes::cube(3),
    ] {
        let r = eval::hausdorff(&mesh, &mesh, &opts(50_000)).unwrap();
        assert!(r.hausdorff < 1e-12, "{}", r.hausdorff);
        assert!(r.rms < 1e-12);
    }
}

#[test]
fn unit_cube_against_a_slightly_larger_cube() {
    // B: the unit cube grown by e on every side. A → B: every point of A is e below the
    // parallel face of B. B → A: e over A's faces, up to √3·e at B's corners.
    let e = 0.01;
    let a = shapes::cube(4);
    let b = scaled_about(&a, [0.5; 3], 1.0 + 2.0 * e);
    let r = eval::hausdorff(&a, &b, &opts(400_000)).unwrap();
    assert!((r.a_to_b.max - e).abs() < 1e-12, "{}", r.a_to_b.max);
    assert!((r.a_to_b.mean - e).abs() < 1e-12);
    assert!(
        (r.b_to_a.max - 3f64.sqrt() * e).abs() < 1e-12,
        "{}",
        r.b_to_a.max
    );
    assert!((r.hausdorff - 3f64.sqrt() * e).abs() < 1e-12);
    // mean B → A over one face of side L = 1 + 2e: the inner unit square at distance e, four
    // e-wide strips at √(e² + t²), four e×e corners at √(e² + s² + t²)
    let strip = e * e / 2.0 * (2f64.sqrt() + 1f64.asinh());
    let n = 400;
    let mut corner = 0.0;
    for i in 0..n {
        for j in 0..n {
            let (s, t) = ((i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64);
            corner += (1.0 + s * s + t * t).sqrt();
        }
    }
    let corner = corner / (n * n) as f64 * e * e * e;
    let l = 1.0 + 2.0 * e;
    let mean = (e + 4.0 * strip + 4.0 * corner) / (l * l);
    assert!(
        (r.b_to_a.mean - mean).abs() < 1e-3 * mean,
        "{} vs {mean}",
        r.b_to_a.mean
    );
}

#[test]
fn sphere_against_its_inscribed_icosahedron() {
    // the largest gap is over the face centers: 1 − r_in, with r_in / R for the icosahedron
    let ico = shapes::icosphere(0);
    for p in ico.positions() {
        assert!((geometry::norm(*p) - 1.0).abs() < 1e-12);
    }
    let r_in = 3f64.sqrt() * (3.0 + 5f64.sqrt()) / 12.0 / ((10.0 + 2.0 * 5f64.sqrt()).sqrt() / 4.0);
    let expected = 1.0 - r_in;
    let sphere = shapes::icosphere(6);
    // the fine mesh sags below the sphere by at most (edge² / 8) ≈ 4e-5
    let r = eval::hausdorff(&ico, &sphere, &opts(200_000)).unwrap();
    assert!(
        (r.a_to_b.max - expected).abs() < 2e-4,
        "{} vs {expected}",
        r.a_to_b.max
    );
    assert!(
        (r.b_to_a.max - expected).abs() < 2e-4,
        "{} vs {expected}",
        r.b_to_a.max
    );
    assert!(r.mean < expected && r.mean > 0.0);
    // the certified bound holds the exact distance (less the sag), within 1 % of the estimate
    let mut bounded = opts(20_000);
    bounded.upper_bound = true;
    let r = eval::hausdorff(&ico, &sphere, &bounded).unwrap();
    let u = r.hausdorff_upper.unwrap();
    assert!(
        u >= expected - 4e-5 && u >= r.hausdorff,
        "{u} vs {expected}"
    );
    assert!(
        u <= (1.0 + eval::UPPER_BOUND_TOLERANCE) * r.hausdorff + 1e-15,
        "{u}"
    );
    assert!(r.a_to_b.max_upper.unwrap() <= u && r.b_to_a.max_upper.unwrap() <= u);
}

#[test]
fn the_upper_bound_holds_a_mesh_and_its_rotated_copy() {
    // a torus against itself turned by a small angle about its axis: no closed form, but the
    // bound is above a dense sampling of both sides and within 1 % of the default estimate
    let a = shapes::torus(1.0, 0.35, 24, 12);
    let (c, s) = (0.05f64.cos(), 0.05f64.sin());
    let p = a
        .positions()
        .iter()
        .map(|q| [c * q[0] - s * q[1], s * q[0] + c * q[1], q[2]])
        .collect();
    let b = TriMesh::new(p, a.triangles().to_vec()).unwrap();
    let mut bounded = DistanceOptions::default();
    bounded.upper_bound = true;
    let r = eval::hausdorff(&a, &b, &bounded).unwrap();
    let dense = eval::hausdorff(&a, &b, &opts(500_000)).unwrap();
    let u = r.hausdorff_upper.unwrap();
    assert!(u >= dense.hausdorff, "{u} vs {}", dense.hausdorff);
    assert!(u <= 1.01 * r.hausdorff + 1e-15, "{u} vs {}", r.hausdorff);
}

#[test]
fn results_do_not_depend_on_threads_and_follow_the_seed() {
    let a = shapes::icosphere(3);
    let b = scaled_about(&shapes::torus(1.0, 0.3, 20, 10), [0.0; 3], 1.1);
    for sampling in [Sampling::Metro, Sampling::Faces] {
        let run = |threads: usize, seed: u64| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                eval::hausdorff(&a, &b, &{
                    let mut distance = DistanceOptions::default();
                    distance.samples = 30_000;
                    distance.seed = seed;
                    distance.sampling = sampling;
                    distance.upper_bound = true;
                    distance
                })
                .unwrap()
            })
        };
        let one = run(1, 5);
        assert_eq!(one, run(2, 5));
        assert_eq!(one, run(3, 5));
        assert_ne!(one.mean, run(2, 6).mean);
    }
}

#[test]
fn invalid_inputs_are_typed_errors() {
    let a = shapes::grid(2);
    assert!(matches!(
        eval::hausdorff(&a, &a, &opts(0)),
        Err(EvalError::InvalidOption {
            name: "samples",
            ..
        })
    ));
    let flat = TriMesh::new(
        vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
        vec![[0, 1, 2]],
    )
    .unwrap();
    assert!(matches!(
        eval::hausdorff(&a, &flat, &opts(10)),
        Err(EvalError::ZeroArea { mesh: "B", .. })
    ));
    assert!(matches!(
        eval::hausdorff(&flat, &a, &opts(10)),
        Err(EvalError::ZeroArea { mesh: "A", .. })
    ));
}

#[test]
fn degenerate_faces_in_the_target_are_measured_as_segments() {
    // B = a unit square plus a zero-area sliver sticking up to z = 1 along an edge
    let p = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let b = TriMesh::new(p, vec![[0, 1, 2], [0, 2, 3], [0, 4, 4]]).unwrap();
    let a = shapes::translated(&shapes::grid(1), [-2.0, 0.0, 1.0]);
    let r = eval::hausdorff(&a, &b, &opts(5_000)).unwrap();
    // the closest point of B to A's corner (-1, 0, 1) is the sliver's tip (0, 0, 1)
    assert!(r.a_to_b.max.is_finite());
    let bvh = Bvh::new(&b);
    let q = bvh.closest([-1.0, 0.0, 1.0], None);
    assert!((q.distance2 - 1.0).abs() < 1e-15);
    assert_eq!(q.face, 2);
}

/// Independent reference: project onto the plane if the projection is inside (signed areas),
/// else the nearest of the three edges.
fn reference_distance2(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> f64 {
    let seg = |s: Vec3, t: Vec3| {
        geometry::norm2(geometry::sub(
            p,
            distance::closest_point_on_segment(p, s, t),
        ))
    };
    let edges = seg(a, b).min(seg(b, c)).min(seg(c, a));
    let n = geometry::cross(geometry::sub(b, a), geometry::sub(c, a));
    let Some(u) = geometry::normalize(n) else {
        return edges;
    };
    let h = geometry::dot(u, geometry::sub(p, a));
    let q = geometry::sub(p, geometry::scale(u, h));
    let side = |s: Vec3, t: Vec3| {
        geometry::dot(u, geometry::cross(geometry::sub(t, s), geometry::sub(q, s)))
    };
    if side(a, b) >= 0.0 && side(b, c) >= 0.0 && side(c, a) >= 0.0 {
        h * h
    } else {
        edges
    }
}

fn coord() -> impl Strategy<Value = f64> {
    -4.0f64..4.0
}

fn point() -> impl Strategy<Value = Vec3> {
    [coord(), coord(), coord()]
}

/// A random triangle soup, with some triangles made degenerate on purpose (a repeated corner,
/// collinear corners).
fn soup() -> impl Strategy<Value = TriMesh> {
    prop::collection::vec((point(), point(), point(), 0u8..6), 1..60).prop_map(|tris| {
        let mut positions = Vec::new();
        let mut triangles = Vec::new();
        for (a, b, c, kind) in tris {
            let c = match kind {
                0 => a,
                1 => geometry::add(a, geometry::scale(geometry::sub(b, a), 2.0)),
                _ => c,
            };
            let base = positions.len() as u32;
            positions.extend([a, b, c]);
            triangles.push([base, base + 1, base + 2]);
        }
        TriMesh::new(positions, triangles).unwrap()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn ericson_agrees_with_the_reference(p in point(), a in point(), b in point(), c in point()) {
        let d2 = distance::point_triangle_distance2(p, a, b, c);
        let r2 = reference_distance2(p, a, b, c);
        let scale = 1.0 + geometry::norm2(geometry::sub(p, a));
        prop_assert!((d2 - r2).abs() <= 1e-9 * scale, "{d2} vs {r2}");
        let q = distance::closest_point_on_triangle(p, a, b, c);
        // the closest point lies on the triangle
        prop_assert!(reference_distance2(q, a, b, c) <= 1e-18 * scale * scale);
    }

    #[test]
    fn bvh_equals_brute_force(mesh in soup(), queries in prop::collection::vec(point(), 1..40)) {
        let bvh = Bvh::new(&mesh);
        let mut hint = None;
        for p in queries {
            let brute = (0..mesh.num_faces())
                .map(|f| {
                    let [a, b, c] = mesh.corners(f);
                    distance::point_triangle_distance2(p, a, b, c)
                })
                .fold(f64::INFINITY, f64::min);
            let q = bvh.closest(p, hint);
            prop_assert_eq!(q.distance2, brute);
            let [a, b, c] = mesh.corners(q.face as usize);
            prop_assert_eq!(distance::point_triangle_distance2(p, a, b, c), brute);
            hint = Some(q.face);
        }
    }

    #[test]
    fn sampled_distance_is_exact_per_sample(mesh in soup(), seed in 0u64..1000) {
        // every one-sided statistic is bounded by the brute-force distances of the samples
        prop_assume!(mesh.area() > 1e-9);
        let target = shapes::icosphere(1);
        let bvh = Bvh::new(&target);
        let s = eval::sample_surface(&mesh, 300, seed).unwrap();
        let mut o =DistanceOptions::default();
        o.samples = 300;
        o.seed = seed;
        o.include_vertices = false;
        o.sampling = Sampling::Faces;
        let r = eval::one_sided(&mesh, &bvh, &o, mesh.diagonal()).unwrap();
        let d: Vec<f64> = s.points.iter().map(|&p| {
            (0..target.num_faces()).map(|f| {
                let [a, b, c] = target.corners(f);
                distance::point_triangle_distance2(p, a, b, c)
            }).fold(f64::INFINITY, f64::min).sqrt()
        }).collect();
        let max = d.iter().copied().fold(0.0, f64::max);
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        prop_assert_eq!(r.max, max);
        prop_assert!((r.mean - mean).abs() <= 1e-12 * (1.0 + mean));
    }
}

proptest! {
    // each case refines a bound over up to 60 large random triangles: fewer cases
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn the_upper_bound_is_above_every_sample(mesh in soup(), seed in 0u64..1000) {
        // certified up to rounding: samples may lie an ulp off their triangle
        prop_assume!(mesh.area() > 1e-9);
        let above = |u: f64, x: f64| u >= x * (1.0 - 1e-12);
        let target = shapes::icosphere(1);
        let mut o =DistanceOptions::default();
        o.samples = 500;
        o.seed = seed;
        o.upper_bound = true;
        let r = eval::hausdorff(&mesh, &target, &o).unwrap();
        let (ab, ba) = (r.a_to_b.max_upper.unwrap(), r.b_to_a.max_upper.unwrap());
        prop_assert!(above(r.hausdorff_upper.unwrap(), r.hausdorff));
        prop_assert!(above(ab, r.a_to_b.max) && above(ba, r.b_to_a.max), "{r:?}");
        // denser samples of the soup, another seed: still below the bound
        let mut dense =DistanceOptions::default();
        dense.samples = 5000;
        dense.seed = seed + 1;
        let d = eval::hausdorff(&mesh, &target, &dense).unwrap();
        prop_assert!(above(ab, d.a_to_b.max) && above(ba, d.b_to_a.max), "{r:?} {d:?}");
    }
}
