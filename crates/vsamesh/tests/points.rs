//! Point clouds end to end: closed-form answers, determinism, bad inputs.

#![allow(clippy::unwrap_used)]

use vsamesh::points::{
    partition_points, NormalSource, PointCloud, PointError, PointOptions, PointPartition,
};
use vsamesh::{MetricKind, Seeding};

/// A deterministic generator: uniform in [0, 1), and standard normal (Box–Muller).
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// `m × m` points at cell centres on each face of the unit cube, with the face normals; the
/// face of point `i` is `i / m²` (order −x, +x, −y, +y, −z, +z).
fn cube_points(m: usize) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let (mut p, mut n) = (Vec::new(), Vec::new());
    for axis in 0..3 {
        for side in [0.0, 1.0] {
            for i in 0..m {
                for j in 0..m {
                    let (u, v) = ((i as f64 + 0.5) / m as f64, (j as f64 + 0.5) / m as f64);
                    let mut q = [0.0; 3];
                    q[axis] = side;
                    q[(axis + 1) % 3] = u;
                    q[(axis + 2) % 3] = v;
                    p.push(q);
                    let mut nn = [0.0; 3];
                    nn[axis] = if side == 0.0 { -1.0 } else { 1.0 };
                    n.push(nn);
                }
            }
        }
    }
    (p, n)
}

fn options(k: usize, metric: MetricKind) -> PointOptions {
    let mut o = PointOptions::default();
    o.partition.k = Some(k);
    o.partition.model.metric = metric;
    o
}

/// Every region is exactly one face, and each proxy is that face's plane.
fn assert_cube_faces(p: &PointPartition, m: usize) {
    assert_eq!(p.k(), 6);
    let per_face = m * m;
    for f in 0..6 {
        let l = p.labels[f * per_face];
        assert!(
            p.labels[f * per_face..(f + 1) * per_face]
                .iter()
                .all(|&x| x == l),
            "face {f} is split"
        );
        let q = &p.proxies[l as usize];
        let axis = f / 2;
        let side = (f % 2) as f64;
        assert!((q.normal[axis].abs() - 1.0).abs() < 1e-9, "{:?}", q.normal);
        assert!((q.center[axis] - side).abs() < 1e-9, "{:?}", q.center);
        assert!(
            q.rms < 1e-9 && q.max_distance < 1e-9,
            "{} {}",
            q.rms,
            q.max_distance
        );
        assert_eq!(q.points, per_face);
        // the extent is the face's cell-centre square
        let s = 1.0 - 1.0 / m as f64;
        assert!((q.extent_area - s * s).abs() < 1e-9, "{}", q.extent_area);
        assert_eq!(q.extent.len(), 4);
    }
    let mut labels: Vec<u32> = (0..6).map(|f| p.labels[f * per_face]).collect();
    labels.sort_unstable();
    assert_eq!(labels, vec![0, 1, 2, 3, 4, 5]);
}

#[test]
fn cube_face_points_give_six_exact_planes_at_k_6() {
    let m = 12;
    let (pos, nrm) = cube_points(m);
    // L2 with estimated normals: the L2 error sees distances only
    let cloud = PointCloud::new(pos.clone(), None).unwrap();
    let p = partition_points(&cloud, &options(6, MetricKind::L2)).unwrap();
    assert!(p.estimated_normals);
    assert_cube_faces(&p, m);
    assert!(p.error < 1e-12, "{}", p.error);
    // L2,1 with the exact normals given
    let cloud = PointCloud::new(pos, Some(nrm)).unwrap();
    let p = partition_points(&cloud, &options(6, MetricKind::L21)).unwrap();
    assert!(!p.estimated_normals);
    assert_cube_faces(&p, m);
    assert!(p.error < 1e-12, "{}", p.error);
}

