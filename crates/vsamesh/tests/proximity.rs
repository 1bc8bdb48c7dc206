//! Proximity adjacency: regions across connected components (`Components`).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use vsamesh::mesh::topology::{Topology, NO_FACE};
use vsamesh::meshing::{self, MeshingOptions};
use vsamesh::{
    shapes, ApproxError, Approximator, Components, MetricKind, ModelOptions, PartitionOptions,
    Seeding, TriMesh,
};

fn options(k: usize, metric: MetricKind, components: Components) -> PartitionOptions {
    let mut options = PartitionOptions::default();
    options.k = Some(k);
    options.model.metric = metric;
    options.model.components = components;
    options
}

/// Two unit squares (grids) in the plane z = 0, 0.5 apart.
fn two_coplanar_squares() -> TriMesh {
    let g = shapes::grid(6);
    shapes::concat(&[g.clone(), shapes::translated(&g, [1.5, 0.0, 0.0])])
}

/// Whether every region is connected over mesh edges and the engine's extra neighbours.
fn regions_connected(mesh: &TriMesh, ap: &Approximator) -> bool {
    let topo = Topology::new(mesh);
    let labels = ap.labels();
    let n = labels.len();
    let mut adj: Vec<Vec<usize>> = (0..n)
        .map(|f| {
            topo.neighbors[f]
                .iter()
                .filter(|&&g| g != NO_FACE)
                .map(|&g| g as usize)
                .collect()
        })
        .collect();
    for (a, b) in ap.extra_neighbours() {
        adj[a].push(b);
        adj[b].push(a);
    }
    let mut seen = vec![false; n];
    let mut pieces = vec![0; ap.num_proxies()];
    for s in 0..n {
        if seen[s] {
            continue;
        }
        pieces[labels[s] as usize] += 1;
        seen[s] = true;
        let mut stack = vec![s];
        while let Some(f) = stack.pop() {
            for &g in &adj[f] {
                if !seen[g] && labels[g] == labels[f] {
                    seen[g] = true;
                    stack.push(g);
                }
            }
        }
    }
    pieces.iter().all(|&p| p == 1)
}

#[test]
fn two_coplanar_squares_with_k1_give_one_exact_plane() {
    let mesh = two_coplanar_squares();
    for metric in [MetricKind::L21, MetricKind::L2] {
        let (p, ap) = vsamesh::partition(&mesh, &options(1, metric, Components::Auto)).unwrap();
        assert_eq!(p.k(), 1);
        assert!(p.error < 1e-12, "{metric}: {}", p.error);
        assert!(p.proximity_links > 0);
        assert!(ap.components_linked() && ap.num_components() == 1);
        assert!(p.proxies[0].normal[2].abs() > 1.0 - 1e-12);
        assert_eq!(p.proxies[0].faces, mesh.num_faces());
    }
}

#[test]
fn separated_parallel_planes_need_proximity() {
    // two unit squares in z = 0 and z = 3: far apart, linked by a bridge only
    let g = shapes::grid(4);
    let mesh = shapes::concat(&[g.clone(), shapes::translated(&g, [0.0, 0.0, 3.0])]);
    let e =
        vsamesh::partition(&mesh, &options(1, MetricKind::L2, Components::Separate)).unwrap_err();
    assert_eq!(
        e,
        ApproxError::KBelowComponents {
            k: 1,
            components: 2
        }
    );
    assert!(e
        .to_string()
        .contains("k = 1 is below the number of connected components (2)"));
    for components in [Components::Auto, Components::Proximity] {
        let (p, ap) = vsamesh::partition(&mesh, &options(1, MetricKind::L2, components)).unwrap();
        // one bridge: the closest pair of faces
        assert_eq!(p.proximity_links, 1, "{components}");
        assert!(p.error.is_finite() && p.error > 0.0);
        assert!(regions_connected(&mesh, &ap));
        // closed form: the best single plane is a vertical one through the middle (x = 0.5
        // or y = 0.5), of error 2 · ∫₀¹ (x − ½)² dx = 1/6 (the mid plane z = 1.5 gives 4.5)
        assert!((p.error - 1.0 / 6.0).abs() < 1e-9, "{}", p.error);
        assert!(p.proxies[0].normal[2].abs() < 1e-9);
    }
    // raise_k keeps today's behaviour under auto
    let mut o = options(1, MetricKind::L2, Components::Auto);
    o.raise_k = true;
    let (p, _) = vsamesh::partition(&mesh, &o).unwrap();
    assert_eq!((p.k(), p.k_raised_from, p.proximity_links), (2, Some(1), 0));
}

