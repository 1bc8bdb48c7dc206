//! Partition invariants on procedural and randomly perturbed meshes.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use proptest::prelude::*;
use vsamesh::mesh::topology::{Topology, NO_FACE};
use vsamesh::{
    shapes, Approximator, Assignment, MetricKind, ModelOptions, PartitionOptions, Seeding, TriMesh,
};

/// Deterministic pseudo-random perturbation of every vertex by up to `amount`.
fn jitter(mesh: &TriMesh, amount: f64, seed: u64) -> TriMesh {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let p = mesh
        .positions()
        .iter()
        .map(|p| p.map(|c| c + amount * next()))
        .collect();
    TriMesh::new(p, mesh.triangles().to_vec()).unwrap()
}

fn test_meshes() -> Vec<(&'static str, TriMesh)> {
    vec![
        ("sphere", jitter(&shapes::icosphere(3), 0.01, 1)),
        ("torus", jitter(&shapes::torus(1.0, 0.3, 40, 16), 0.01, 2)),
        ("cylinder", shapes::open_cylinder(1.0, 2.0, 24, 8)),
        (
            "two-cubes",
            shapes::concat(&[
                shapes::cube(3),
                shapes::translated(&shapes::cube(3), [3.0, 0.0, 0.0]),
            ]),
        ),
        ("box", jitter(&shapes::box_mesh(2.0, 1.0, 0.5, 6), 0.002, 3)),
    ]
}

/// Asserts labels cover all faces with values < k and every region is edge-connected.
fn check_partition(mesh: &TriMesh, labels: &[u32], k: usize) {
    assert_eq!(labels.len(), mesh.num_faces());
    assert!(labels.iter().all(|&l| (l as usize) < k));
    let topo = Topology::new(mesh);
    // union-find over same-label adjacent faces
    let mut parent: Vec<usize> = (0..labels.len()).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for (f, nb) in topo.neighbors.iter().enumerate() {
        for &g in nb {
            if g != NO_FACE && labels[g as usize] == labels[f] {
                let (a, b) = (find(&mut parent, f), find(&mut parent, g as usize));
                parent[a] = b;
            }
        }
    }
    let mut root_of_label = vec![usize::MAX; k];
    for (f, &l) in labels.iter().enumerate() {
        let r = find(&mut parent, f);
        let l = l as usize;
        if root_of_label[l] == usize::MAX {
            root_of_label[l] = r;
        }
        assert_eq!(root_of_label[l], r, "region {l} is not connected");
    }
    assert!(
        root_of_label.iter().all(|&r| r != usize::MAX),
        "empty region"
    );
}

/// An engine for `mesh` with `metric` and default model options.
fn engine(mesh: &TriMesh, metric: MetricKind) -> Approximator {
    Approximator::new(mesh, &{
        let mut model = ModelOptions::default();
        model.metric = metric;
        model
    })
    .unwrap()
}

fn opts(k: usize, metric: MetricKind, seeding: Seeding, seed: u64) -> PartitionOptions {
    let mut options = PartitionOptions::default();
    options.k = Some(k);
    options.seeding = seeding;
    options.seed = seed;
    options.iterations = 8;
    options.model.metric = metric;
    options
}

#[test]
fn every_seeding_and_metric_gives_a_valid_partition() {
    for (name, mesh) in test_meshes() {
        for metric in [MetricKind::L21, MetricKind::L2] {
            for seeding in [Seeding::Random, Seeding::Incremental, Seeding::Hierarchical] {
                for k in [2, 7, 30] {
                    let (p, _) = vsamesh::partition(&mesh, &opts(k, metric, seeding, 7)).unwrap();
                    assert_eq!(p.k(), k, "{name}");
                    check_partition(&mesh, &p.labels, k);
                    assert!(p.error.is_finite());
                    let sum: f64 = p.proxies.iter().map(|q| q.error).sum();
                    assert!((sum - p.error).abs() <= 1e-9 * p.error.max(1e-300));
                    // the pipeline ends in the best state it met
                    assert!(p.history.iter().all(|&e| p.error <= e) && p.error <= p.seeding_error);
                }
            }
        }
    }
}

#[test]
fn results_are_bit_identical_across_runs_and_thread_counts() {
    let mesh = jitter(&shapes::icosphere(4), 0.01, 5);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            vsamesh::partition(&mesh, &opts(40, MetricKind::L2, Seeding::Hierarchical, 3))
                .unwrap()
                .0
        })
    };
    let a = run(1);
    let b = run(2);
    let c = run(2);
    assert_eq!(a.labels, b.labels);
    assert_eq!(a.error.to_bits(), b.error.to_bits());
    assert!(
        b.labels == c.labels && b.proxies == c.proxies,
        "two runs differ"
    );
    assert_eq!(
        a.history.iter().map(|e| e.to_bits()).collect::<Vec<_>>(),
        c.history.iter().map(|e| e.to_bits()).collect::<Vec<_>>()
    );
}