#[test]
fn estimated_cube_normals_point_outwards_and_l21_finds_the_faces() {
    let m = 12;
    let (pos, exact) = cube_points(m);
    let cloud = PointCloud::new(pos, None).unwrap();
    let p = partition_points(&cloud, &options(6, MetricKind::L21)).unwrap();
    // away from the edges the PCA normal is the face normal, oriented outwards
    let mut agree = 0;
    for (n, e) in p.normals.iter().zip(&exact) {
        let c: f64 = (0..3).map(|d| n[d] * e[d]).sum();
        assert!(c > 0.0, "{n:?} vs {e:?}");
        if c > 1.0 - 1e-9 {
            agree += 1;
        }
    }
    // (points 2 cells or more from an edge have no neighbour on another face)
    assert!(agree >= 6 * (m - 4) * (m - 4), "{agree}");
    // each proxy is a face plane
    for q in &p.proxies {
        let axis = (0..3)
            .max_by(|&a, &b| q.normal[a].abs().total_cmp(&q.normal[b].abs()))
            .unwrap();
        assert!(q.normal[axis].abs() > 0.999, "{:?}", q.normal);
    }
}

#[test]
fn noisy_plane_rms_is_the_noise() {
    let sigma = 0.002;
    let mut rng = Rng(42);
    let pos: Vec<[f64; 3]> = (0..20_000)
        .map(|_| [rng.uniform(), rng.uniform(), sigma * rng.normal()])
        .collect();
    let cloud = PointCloud::new(pos, None).unwrap();
    for metric in [MetricKind::L2, MetricKind::L21] {
        let mut o = options(1, metric);
        o.neighbors = 20;
        let p = partition_points(&cloud, &o).unwrap();
        let q = &p.proxies[0];
        // sampling error of an RMS over 20 000 points: ~0.5 %
        assert!(
            (q.rms / sigma - 1.0).abs() < 0.03,
            "{metric}: rms {}",
            q.rms
        );
        assert!(q.normal[2].abs() > 0.999, "{:?}", q.normal);
        assert!((q.area - 1.0).abs() < 0.15, "area {}", q.area);
    }
}

#[test]
fn uneven_sampling_does_not_move_the_ridge() {
    // a roof: two planes z = ±x·0.5 meeting at x = 0, the left one 16x more densely sampled
    let mut rng = Rng(9);
    let mut pos = Vec::new();
    for _ in 0..8000 {
        let (x, y) = (-rng.uniform(), rng.uniform());
        pos.push([x, y, 0.5 * x]);
    }
    for _ in 0..500 {
        let (x, y) = (rng.uniform(), rng.uniform());
        pos.push([x, y, -0.5 * x]);
    }
    let cloud = PointCloud::new(pos.clone(), None).unwrap();
    // L2,1 (the default). L2 from this start falls into a 3-cycle of flood iterations (a
    // region's seed walled in by its neighbour), a limitation of the Lloyd loop, not of the
    // weights: with uniform weights it happens to start elsewhere.
    let p = partition_points(&cloud, &options(2, MetricKind::L21)).unwrap();
    let left = p.labels[0];
    let wrong = (0..pos.len())
        .filter(|&i| (pos[i][0] < 0.0) != (p.labels[i] == left))
        .count();
    // the few points at the ridge whose PCA neighbourhood spans both planes
    assert!(wrong <= 10, "{wrong} points on the wrong side");
    // both halves have area sqrt(1.25): the density weights make them weigh the same
    for q in &p.proxies {
        assert!((q.area / 1.25f64.sqrt() - 1.0).abs() < 0.2, "{}", q.area);
    }
}

