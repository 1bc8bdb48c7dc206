//! Normal-field smoothing (paper §3.5): bounded, anisotropic, crease-preserving.
#![allow(clippy::unwrap_used)]

use vsamesh::mesh::topology::Topology;
use vsamesh::smoothing::{smooth_normals, SmoothingOptions};
use vsamesh::{geometry, shapes, TriMesh};

fn normals_and_areas(mesh: &TriMesh) -> (Vec<[f64; 3]>, Vec<f64>) {
    (0..mesh.num_faces())
        .map(|f| {
            let [a, b, c] = mesh.corners(f);
            let av = geometry::triangle_area_vector(a, b, c);
            (geometry::normalize(av).unwrap(), geometry::norm(av))
        })
        .unzip()
}

#[test]
fn creases_sharper_than_the_threshold_are_kept_exactly() {
    let mesh = shapes::cube(4);
    let (n, a) = normals_and_areas(&mesh);
    let topo = Topology::new(&mesh);
    let s = smooth_normals(&n, &a, &topo.neighbors, &SmoothingOptions::default());
    for (x, y) in n.iter().zip(&s) {
        assert!(
            geometry::distance(*x, *y) < 1e-15,
            "a cube's normals must not move"
        );
    }
}

#[test]
fn noise_below_the_threshold_is_averaged_out() {
    // a flat grid with small normal noise: smoothing brings normals closer to +z
    let flat = shapes::grid(20);
    let mut s = 7u64;
    let p: Vec<[f64; 3]> = flat
        .positions()
        .iter()
        .map(|q| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            [
                q[0],
                q[1],
                ((s >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 0.004,
            ]
        })
        .collect();
    let mesh = TriMesh::new(p, flat.triangles().to_vec()).unwrap();
    let (n, a) = normals_and_areas(&mesh);
    let topo = Topology::new(&mesh);
    let sm = smooth_normals(&n, &a, &topo.neighbors, &{
        let mut smoothing = SmoothingOptions::default();
        smoothing.angle_degrees = 10.0;
        smoothing.max_faces = 20;
        smoothing
    });
    let dev = |v: &[[f64; 3]]| v.iter().map(|x| 1.0 - x[2].abs()).sum::<f64>() / v.len() as f64;
    assert!(dev(&sm) < 0.5 * dev(&n), "{} vs {}", dev(&sm), dev(&n));
    assert!(sm.iter().all(|x| (geometry::norm(*x) - 1.0).abs() < 1e-12));
    // max_faces = 1 collects the seed only: nothing changes
    let none = smooth_normals(&n, &a, &topo.neighbors, &{
        let mut smoothing = SmoothingOptions::default();
        smoothing.angle_degrees = 10.0;
        smoothing.max_faces = 1;
        smoothing
    });
    for (x, y) in none.iter().zip(&n) {
        assert!(geometry::distance(*x, *y) < 1e-15);
    }
}