#[test]
fn boundary_assignment_is_bit_identical_across_thread_counts() {
    let mesh = jitter(&shapes::icosphere(5), 0.01, 6);
    for metric in [MetricKind::L21, MetricKind::L2] {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut o = opts(60, metric, Seeding::Hierarchical, 4);
            o.assignment = Assignment::Boundary;
            o.teleport_every = 3;
            pool.install(|| vsamesh::partition(&mesh, &o).unwrap().0)
        };
        let (a, b) = (run(1), run(2));
        assert_eq!(a.labels, b.labels, "{metric}");
        assert_eq!(a.proxies, b.proxies, "{metric}");
        assert_eq!(
            a.history.iter().map(|e| e.to_bits()).collect::<Vec<_>>(),
            b.history.iter().map(|e| e.to_bits()).collect::<Vec<_>>()
        );
    }
}

/// Boundary relaxation descends: after the first iteration (a flood), every iteration's exact
/// error is at most the previous one (up to rounding), regions stay connected and non-empty,
/// and the pipeline's history agrees.
#[test]
fn boundary_assignment_never_raises_the_error() {
    for (name, mesh) in test_meshes() {
        for metric in [MetricKind::L21, MetricKind::L2] {
            for k in [3, 12, 40] {
                let mut ap = engine(&mesh, metric);
                ap.set_assignment(Assignment::Boundary);
                ap.seed(k, Seeding::Random, 1).unwrap();
                // rounding of the error sums: relative to the error, and absolute at the scale
                // of the mesh (its area; the shapes are about unit size)
                let area: f64 = ap.proxies().iter().map(|q| q.area).sum();
                let tol = |e: f64| e * 1e-9 + area * 1e-15;
                let mut prev = ap.iterate().unwrap();
                for i in 1..15 {
                    let e = ap.iterate().unwrap();
                    assert!(
                        e <= prev + tol(prev),
                        "{name} {metric} k = {k}, iteration {i}: {prev:e} -> {e:e}"
                    );
                    check_partition(&mesh, &ap.labels(), k);
                    prev = e;
                }
                // the one-call pipeline: the history descends after the first iteration
                let mut o = opts(k, metric, Seeding::Random, 1);
                o.assignment = Assignment::Boundary;
                o.teleport_every = 0;
                o.iterations = 15;
                let (p, _) = vsamesh::partition(&mesh, &o).unwrap();
                check_partition(&mesh, &p.labels, k);
                assert!(
                    p.error <= p.seeding_error + tol(p.seeding_error),
                    "{name} {metric}"
                );
                for w in p.history[1..].windows(2) {
                    assert!(w[1] <= w[0] + tol(w[0]), "{name} {metric} k = {k}: {w:?}");
                }
                // it ends at the last iteration's state, or at a better one met before
                let last = *p.history.last().unwrap();
                assert!(p.error <= last, "{name} {metric} k = {k}");
                assert!(p.error <= prev + tol(prev), "{name} {metric} k = {k}");
                let sum: f64 = p.proxies.iter().map(|q| q.error).sum();
                assert!((sum - p.error).abs() <= 1e-9 * p.error.max(1e-300));
            }
        }
    }
}

#[test]
fn face_reordering_does_not_change_the_result() {
    let mesh = jitter(&shapes::torus(1.0, 0.3, 40, 16), 0.01, 9);
    let nf = mesh.num_faces();
    // a fixed pseudo-random permutation
    let mut order: Vec<usize> = (0..nf).collect();
    let mut s = 12345u64;
    for i in (1..nf).rev() {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        order.swap(i, (s >> 33) as usize % (i + 1));
    }
    let tris: Vec<[u32; 3]> = order.iter().map(|&f| mesh.triangles()[f]).collect();
    let shuffled = TriMesh::new(mesh.positions().to_vec(), tris).unwrap();
    for metric in [MetricKind::L21, MetricKind::L2] {
        for seeding in [Seeding::Random, Seeding::Hierarchical] {
            let (a, _) = vsamesh::partition(&mesh, &opts(25, metric, seeding, 1)).unwrap();
            let (b, _) = vsamesh::partition(&shuffled, &opts(25, metric, seeding, 1)).unwrap();
            assert!(
                (a.error - b.error).abs() <= 1e-9 * a.error,
                "{metric} {seeding}"
            );
            for (i, &f) in order.iter().enumerate() {
                assert_eq!(b.labels[i], a.labels[f]);
            }
        }
    }
}