#[test]
fn density_weights_keep_uneven_sampling_from_biasing_the_fit() {
    // the paper's Fig. 4 argument, on points: an arc of cylinder (angles -60..60 degrees about
    // the y axis, normals radial) sampled 16x more densely on its negative half. Its L2,1
    // proxy normal is the area-weighted mean normal: +x by symmetry. Counting points instead
    // tilts it towards the dense half.
    let mut rng = Rng(17);
    let mut pos = Vec::new();
    let deg = std::f64::consts::PI / 180.0;
    for (count, lo) in [(16_000, -60.0), (1000, 0.0)] {
        for _ in 0..count {
            let t = (lo + 60.0 * rng.uniform()) * deg;
            pos.push([t.cos(), rng.uniform() * 2.0, t.sin()]);
        }
    }
    let cloud = PointCloud::new(pos, None).unwrap();
    let tilt = |density_weights: bool| {
        let mut o = options(1, MetricKind::L21);
        o.density_weights = density_weights;
        let p = partition_points(&cloud, &o).unwrap();
        let n = p.proxies[0].normal;
        n[2].atan2(n[0]) / deg
    };
    let (weighted, counted) = (tilt(true), tilt(false));
    assert!(
        weighted.abs() < 2.0,
        "area-weighted tilt {weighted} degrees"
    );
    assert!(counted < -20.0, "point-counted tilt {counted} degrees");
}

#[test]
fn partitions_do_not_depend_on_the_number_of_threads() {
    let (pos, _) = cube_points(10);
    let mut rng = Rng(5);
    let pos: Vec<[f64; 3]> = pos
        .iter()
        .map(|p| p.map(|v| v + 0.002 * rng.normal()))
        .collect();
    let cloud = PointCloud::new(pos, None).unwrap();
    let run = |threads: usize, metric| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut o = options(9, metric);
        o.partition.seeding = Seeding::Hierarchical;
        pool.install(|| partition_points(&cloud, &o).unwrap())
    };
    for metric in [MetricKind::L2, MetricKind::L21] {
        let (a, b) = (run(1, metric), run(2, metric));
        assert_eq!(a.labels, b.labels);
        assert_eq!(a.proxies, b.proxies);
        assert_eq!(a.normals, b.normals);
        assert_eq!(a.areas, b.areas);
        assert_eq!(a.history, b.history);
        assert_eq!(a.error.to_bits(), b.error.to_bits());
    }
}

#[test]
fn duplicates_are_merged_and_share_their_label() {
    let (pos, _) = cube_points(8);
    let n = pos.len();
    let mut doubled = pos.clone();
    doubled.extend(pos.iter().rev().copied());
    let a = partition_points(
        &PointCloud::new(pos, None).unwrap(),
        &options(6, MetricKind::L2),
    )
    .unwrap();
    let b = partition_points(
        &PointCloud::new(doubled, None).unwrap(),
        &options(6, MetricKind::L2),
    )
    .unwrap();
    assert_eq!(b.duplicates, n);
    assert_eq!(&b.labels[..n], &a.labels[..]);
    for i in 0..n {
        assert_eq!(b.labels[2 * n - 1 - i], b.labels[i]);
    }
    assert_eq!(a.error, b.error);
}

