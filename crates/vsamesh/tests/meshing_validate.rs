//! The meshing validator must catch each defect on hand-made broken meshes.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use vsamesh::geometry::{self, Vec3};
use vsamesh::mesh::PolyMesh;
use vsamesh::meshing::{validate, ValidationReference, ValidationReport};

/// A tetrahedron, outward oriented, one proxy per face.
fn tetra() -> (Vec<Vec3>, Vec<Vec<u32>>) {
    let p = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let f = vec![vec![0, 2, 1], vec![0, 1, 3], vec![1, 2, 3], vec![0, 3, 2]];
    (p, f)
}

fn poly(positions: Vec<Vec3>, faces: &[Vec<u32>], proxy: Option<Vec<u32>>) -> PolyMesh {
    let mut indices = Vec::new();
    let mut offsets = vec![0];
    for f in faces {
        indices.extend_from_slice(f);
        offsets.push(indices.len() as u32);
    }
    let face_proxy = proxy.or_else(|| Some((0..faces.len() as u32).collect()));
    PolyMesh {
        positions,
        indices,
        offsets,
        face_proxy,
    }
}

/// Proxy normals: each face's own normal (so nothing is flipped unless we flip it).
fn normals_of(p: &[Vec3], faces: &[Vec<u32>]) -> Vec<Vec3> {
    faces
        .iter()
        .map(|f| {
            let c: Vec<Vec3> = f.iter().map(|&v| p[v as usize]).collect();
            geometry::normalize(geometry::triangle_area_vector(c[0], c[1], c[2])).unwrap()
        })
        .collect()
}

fn closed_reference(normals: Vec<Vec3>, volume: f64) -> ValidationReference {
    ValidationReference {
        proxy_normals: Some(normals),
        boundary_loops: Some(0),
        components: Some(1),
        signed_volume: Some(volume),
        ..Default::default()
    }
}

fn check(mesh: &PolyMesh, reference: &ValidationReference) -> ValidationReport {
    validate(mesh, reference)
}

#[test]
fn clean_tetrahedron_passes() {
    let (p, f) = tetra();
    let r = check(
        &poly(p.clone(), &f, None),
        &closed_reference(normals_of(&p, &f), 1.0),
    );
    assert!(r.ok, "{:?}", r.problems);
    assert!(r.closed && r.manifold && r.oriented);
    assert_eq!(r.components, 1);
    assert!((r.signed_volume - 1.0 / 6.0).abs() < 1e-12);
}

#[test]
fn missing_face_is_an_unexpected_boundary_loop() {
    let (p, f) = tetra();
    let n = normals_of(&p, &f);
    let r = check(&poly(p, &f[..3], None), &closed_reference(n, 1.0));
    assert!(!r.ok);
    assert!(!r.closed);
    assert_eq!(r.boundary_edges, 3);
    assert_eq!(r.boundary_loops, 1);
    assert!(r.problems.iter().any(|s| s.contains("boundary loops")));
}

#[test]
fn duplicate_face_is_caught() {
    let (p, mut f) = tetra();
    let mut n = normals_of(&p, &f);
    f.push(vec![2, 3, 1]); // face 2 again, rotated
    n.push(n[2]);
    let r = check(&poly(p, &f, None), &closed_reference(n, 1.0));
    assert!(!r.ok);
    assert_eq!(r.duplicate_faces, 1);
    assert!(r.nonmanifold_edges > 0);
}

#[test]
fn non_manifold_edge_is_caught() {
    let (mut p, mut f) = tetra();
    p.push([1.0, 1.0, 1.0]);
    f.push(vec![1, 2, 4]); // a fin on edge 1-2
    let n = normals_of(&p, &f);
    let r = check(
        &poly(p, &f, None),
        &ValidationReference {
            proxy_normals: Some(n),
            ..Default::default()
        },
    );
    assert!(!r.ok);
    assert_eq!(r.nonmanifold_edges, 1);
    assert!(!r.manifold);
}

#[test]
fn non_manifold_vertex_is_caught() {
    // two tetrahedra sharing only vertex 3
    let (mut p, mut f) = tetra();
    let m = p.len() as u32;
    p.extend([[0.0, 0.0, 2.0], [1.0, 0.0, 2.0], [0.0, 1.0, 2.0]]);
    // apex shared: 3; base triangle m, m+1, m+2 above it, oriented outward
    f.extend([
        vec![3, m, m + 2],
        vec![3, m + 1, m],
        vec![3, m + 2, m + 1],
        vec![m, m + 1, m + 2],
    ]);
    let n = normals_of(&p, &f);
    let r = check(
        &poly(p, &f, None),
        &ValidationReference {
            proxy_normals: Some(n),
            ..Default::default()
        },
    );
    assert!(!r.ok, "{r:?}");
    assert_eq!(r.nonmanifold_edges, 0);
    assert_eq!(r.nonmanifold_vertices, 1);
}

#[test]
fn flipped_face_is_caught_twice() {
    let (p, mut f) = tetra();
    let n = normals_of(&p, &f);
    f[1].reverse();
    let r = check(&poly(p, &f, None), &closed_reference(n, 1.0));
    assert!(!r.ok);
    assert_eq!(r.flipped_faces, 1);
    assert_eq!(r.inconsistent_edges, 3);
    assert!(!r.oriented);
}