/// Rotates by a fixed rotation, scales by `s` and translates.
fn transform(mesh: &TriMesh, s: f64) -> TriMesh {
    let (a, b) = (0.7f64, -1.1f64);
    let (ca, sa, cb, sb) = (a.cos(), a.sin(), b.cos(), b.sin());
    let p = mesh
        .positions()
        .iter()
        .map(|p| {
            let x = [ca * p[0] - sa * p[1], sa * p[0] + ca * p[1], p[2]];
            let y = [x[0], cb * x[1] - sb * x[2], sb * x[1] + cb * x[2]];
            [s * y[0] + 10.0, s * y[1] - 3.0, s * y[2] + 100.0]
        })
        .collect();
    TriMesh::new(p, mesh.triangles().to_vec()).unwrap()
}

#[test]
fn rigid_motion_and_uniform_scaling_preserve_the_partition() {
    let mesh = jitter(&shapes::box_mesh(2.0, 1.0, 0.5, 8), 0.003, 4);
    let seeds: Vec<usize> = (0..20).map(|i| i * mesh.num_faces() / 20).collect();
    for metric in [MetricKind::L21, MetricKind::L2] {
        for s in [1.0, 3.5] {
            let moved = transform(&mesh, s);
            let run = |m: &TriMesh| {
                let mut ap = engine(m, metric);
                ap.seed_faces(&seeds).unwrap();
                ap.run(10).unwrap();
                (ap.labels(), ap.error())
            };
            let (la, ea) = run(&mesh);
            let (lb, eb) = run(&moved);
            let expected = match metric {
                MetricKind::L21 => ea * s * s,
                MetricKind::L2 => ea * s.powi(4),
            };
            assert!(
                (eb - expected).abs() <= 1e-6 * expected,
                "{metric} s={s}: {eb} vs {expected}"
            );
            let same = la.iter().zip(&lb).filter(|(a, b)| a == b).count();
            assert!(
                same as f64 >= 0.99 * la.len() as f64,
                "{metric} s={s}: {same}/{}",
                la.len()
            );
        }
    }
}

#[test]
fn error_rises_at_most_slightly_between_lloyd_iterations() {
    // Flooding does not guarantee descent on non-convex shapes; the worst relative rise we
    // measured on these meshes is recorded in the README. Guard against regressions.
    for (name, mesh) in test_meshes() {
        for metric in [MetricKind::L21, MetricKind::L2] {
            let mut worst: f64 = 0.0;
            let mut ap = engine(&mesh, metric);
            ap.seed(12, Seeding::Hierarchical, 0).unwrap();
            let mut prev = ap.error();
            for _ in 0..20 {
                let e = ap.iterate().unwrap();
                if prev > 0.0 && (e - prev) / prev > worst {
                    worst = (e - prev) / prev;
                    println!("{name} {metric}: rise {worst:e} at {prev:e} -> {e:e}");
                }
                prev = e;
            }
            println!("{name} {metric}: worst relative rise {worst:e}");
            // measured (README): L2,1 ≤ 0.4 %, L2 ≤ 14.1 % (sphere: the null space of L2 the
            // paper warns about); guard against regressions with a margin
            let bound = match metric {
                MetricKind::L21 => 0.01,
                MetricKind::L2 => 0.2,
            };
            assert!(worst <= bound, "{name} {metric}: rise {worst}");
        }
    }
}

#[test]
fn bad_options_are_clear_errors() {
    let mesh = shapes::concat(&[
        shapes::cube(2),
        shapes::translated(&shapes::cube(2), [3.0, 0.0, 0.0]),
    ]);
    let e = |o: PartitionOptions| vsamesh::partition(&mesh, &o).unwrap_err().to_string();
    let base = opts(4, MetricKind::L21, Seeding::Random, 0);
    assert!(e({
        let mut options = base.clone();
        options.k = Some(0);
        options
    })
    .contains("at least 1"));
    let mut separate = base.clone();
    separate.model.components = vsamesh::Components::Separate;
    assert!(e({
        let mut options = separate;
        options.k = Some(1);
        options
    })
    .contains("connected components (2)"));
    assert!(e({
        let mut options = base.clone();
        options.k = Some(1000);
        options
    })
    .contains("exceeds the number of faces (96)"));
    assert!(e({
        let mut options = base.clone();
        options.tolerance = Some(f64::NAN);
        options
    })
    .contains("tolerance"));
    assert!(e({
        let mut options = base.clone();
        options.max_error = Some(-1.0);
        options
    })
    .contains("max_error"));
    let mut w = base.clone();
    w.model.weights = Some(vec![1.0; 5]);
    assert!(e(w.clone()).contains("expected 96 weights"));
    w.model.weights = Some(vec![-1.0; 96]);
    assert!(e(w).contains("weight of face 0"));
    // raise_k turns the component error into a reported raise
    let (p, _) = vsamesh::partition(&mesh, &{
        let mut options = base;
        options.k = Some(1);
        options.raise_k = true;
        options
    })
    .unwrap();
    assert_eq!(p.k(), 2);
    assert_eq!(p.k_raised_from, Some(1));
}