/// 27 loose parts: cubes and spheres on a 3×3×3 lattice.
fn many_parts() -> TriMesh {
    let mut parts = Vec::new();
    for i in 0..27 {
        let base = if i % 2 == 0 {
            shapes::cube(2)
        } else {
            shapes::icosphere(1)
        };
        let d = [
            (i % 3) as f64 * 2.5,
            ((i / 3) % 3) as f64 * 2.5,
            (i / 9) as f64 * 2.5,
        ];
        parts.push(shapes::translated(&base, d));
    }
    shapes::concat(&parts)
}

#[test]
fn many_parts_any_k_deterministic_connected_and_meshable() {
    let mesh = many_parts();
    assert_eq!(Topology::new(&mesh).num_components, 27);
    for (k, metric) in [(5, MetricKind::L21), (12, MetricKind::L2)] {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| vsamesh::partition(&mesh, &options(k, metric, Components::Auto)))
                .unwrap()
        };
        let (p1, ap) = run(1);
        let (p2, _) = run(2);
        assert_eq!(p1.labels, p2.labels, "k = {k}");
        assert_eq!(p1.error.to_bits(), p2.error.to_bits());
        assert_eq!(p1.k(), k);
        assert!(regions_connected(&mesh, &ap), "k = {k}");
        assert!(p1.proxies.iter().all(|q| q.faces > 0));
        // some region owns faces of several parts, and meshing validates
        let m = meshing::extract_mesh(&mesh, &p1.labels, &p1.proxies, &MeshingOptions::default())
            .unwrap();
        assert!(
            m.validation.problems.is_empty(),
            "{:?}",
            m.validation.problems
        );
        assert!(m.triangle_proxy.iter().all(|&l| (l as usize) < k));
    }
    // the interactive operations walk the links too
    let mut ap = Approximator::new(&mesh, &{
        let mut model = ModelOptions::default();
        model.components = Components::Proximity;
        model
    })
    .unwrap();
    assert_eq!(ap.num_components(), 1);
    ap.seed(4, Seeding::Hierarchical, 0).unwrap();
    ap.run(5).unwrap();
    assert!(!ap.adjacent_regions().is_empty());
    ap.merge_best().unwrap();
    assert_eq!(ap.num_proxies(), 3);
    ap.teleport().unwrap();
    ap.add_proxies(3).unwrap();
    ap.run(3).unwrap();
    assert!(regions_connected(&mesh, &ap));
}

#[test]
fn one_component_meshes_are_unchanged() {
    for mesh in [shapes::icosphere(3), shapes::torus(2.0, 0.7, 24, 12)] {
        for metric in [MetricKind::L21, MetricKind::L2] {
            let (a, _) =
                vsamesh::partition(&mesh, &options(20, metric, Components::Separate)).unwrap();
            for c in [Components::Auto, Components::Proximity] {
                let (b, ap) = vsamesh::partition(&mesh, &options(20, metric, c)).unwrap();
                assert_eq!(a.labels, b.labels);
                assert_eq!(a.proxies, b.proxies);
                assert_eq!(
                    (a.error.to_bits(), &a.history),
                    (b.error.to_bits(), &b.history)
                );
                assert!(!ap.components_linked() && ap.extra_neighbours().is_empty());
            }
        }
    }
    assert_eq!("proximity".parse::<Components>(), Ok(Components::Proximity));
    assert!("sideways".parse::<Components>().is_err());
}
