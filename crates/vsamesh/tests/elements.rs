//! `Approximator::from_elements`: point elements with their own neighbour graph.

#![allow(clippy::unwrap_used)]

use vsamesh::{
    ApproxError, Approximator, Components, Elements, MetricKind, ModelOptions, Neighbours, Seeding,
};

/// Points of a `n × n` grid on the floor z = 0 and on the wall x = 0 (two planes meeting at
/// a right angle along the y axis), each linked to its grid neighbours; the two grids share
/// the column at x = z = 0 through links. Areas uneven on purpose.
fn floor_and_wall(n: usize) -> Elements {
    let mut positions = Vec::new();
    let mut normal = Vec::new();
    let mut area = Vec::new();
    let mut pairs = Vec::new();
    for (w, nrm) in [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]].into_iter().enumerate() {
        let base = positions.len() as u32;
        for i in 0..n {
            for j in 0..n {
                let (u, v) = ((i + 1) as f64 * 0.1, j as f64 * 0.1);
                positions.push(if w == 0 { [u, v, 0.0] } else { [0.0, v, u] });
                normal.push(nrm);
                area.push(0.01 * (1.0 + ((i * 7 + j) % 3) as f64));
                let id = base + (i * n + j) as u32;
                if i + 1 < n {
                    pairs.push((id, id + n as u32));
                }
                if j + 1 < n {
                    pairs.push((id, id + 1));
                }
            }
        }
    }
    // the first rows of the two grids are neighbours
    for j in 0..n as u32 {
        pairs.push((j, (n * n) as u32 + j));
    }
    let nb = Neighbours::from_pairs(positions.len(), pairs).unwrap();
    Elements::points(positions, normal, area, nb)
}

#[test]
fn points_on_two_planes_give_two_exact_proxies() {
    let el = floor_and_wall(12);
    for metric in [MetricKind::L21, MetricKind::L2] {
        let mut options = ModelOptions::default();
        options.metric = metric;
        let mut ap = Approximator::from_elements(&el, &options).unwrap();
        assert_eq!(ap.num_components(), 1);
        assert_eq!(ap.num_faces(), 288);
        ap.seed(2, Seeding::Hierarchical, 1).unwrap();
        ap.run(10).unwrap();
        assert!(ap.error() < 1e-12, "{metric}: {}", ap.error());
        let labels = ap.labels();
        assert!(labels[..144].iter().all(|&l| l == labels[0]), "{metric}");
        assert!(labels[144..].iter().all(|&l| l == labels[144]), "{metric}");
        assert_ne!(labels[0], labels[144]);
        // one proxy: L2 error of a point mass is a·d², summed
        ap.seed(1, Seeding::Random, 0).unwrap();
        ap.run(3).unwrap();
        assert!(ap.error() > 0.0);
        assert_eq!(ap.check_meshable(), Err(ApproxError::NotAMesh));
        // merging the two regions' graph keeps working
        ap.seed(4, Seeding::Hierarchical, 2).unwrap();
        assert!(!ap.adjacent_regions().is_empty());
        ap.merge_best().unwrap();
        assert_eq!(ap.num_proxies(), 3);
    }
}

#[test]
fn elements_without_links_are_components_and_bad_inputs_are_named() {
    let mut el = floor_and_wall(3);
    el.neighbours = Neighbours::none();
    let mut separate = ModelOptions::default();
    separate.components = Components::Separate;
    let mut ap = Approximator::from_elements(&el, &separate).unwrap();
    assert_eq!(ap.num_components(), 18);
    assert!(matches!(
        ap.seed(2, Seeding::Random, 0),
        Err(ApproxError::KBelowComponents { components: 18, .. })
    ));
    // by default the lone points are bridged into one component (proximity adjacency)
    let mut ap = Approximator::from_elements(&el, &ModelOptions::default()).unwrap();
    ap.seed(2, Seeding::Hierarchical, 0).unwrap();
    assert!(ap.components_linked() && ap.num_components() == 1);
    ap.run(5).unwrap();
    assert!(ap.error() < 1e-12, "{}", ap.error());
    type Spoil = Box<dyn Fn(&mut Elements)>;
    let cases: Vec<(Spoil, &str)> = vec![
        (Box::new(|e| e.area[3] = f64::NAN), "area of element 3"),
        (Box::new(|e| e.normal[2] = [0.0; 3]), "normal of element 2"),
        (
            Box::new(|e| e.positions[1][0] = f64::INFINITY),
            "position 1",
        ),
        (
            Box::new(|e| e.corners[0] = [99, 99, 99]),
            "corner 99 of element 0",
        ),
        (
            Box::new(|e| e.area.pop().map(|_| ()).unwrap_or(())),
            "18 elements",
        ),
        (Box::new(|e| *e = Elements::default()), "no elements"),
    ];
    for (spoil, want) in cases {
        let mut bad = floor_and_wall(3);
        spoil(&mut bad);
        match Approximator::from_elements(&bad, &ModelOptions::default()) {
            Err(ApproxError::InvalidElements(m)) => assert!(m.contains(want), "{m}"),
            other => panic!("{want}: {other:?}"),
        }
    }
}