#[test]
fn proxy_operations_keep_the_invariants() {
    let mesh = jitter(&shapes::torus(1.0, 0.3, 40, 16), 0.01, 11);
    for metric in [MetricKind::L21, MetricKind::L2] {
        let mut ap = engine(&mesh, metric);
        ap.seed(10, Seeding::Random, 2).unwrap();
        ap.run(3).unwrap();
        assert_eq!(ap.add_proxies(3).unwrap(), 3);
        check_partition(&mesh, &ap.labels(), 13);
        let c = ap.best_merge().unwrap();
        let before = ap.error();
        ap.merge_best().unwrap();
        assert_eq!(ap.num_proxies(), 12);
        check_partition(&mesh, &ap.labels(), 12);
        // the simulated cost is the real one (both from the fitted proxies)
        let after = ap.error();
        assert!(
            (after - before - c.cost).abs() <= 1e-6 * before,
            "{after} - {before} vs {}",
            c.cost
        );
        ap.split(0).unwrap();
        assert_eq!(ap.num_proxies(), 13);
        check_partition(&mesh, &ap.labels(), 13);
        ap.teleport().unwrap();
        assert_eq!(ap.num_proxies(), 13);
        check_partition(&mesh, &ap.labels(), 13);
        let moved = ap.teleport_batch(5).unwrap();
        assert!(moved <= 5);
        assert_eq!(ap.num_proxies(), 13);
        check_partition(&mesh, &ap.labels(), 13);
        let adj = ap.adjacent_regions();
        let (i, j) = adj[0];
        ap.merge(i, j).unwrap();
        check_partition(&mesh, &ap.labels(), 12);
        assert!(ap.merge(0, 0).is_err());
        assert!(ap.split(99).is_err());
    }
}

#[test]
fn max_error_finds_a_k_that_meets_the_tolerance() {
    let mesh = shapes::icosphere(3);
    let (ref_p, _) =
        vsamesh::partition(&mesh, &opts(20, MetricKind::L21, Seeding::Hierarchical, 0)).unwrap();
    let target = ref_p.error;
    let mut o = opts(1, MetricKind::L21, Seeding::Hierarchical, 0);
    o.k = None;
    o.max_error = Some(target);
    let (p, _) = vsamesh::partition(&mesh, &o).unwrap();
    assert!(p.error <= target);
    assert!(p.k() <= 30, "k = {}", p.k());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, .. ProptestConfig::default() })]
    #[test]
    fn random_partitions_are_valid(seed in 0u64..1000, k in 1usize..40, l2 in any::<bool>(), which in 0usize..5) {
        let (_, mesh) = test_meshes().swap_remove(which);
        let metric = if l2 { MetricKind::L2 } else { MetricKind::L21 };
        let topo = Topology::new(&mesh);
        let k = k.max(topo.num_components);
        let (p, _) = vsamesh::partition(&mesh, &opts(k, metric, Seeding::Random, seed)).unwrap();
        check_partition(&mesh, &p.labels, k);
        prop_assert!(p.error.is_finite() && p.error >= 0.0);
    }
}

#[test]
fn batch_teleportation_fixes_badly_seeded_flat_regions() {
    // a box seeded with all proxies on two sides: only teleportation can move them
    let mesh = shapes::box_mesh(2.0, 1.0, 0.5, 6);
    let bottom: Vec<usize> = (0..mesh.num_faces())
        .filter(|&f| {
            let [a, b, c] = mesh.corners(f);
            a[2] == 0.0 && b[2] == 0.0 && c[2] == 0.0
        })
        .collect();
    let top_face = (0..mesh.num_faces())
        .find(|&f| mesh.corners(f).iter().all(|p| p[2] == 0.5))
        .unwrap();
    let mut seeds: Vec<usize> = bottom
        .iter()
        .copied()
        .step_by(bottom.len() / 5)
        .take(5)
        .collect();
    seeds.push(top_face);
    for metric in [MetricKind::L21, MetricKind::L2] {
        let mut ap = engine(&mesh, metric);
        ap.seed_faces(&seeds).unwrap();
        ap.set_teleport_every(2);
        ap.set_teleport_max(100);
        ap.run(12).unwrap();
        assert!(ap.error() < 1e-12, "{metric}: {}", ap.error());
    }
}
