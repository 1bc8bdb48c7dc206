//! The operations of an interactive session (paper §3.5): insertion at a chosen face, an
//! observed and interruptible run, proxies as ellipses.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::ops::ControlFlow;
use vsamesh::mesh::topology::Topology;
use vsamesh::{shapes, ApproxError, Approximator, ModelOptions, Seeding, TriMesh};

mod support;

fn engine(mesh: &TriMesh, k: usize) -> Approximator {
    let mut ap = Approximator::new(mesh, &ModelOptions::default()).unwrap();
    ap.seed(k, Seeding::Hierarchical, 0).unwrap();
    ap
}

#[test]
fn insert_at_a_face_adds_one_proxy_that_owns_the_face_and_leaves_other_regions_alone() {
    let mesh = shapes::cube(6);
    for face in [0, 17, 100, 431] {
        let mut ap = engine(&mesh, 6);
        ap.run(3).unwrap();
        let before = ap.labels();
        let region = before[face];
        let new = ap.insert_proxy_at(face).unwrap();
        let after = ap.labels();
        assert_eq!(new, 6);
        assert_eq!(ap.num_proxies(), 7);
        assert_eq!(after[face], new as u32);
        for (b, a) in before.iter().zip(&after) {
            if *b != region {
                assert_eq!(a, b, "a face outside the clicked region changed");
            } else {
                assert!(*a == region || *a == new as u32);
            }
        }
        assert!(support::regions_connected(&Topology::new(&mesh), &after, 7));
        assert_eq!(
            ap.proxies()[new].faces,
            after.iter().filter(|&&l| l == 7 - 1).count()
        );
    }
}

#[test]
fn insert_at_the_seed_face_of_a_region_still_gives_the_face_to_the_new_proxy() {
    let mesh = shapes::grid(6);
    let mut ap = engine(&mesh, 1);
    // every face is tried, so the region's own seed face is among them
    for face in 0..mesh.num_faces() {
        let mut a = ap.clone();
        let new = a.insert_proxy_at(face).unwrap();
        assert_eq!(a.labels()[face], new as u32);
        assert!(support::regions_connected(
            &Topology::new(&mesh),
            &a.labels(),
            2
        ));
    }
    ap.run(1).unwrap();
}

#[test]
fn insert_at_rejects_bad_faces_single_face_regions_and_an_unseeded_engine() {
    let mesh = shapes::grid(1); // two triangles
    let mut ap = Approximator::new(&mesh, &ModelOptions::default()).unwrap();
    assert_eq!(ap.insert_proxy_at(0), Err(ApproxError::NotSeeded));
    ap.seed(2, Seeding::Hierarchical, 0).unwrap();
    assert_eq!(
        ap.insert_proxy_at(0),
        Err(ApproxError::CannotSplit(ap.labels()[0] as usize))
    );
    assert_eq!(
        ap.insert_proxy_at(2),
        Err(ApproxError::NoSuchFace { index: 2, count: 2 })
    );
    assert_eq!(ap.num_proxies(), 2);
}

#[test]
fn observed_run_sees_every_iteration_can_stop_and_ends_in_the_best_state() {
    let mesh = shapes::torus(1.0, 0.3, 40, 16);
    let mut ap = engine(&mesh, 20);
    let mut seen = Vec::new();
    let e = ap
        .run_keep_best_observed(10, None, &mut |a, i, e| {
            assert_eq!(a.labels().len(), mesh.num_faces());
            assert_eq!(a.history().len(), i);
            seen.push(e);
            if i == 4 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .unwrap();
    assert_eq!(seen.len(), 4);
    assert_eq!(ap.history().len(), 4);
    let best = seen.iter().copied().fold(ap.seeding_error(), f64::min);
    assert!(e <= best * (1.0 + 1e-12), "{e} > best {best}");
    assert_eq!(e, ap.error());
}

/// A flat regular `n`-gon of radius `r` around `c` in the plane z = 0, fanned from its center.
fn disc(n: usize, r: f64, c: [f64; 2]) -> TriMesh {
    let mut p = vec![[c[0], c[1], 0.0]];
    for i in 0..n {
        let t = i as f64 / n as f64 * std::f64::consts::TAU;
        p.push([c[0] + r * t.cos(), c[1] + r * t.sin(), 0.0]);
    }
    let t = (0..n as u32)
        .map(|i| [0, 1 + i, 1 + (i + 1) % n as u32])
        .collect();
    TriMesh::new(p, t).unwrap()
}

#[test]
fn ellipse_of_a_flat_disc_is_the_disc() {
    let ap = engine(&disc(512, 2.0, [3.0, -1.0]), 1);
    let [e] = ap.proxy_ellipses()[..] else {
        panic!()
    };
    // a regular 512-gon's second moment is within 1e-4 of the disc's
    for r in e.radii {
        assert!((r - 2.0).abs() < 1e-3, "{:?}", e.radii);
    }
    for (a, b) in e.center.iter().zip([3.0, -1.0, 0.0]) {
        assert!((a - b).abs() < 1e-12);
    }
    assert!((e.normal[2].abs() - 1.0).abs() < 1e-12);
}

#[test]
fn ellipse_of_a_rectangle_has_its_second_moments_along_its_sides() {
    // [0,2] x [0,1]: variances 4/12 and 1/12, semi-axes 2·σ
    let g = shapes::grid(8);
    let p = g
        .positions()
        .iter()
        .map(|p| [2.0 * p[0], p[1], 0.0])
        .collect();
    let mesh = TriMesh::new(p, g.triangles().to_vec()).unwrap();
    let ap = engine(&mesh, 1);
    let e = ap.proxy_ellipses()[0];
    assert!(
        (e.radii[0] - 2.0 / 3f64.sqrt()).abs() < 1e-9,
        "{:?}",
        e.radii
    );
    assert!(
        (e.radii[1] - 1.0 / 3f64.sqrt()).abs() < 1e-9,
        "{:?}",
        e.radii
    );
    assert!(e.axes[0][0].abs() > 1.0 - 1e-9, "{:?}", e.axes);
    assert!((e.center[0] - 1.0).abs() < 1e-12 && (e.center[1] - 0.5).abs() < 1e-12);
    for a in e.axes {
        assert!(
            a.iter()
                .zip(e.normal)
                .map(|(x, y)| x * y)
                .sum::<f64>()
                .abs()
                < 1e-12
        );
    }
}

#[test]
fn ellipses_follow_the_proxies_one_per_label() {
    let mesh = shapes::cube(4);
    let mut ap = engine(&mesh, 6);
    assert_eq!(ap.proxy_ellipses().len(), 6);
    ap.insert_proxy_at(5).unwrap();
    let (el, px) = (ap.proxy_ellipses(), ap.proxies());
    assert_eq!(el.len(), 7);
    for (e, p) in el.iter().zip(&px) {
        assert_eq!(e.normal, p.normal);
        assert!(e.radii[0] >= e.radii[1] && e.radii[1] >= 0.0);
    }
}