#[test]
fn bad_inputs_are_clear_errors() {
    let (pos, _) = cube_points(4);
    let cloud = PointCloud::new(pos.clone(), None).unwrap();
    let msg = |r: Result<PointPartition, PointError>| r.unwrap_err().to_string();
    // k above the number of points (96)
    let e = msg(partition_points(&cloud, &options(97, MetricKind::L21)));
    assert!(
        e.contains("k = 97 exceeds the number of distinct points (96)"),
        "{e}"
    );
    // neighbours above the number of points
    let mut o = options(6, MetricKind::L21);
    o.neighbors = 96;
    let e = msg(partition_points(&cloud, &o));
    assert!(e.contains("neighbors = 96 is invalid"), "{e}");
    // weights of the wrong length, or negative
    let mut o = options(6, MetricKind::L21);
    o.partition.model.weights = Some(vec![1.0; 3]);
    let e = msg(partition_points(&cloud, &o));
    assert!(
        e.contains("expected 96 weights (one per point), got 3"),
        "{e}"
    );
    let mut w = vec![1.0; 96];
    w[7] = -1.0;
    o.partition.model.weights = Some(w);
    let e = msg(partition_points(&cloud, &o));
    assert!(e.contains("weight of point 7 is -1"), "{e}");
    // k = 0
    let e = msg(partition_points(&cloud, &options(0, MetricKind::L21)));
    assert!(e.contains("k must be at least 1"), "{e}");
    // NaN, a single point, coincident points, collinear points
    let mut bad = pos.clone();
    bad[5][1] = f64::NAN;
    assert!(matches!(
        PointCloud::new(bad, None),
        Err(PointError::NonFinite { point: 5, .. })
    ));
    let one = PointCloud::new(vec![[1.0, 2.0, 3.0]], None).unwrap();
    let e = msg(partition_points(&one, &options(1, MetricKind::L21)));
    assert!(e.contains("at least 3 distinct points"), "{e}");
    let same = PointCloud::new(vec![[1.0, 2.0, 3.0]; 10], None).unwrap();
    let e = msg(partition_points(&same, &options(1, MetricKind::L21)));
    assert!(e.contains("10 point(s) with 1 distinct position(s)"), "{e}");
    let line = PointCloud::new((0..30).map(|i| [i as f64, 0.0, 1.0]).collect(), None).unwrap();
    let e = msg(partition_points(&line, &options(1, MetricKind::L21)));
    assert!(e.contains("collinear"), "{e}");
    // given normals: wrong length, zero
    assert!(matches!(
        PointCloud::new(pos.clone(), Some(vec![[0.0, 0.0, 1.0]; 2])),
        Err(PointError::NormalsLength { .. })
    ));
    let mut zero = vec![[0.0, 0.0, 1.0]; pos.len()];
    zero[3] = [0.0; 3];
    assert!(matches!(
        PointCloud::new(pos, Some(zero)),
        Err(PointError::InvalidNormal { point: 3, .. })
    ));
}

#[test]
fn separate_clusters_need_a_proxy_each_or_raise_k() {
    let (mut pos, _) = cube_points(5);
    let far: Vec<[f64; 3]> = pos.iter().map(|p| [p[0] + 100.0, p[1], p[2]]).collect();
    pos.extend(far);
    let cloud = PointCloud::new(pos, None).unwrap();
    let e = partition_points(&cloud, &options(1, MetricKind::L21)).unwrap_err();
    assert!(
        matches!(
            e,
            PointError::KBelowComponents {
                k: 1,
                components: 2,
                ..
            }
        ),
        "{e}"
    );
    let mut o = options(1, MetricKind::L21);
    o.partition.raise_k = true;
    let p = partition_points(&cloud, &o).unwrap();
    assert_eq!((p.k(), p.k_raised_from), (2, Some(1)));
    // 12 planes for two cubes
    let p = partition_points(&cloud, &options(12, MetricKind::L2)).unwrap();
    assert!(p.proxies.iter().all(|q| q.rms < 1e-9));
}

#[test]
fn a_distortion_target_inserts_proxies_until_met() {
    let (pos, _) = cube_points(10);
    let cloud = PointCloud::new(pos, None).unwrap();
    let mut o = PointOptions::default();
    o.partition.model.metric = MetricKind::L2;
    o.partition.max_error = Some(1e-12);
    o.partition.seeding = Seeding::Incremental;
    let p = partition_points(&cloud, &o).unwrap();
    assert_eq!(p.target_met, Some(true));
    assert!(p.error <= 1e-12);
    assert!(p.k() >= 6 && p.k() <= 12, "{}", p.k());
    // estimated normals are ignored when asked to estimate anyway
    let mut o = options(6, MetricKind::L2);
    o.normals = NormalSource::Estimate;
    let given = PointCloud::new(cube_points(6).0, Some(vec![[0.0, 0.0, 1.0]; 216])).unwrap();
    assert!(partition_points(&given, &o).unwrap().estimated_normals);
}