#[test]
fn inside_out_mesh_has_the_wrong_volume_sign() {
    let (p, mut f) = tetra();
    for face in &mut f {
        face.reverse();
    }
    let n = normals_of(&p, &f); // proxies agree with the reversed faces
    let r = check(&poly(p, &f, None), &closed_reference(n, 1.0));
    assert!(!r.ok);
    assert!(r.oriented);
    assert_eq!(r.flipped_faces, 0);
    assert!(r.problems.iter().any(|s| s.contains("signed volume")));
}

#[test]
fn zero_area_face_is_caught() {
    let (mut p, f) = tetra();
    let n = normals_of(&p, &f);
    p[3] = [0.5, 0.5, 0.0]; // on the hypotenuse of face 0: faces 2 degenerate
    let r = check(
        &poly(p, &f, None),
        &ValidationReference {
            proxy_normals: Some(n),
            ..Default::default()
        },
    );
    assert!(!r.ok);
    assert!(r.zero_area_faces >= 1, "{r:?}");
}

#[test]
fn faces_without_proxy_are_caught() {
    let (p, f) = tetra();
    let n = normals_of(&p, &f);
    let mut m = poly(p.clone(), &f, None);
    m.face_proxy = None;
    let r = check(&m, &closed_reference(n.clone(), 1.0));
    assert_eq!(r.faces_without_proxy, 4);
    assert!(!r.ok);
    let m = poly(p, &f, Some(vec![0, 1, 2, 7]));
    let r = check(&m, &closed_reference(n, 1.0));
    assert_eq!(r.faces_without_proxy, 1);
    assert!(!r.ok);
}

#[test]
fn invalid_faces_and_unreferenced_vertices_are_caught() {
    let (mut p, mut f) = tetra();
    p.push([5.0, 5.0, 5.0]);
    let r = check(&poly(p.clone(), &f, None), &ValidationReference::default());
    assert_eq!(r.unreferenced_vertices, 1);
    assert!(!r.ok);
    p.pop();
    f.push(vec![0, 0, 1]);
    f.push(vec![0, 1, 9]);
    f.push(vec![0, 1]);
    let r = check(&poly(p, &f, None), &ValidationReference::default());
    assert_eq!(r.invalid_faces, 3);
    assert!(!r.ok);
}

#[test]
fn component_count_is_checked() {
    let (p, f) = tetra();
    let mut q = p.clone();
    q.extend(p.iter().map(|v| [v[0] + 3.0, v[1], v[2]]));
    let mut g = f.clone();
    g.extend(f.iter().map(|face| face.iter().map(|v| v + 4).collect()));
    let mut n = normals_of(&p, &f);
    n.extend(n.clone());
    let r = check(
        &poly(q.clone(), &g, None),
        &closed_reference(n.clone(), 1.0),
    );
    assert_eq!(r.components, 2);
    assert!(!r.ok);
    let reference = ValidationReference {
        components: Some(2),
        ..closed_reference(n, 1.0)
    };
    let r = check(&poly(q, &g, None), &reference);
    assert!(r.ok, "{:?}", r.problems);
}

#[test]
fn face_normals_override_proxy_normals() {
    let (p, f) = tetra();
    let n = normals_of(&p, &f);
    let reference = ValidationReference {
        proxy_normals: Some(vec![[0.0, 0.0, 1.0]; 4]),
        face_normals: Some(n),
        ..Default::default()
    };
    let r = check(&poly(p, &f, None), &reference);
    assert_eq!(r.flipped_faces, 0);
}

#[test]
fn polygons_are_validated_like_triangles() {
    // unit cube as 6 quads
    let p = vec![
        [0., 0., 0.],
        [1., 0., 0.],
        [1., 1., 0.],
        [0., 1., 0.],
        [0., 0., 1.],
        [1., 0., 1.],
        [1., 1., 1.],
        [0., 1., 1.],
    ];
    let f = vec![
        vec![0, 3, 2, 1],
        vec![4, 5, 6, 7],
        vec![0, 1, 5, 4],
        vec![1, 2, 6, 5],
        vec![2, 3, 7, 6],
        vec![3, 0, 4, 7],
    ];
    let n: Vec<Vec3> = vec![
        [0., 0., -1.],
        [0., 0., 1.],
        [0., -1., 0.],
        [1., 0., 0.],
        [0., 1., 0.],
        [-1., 0., 0.],
    ];
    let r = check(
        &poly(p.clone(), &f, None),
        &closed_reference(n.clone(), 1.0),
    );
    assert!(r.ok, "{:?}", r.problems);
    assert!((r.signed_volume - 1.0).abs() < 1e-12);
    let mut g = f.clone();
    g[1] = vec![4, 7, 6, 5];
    let r = check(&poly(p, &g, None), &closed_reference(n, 1.0));
    assert_eq!(r.flipped_faces, 1);
    assert_eq!(r.inconsistent_edges, 4);
}
