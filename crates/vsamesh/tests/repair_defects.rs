//! `MeshInfo` and `repair` on hand-made meshes, one per defect, with exact counts.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use vsamesh::geometry::Vec3;
use vsamesh::mesh::repair::{repair, RepairError, RepairOptions, RepairReport, Repaired};
use vsamesh::mesh::stats::MeshInfo;
use vsamesh::mesh::topology::Topology;
use vsamesh::{shapes, TriMesh};

fn mesh(p: Vec<Vec3>, t: Vec<[u32; 3]>) -> TriMesh {
    TriMesh::new(p, t).unwrap()
}

fn quad_points() -> Vec<Vec3> {
    vec![[0.0; 3], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]]
}

/// Faces as corner positions, in order: equal when two meshes are the same up to vertex
/// numbering.
fn face_positions(m: &TriMesh) -> Vec<[Vec3; 3]> {
    (0..m.num_faces()).map(|f| m.corners(f)).collect()
}

/// Faces as corner positions up to rotation: equal when two meshes have the same faces in the
/// same order with the same orientation.
fn oriented_faces(m: &TriMesh) -> Vec<[Vec3; 3]> {
    (0..m.num_faces()).map(|f| cyclic(m.corners(f))).collect()
}

/// Corner positions of `t`, rotated to start at the smallest, for orientation-aware compares.
fn cyclic(c: [Vec3; 3]) -> [Vec3; 3] {
    let i = (0..3)
        .min_by(|&a, &b| c[a].partial_cmp(&c[b]).unwrap())
        .unwrap();
    [c[i], c[(i + 1) % 3], c[(i + 2) % 3]]
}

/// Everything `repair` promises whatever the input, with the default options.
fn check(input: &TriMesh, out: &Repaired) {
    let m = &out.mesh;
    let info = MeshInfo::compute(m);
    assert_eq!(info.nonmanifold_edges, 0, "{info:?}");
    assert_eq!(info.nonmanifold_vertices, 0, "{info:?}");
    assert_eq!((info.degenerate_faces, info.duplicate_faces), (0, 0));
    assert_eq!(info.unreferenced_vertices, 0);
    let topo = Topology::new(m);
    assert_eq!(topo.nonmanifold_edges, 0);
    if out.report.non_orientable_components == 0 {
        assert_eq!(topo.inconsistent_edges, 0);
    }
    // correspondences
    assert_eq!(out.face_map.len(), m.num_faces());
    assert_eq!(out.input_face.len(), input.num_faces());
    assert!(out.face_map.windows(2).all(|w| w[0] < w[1]));
    for (o, &i) in out.face_map.iter().enumerate() {
        assert_eq!(out.input_face[i as usize], o as u32);
    }
    let dropped = out.input_face.iter().filter(|&&o| o == u32::MAX).count();
    assert_eq!(dropped, out.report.degenerate_faces);
    assert_eq!(
        input.num_faces() - m.num_faces(),
        out.report.faces_dropped()
    );
    // every kept face is its input face, possibly reversed; a duplicate has the same corners
    for (i, &o) in out.input_face.iter().enumerate() {
        if o == u32::MAX {
            continue;
        }
        let a = input.corners(i);
        let b = m.corners(o as usize);
        let (mut sa, mut sb) = (a, b);
        sa.sort_by(|x, y| x.partial_cmp(y).unwrap());
        sb.sort_by(|x, y| x.partial_cmp(y).unwrap());
        assert_eq!(sa, sb, "input face {i} → output face {o}");
    }
    let mut flipped = 0;
    for (o, &i) in out.face_map.iter().enumerate() {
        let a = cyclic(input.corners(i as usize));
        let b = cyclic(m.corners(o));
        if a != b {
            assert_eq!(a, cyclic([b[0], b[2], b[1]]));
            flipped += 1;
        }
    }
    assert_eq!(flipped, out.report.flipped_faces);
    // vertex copies sit exactly where their source is
    assert_eq!(out.vertex_source.len(), m.num_vertices());
    for (v, &s) in out.vertex_source.iter().enumerate() {
        assert_eq!(m.positions()[v], input.positions()[s as usize]);
    }
    assert!(out.vertex_source.windows(2).all(|w| w[0] <= w[1]));
    assert_eq!(
        m.num_vertices(),
        input.num_vertices() - out.report.welded_vertices - out.report.unreferenced_vertices
            + out.report.vertices_added
    );
    // idempotent: a repaired mesh comes back unchanged (welding re-merges the cut copies, the
    // cut splits them again)
    let again = repair(m, &RepairOptions::default()).unwrap();
    assert_eq!(&again.mesh, m);
    assert_eq!(
        again.face_map,
        (0..m.num_faces() as u32).collect::<Vec<_>>()
    );
    let r = again.report;
    assert_eq!(
        r.faces_dropped() + r.flipped_faces + r.unreferenced_vertices,
        0
    );
    assert_eq!(r.welded_vertices, out.report.vertices_added);
    assert_eq!(r.vertices_added, out.report.vertices_added);
    assert_eq!(
        r.non_orientable_components,
        out.report.non_orientable_components
    );
}

fn fix(m: &TriMesh) -> Repaired {
    let out = repair(m, &RepairOptions::default()).unwrap();
    check(m, &out);
    out
}

#[test]
fn clean_mesh_is_returned_unchanged() {
    for m in [
        shapes::cube(2),
        shapes::torus(2.0, 0.5, 8, 5),
        shapes::grid(3),
    ] {
        let out = fix(&m);
        assert!(out.report.is_clean(), "{}", out.report);
        assert_eq!(out.report.to_string(), "nothing to repair");
        assert_eq!(out.mesh, m);
        assert_eq!(MeshInfo::compute(&m).inconsistent_edges, 0);
    }
}

#[test]
fn two_triangles_opposite_orientation_are_consistent() {
    let m = mesh(quad_points(), vec![[0, 1, 2], [0, 2, 3]]);
    let i = MeshInfo::compute(&m);
    assert_eq!((i.edges, i.boundary_edges, i.boundary_loops), (5, 4, 1));
    assert_eq!((i.inconsistent_edges, i.components, i.euler), (0, 1, 1));
    assert!(i.consistently_oriented && !i.closed && i.is_manifold());
    assert!(fix(&m).report.is_clean());
}

#[test]
fn two_triangles_same_orientation_flip_the_second() {
    // 2 → 0 in both faces
    let m = mesh(quad_points(), vec![[0, 1, 2], [2, 0, 3]]);
    let i = MeshInfo::compute(&m);
    assert_eq!((i.inconsistent_edges, i.non_orientable_components), (1, 0));
    assert!(!i.consistently_oriented);
    let out = fix(&m);
    assert_eq!(out.report.flipped_faces, 1);
    assert_eq!(out.mesh.triangles(), &[[0, 1, 2], [2, 3, 0]]);
    assert_eq!(out.report.to_string(), "flipped 1 face");
}

#[test]
fn orientation_tie_on_count_flips_the_smaller_area() {
    // face 0 has area 1/2, face 1 area 1: face 0 is the minority by area
    let mut p = quad_points();
    p[3] = [0.0, 2.0, 0.0];
    let m = mesh(p, vec![[0, 1, 2], [2, 0, 3]]);
    let out = fix(&m);
    assert_eq!(out.report.flipped_faces, 1);
    assert_eq!(out.mesh.triangles(), &[[0, 2, 1], [2, 0, 3]]);
}

#[test]
fn majority_orientation_wins() {
    // a 3×3 grid (18 faces) with 5 faces flipped, including face 0
    let g = shapes::grid(3);
    let (p, mut t) = g.clone().into_parts();
    for f in [0, 4, 7, 11, 16] {
        t[f].swap(0, 1);
    }
    let m = mesh(p, t);
    let out = fix(&m);
    assert_eq!(out.report.flipped_faces, 5);
    assert_eq!(oriented_faces(&out.mesh), oriented_faces(&g));
}

#[test]
fn cube_with_one_face_flipped() {
    let cube = shapes::cube(1);
    let (p, mut t) = cube.clone().into_parts();
    t[7].swap(1, 2);
    let m = mesh(p, t);
    let i = MeshInfo::compute(&m);
    assert_eq!((i.inconsistent_edges, i.genus, i.euler), (3, Some(0), 2));
    let out = fix(&m);
    assert_eq!(out.report.flipped_faces, 1);
    assert_eq!(out.mesh, cube);
}

#[test]
fn bow_tie_vertex_is_split() {
    let p = vec![
        [0.0; 3],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [-1.0, 0.0, 0.0],
        [-1.0, -1.0, 0.0],
    ];
    let m = mesh(p, vec![[0, 1, 2], [0, 3, 4]]);
    let i = MeshInfo::compute(&m);
    assert_eq!((i.nonmanifold_edges, i.nonmanifold_vertices), (0, 1));
    assert_eq!(
        (i.boundary_edges, i.boundary_loops, i.components),
        (6, 2, 2)
    );
    let out = fix(&m);
    let r = out.report;
    assert_eq!(
        (
            r.nonmanifold_edges_cut,
            r.nonmanifold_vertices_split,
            r.vertices_added
        ),
        (0, 1, 1)
    );
    assert_eq!(out.mesh.num_vertices(), 6);
    // the copy of vertex 0 comes right after it
    assert_eq!(out.vertex_source, vec![0, 0, 1, 2, 3, 4]);
    assert_eq!(out.mesh.triangles(), &[[0, 2, 3], [1, 4, 5]]);
    assert_eq!(r.to_string(), "split 1 non-manifold vertex (+1 vertex)");
}

#[test]
fn three_faces_on_one_edge_are_separated() {
    let p = vec![
        [0.0; 3],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let m = mesh(p, vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]]);
    let i = MeshInfo::compute(&m);
    assert_eq!((i.nonmanifold_edges, i.nonmanifold_vertices), (1, 2));
    assert_eq!((i.edges, i.boundary_edges, i.components), (7, 6, 3));
    let out = fix(&m);
    let r = out.report;
    assert_eq!(
        (
            r.nonmanifold_edges_cut,
            r.nonmanifold_vertices_split,
            r.vertices_added
        ),
        (1, 2, 4)
    );
    let after = MeshInfo::compute(&out.mesh);
    assert_eq!(
        (after.vertices, after.components, after.boundary_edges),
        (9, 3, 9)
    );
    assert_eq!(after.boundary_loops, 3);
    // no face changed orientation: the three were never adjacent
    assert_eq!(r.flipped_faces, 0);
}

#[test]
fn fin_on_a_closed_cube_is_cut_off_and_the_cube_stays_closed() {
    let cube = shapes::cube(1);
    let (mut p, mut t) = cube.clone().into_parts();
    let [a, b, _] = t[0];
    p.push([5.0, 5.0, 5.0]);
    t.push([a, b, p.len() as u32 - 1]);
    let m = mesh(p, t);
    let i = MeshInfo::compute(&m);
    assert_eq!((i.nonmanifold_edges, i.nonmanifold_vertices), (1, 2));
    assert_eq!((i.boundary_edges, i.boundary_loops, i.genus), (2, 1, None));
    let out = fix(&m);
    let r = out.report;
    assert_eq!(
        (
            r.nonmanifold_edges_cut,
            r.nonmanifold_vertices_split,
            r.vertices_added
        ),
        (1, 2, 2)
    );
    let after = MeshInfo::compute(&out.mesh);
    assert_eq!(
        (after.components, after.boundary_edges, after.boundary_loops),
        (2, 3, 1)
    );
    // the cube part is the closed cube again
    let (op, ot) = out.mesh.clone().into_parts();
    let cube_part = mesh(op, ot[..12].to_vec());
    let c = MeshInfo::compute(&cube_part);
    assert!(c.closed && c.is_manifold() && c.consistently_oriented);
    assert_eq!(c.genus, Some(0));
    assert_eq!(face_positions(&cube_part), face_positions(&cube));
}

#[test]
fn two_cubes_sharing_an_edge_are_separated_at_it() {
    let a = shapes::cube(1);
    let b = shapes::translated(&a, [1.0, 1.0, 0.0]);
    let m = shapes::concat(&[a, b]);
    let welded = fix(&m);
    // welding the two touching corners' positions creates a non-manifold edge, which is cut
    let r = welded.report;
    assert_eq!(r.welded_vertices, 2);
    assert_eq!(
        (
            r.nonmanifold_edges_cut,
            r.nonmanifold_vertices_split,
            r.vertices_added
        ),
        (1, 2, 2)
    );
    let i = MeshInfo::compute(&welded.mesh);
    assert_eq!((i.components, i.genus, i.vertices), (2, Some(0), 16));
    // the input itself is two clean cubes
    let before = MeshInfo::compute(&m);
    assert_eq!(
        (before.duplicate_vertices, before.nonmanifold_edges),
        (2, 0)
    );
}

#[test]
fn duplicate_faces_including_reversed_copies() {
    let cube = shapes::cube(1);
    let (p, mut t) = cube.clone().into_parts();
    let (f3, f5) = (t[3], t[5]);
    t.push(f3);
    t.push([f5[2], f5[1], f5[0]]);
    t.push([f3[1], f3[2], f3[0]]);
    let m = mesh(p, t);
    let i = MeshInfo::compute(&m);
    assert_eq!(i.duplicate_faces, 3);
    assert!(i.nonmanifold_edges > 0);
    let out = fix(&m);
    assert_eq!(out.report.duplicate_faces, 3);
    assert_eq!(out.report.to_string(), "dropped 3 duplicate faces");
    assert_eq!(out.mesh, cube);
    assert_eq!(&out.input_face[12..], &[3, 5, 3]);
    assert_eq!(
        out.to_input_faces(&(0..12).collect::<Vec<u32>>(), 99)[12..],
        [3, 5, 3]
    );
}

#[test]
fn the_first_copy_is_kept_even_when_reversed() {
    // the reversed copy comes first: it is kept, then flipped back as the minority
    let cube = shapes::cube(1);
    let (p, t) = cube.clone().into_parts();
    let mut t2 = vec![[t[0][0], t[0][2], t[0][1]]];
    t2.extend_from_slice(&t);
    let m = mesh(p, t2);
    let out = fix(&m);
    assert_eq!(
        (out.report.duplicate_faces, out.report.flipped_faces),
        (1, 1)
    );
    assert_eq!(out.input_face[0], 0);
    assert_eq!(out.input_face[1], 0);
    assert_eq!(out.face_map[0], 0);
    assert_eq!(face_positions(&out.mesh)[1..], face_positions(&cube)[1..]);
    assert_eq!(cyclic(out.mesh.corners(0)), cyclic(cube.corners(0)));
}

#[test]
fn repeated_index_faces_are_dropped() {
    let cube = shapes::cube(1);
    let (p, t) = cube.clone().into_parts();
    let mut t2 = t.clone();
    t2.insert(5, [0, 0, 1]);
    t2.push([2, 2, 2]);
    let m = mesh(p, t2);
    let i = MeshInfo::compute(&m);
    assert_eq!((i.degenerate_faces, i.zero_area_faces), (2, 0));
    // degenerate faces are left out of the topology, except as Topology's singleton components
    assert_eq!((i.nonmanifold_edges, i.boundary_edges, i.euler), (0, 0, 2));
    assert_eq!((i.components, i.genus), (3, Some(0)));
    let out = fix(&m);
    assert_eq!(out.report.degenerate_faces, 2);
    assert_eq!(out.mesh, cube);
    assert_eq!(out.input_face[5], u32::MAX);
    assert_eq!(out.input_face[13], u32::MAX);
    assert_eq!(out.input_face[6], 5);
    assert_eq!(out.face_map[5], 6);
}

/// A Möbius band of `n` quads around the z axis (`2n` faces, `2n` vertices).
fn moebius(n: usize) -> TriMesh {
    let mut p = Vec::new();
    for i in 0..n {
        let a = i as f64 / n as f64 * std::f64::consts::TAU;
        for s in [0.3, -0.3] {
            let r = 2.0 + s * (a / 2.0).cos();
            p.push([r * a.cos(), r * a.sin(), s * (a / 2.0).sin()]);
        }
    }
    let (top, bot) = (|i: usize| 2 * i as u32, |i: usize| 2 * i as u32 + 1);
    let mut t = Vec::new();
    for i in 0..n {
        // half a turn at the seam: the top edge continues as the bottom one
        let (nt, nb) = if i + 1 < n {
            (top(i + 1), bot(i + 1))
        } else {
            (bot(0), top(0))
        };
        t.push([top(i), bot(i), nb]);
        t.push([top(i), nb, nt]);
    }
    mesh(p, t)
}

#[test]
fn moebius_band_is_non_orientable_and_left_alone() {
    let m = moebius(8);
    let i = MeshInfo::compute(&m);
    assert_eq!(
        (i.non_orientable_components, i.euler, i.boundary_loops),
        (1, 0, 1)
    );
    assert_eq!((i.boundary_edges, i.components, i.genus), (16, 1, None));
    assert!(i.inconsistent_edges > 0 && i.is_manifold());
    let out = fix(&m);
    assert_eq!(out.report.non_orientable_components, 1);
    assert_eq!(out.report.flipped_faces, 0);
    assert_eq!(out.mesh, m);
    assert_eq!(
        out.report.to_string(),
        "left 1 non-orientable component as is"
    );
}

#[test]
fn other_components_are_oriented_beside_a_moebius_band() {
    let cube = shapes::translated(&shapes::cube(1), [10.0, 0.0, 0.0]);
    let (p, mut t) = cube.clone().into_parts();
    t[4].swap(0, 2);
    let m = shapes::concat(&[moebius(6), mesh(p, t)]);
    let out = fix(&m);
    assert_eq!(out.report.non_orientable_components, 1);
    assert_eq!(out.report.flipped_faces, 1);
    assert_eq!(oriented_faces(&out.mesh)[12..], oriented_faces(&cube)[..]);
}

#[test]
fn triangle_soup_cube_is_welded() {
    let cube = shapes::cube(1);
    let mut p = Vec::new();
    let mut t = Vec::new();
    for f in 0..cube.num_faces() {
        let base = p.len() as u32;
        p.extend(cube.corners(f));
        t.push([base, base + 1, base + 2]);
    }
    let m = mesh(p, t);
    let i = MeshInfo::compute(&m);
    assert_eq!(
        (i.duplicate_vertices, i.boundary_edges, i.components),
        (28, 36, 12)
    );
    let out = fix(&m);
    assert_eq!(out.report.welded_vertices, 28);
    assert_eq!(out.report.to_string(), "welded 28 vertices");
    let after = MeshInfo::compute(&out.mesh);
    assert_eq!((after.vertices, after.edges, after.genus), (8, 18, Some(0)));
    assert!(after.closed && after.consistently_oriented);
    assert_eq!(face_positions(&out.mesh), face_positions(&cube));
}

#[test]
fn negative_zero_welds_with_zero() {
    let p = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [-0.0, 0.0, -0.0],
        [0.0, -1.0, 0.0],
    ];
    let m = mesh(p, vec![[0, 1, 2], [3, 4, 1]]);
    assert_eq!(MeshInfo::compute(&m).duplicate_vertices, 1);
    let out = fix(&m);
    assert_eq!(out.report.welded_vertices, 1);
    assert_eq!(out.mesh.triangles(), &[[0, 1, 2], [0, 3, 1]]);
}

#[test]
fn zero_area_faces_with_distinct_indices_are_kept() {
    // a tetrahedron with one edge split on one side only, closed by a flat sliver
    let p = vec![
        [0.0; 3],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.5, 0.0, 0.0],
    ];
    let (a, b, c, d, mid) = (0, 1, 2, 3, 4);
    // the tetrahedron is [a, c, b], [a, b, d], [b, c, d], [c, a, d]; its first face is split
    let t2 = vec![
        [a, c, mid],
        [mid, c, b],
        [a, b, d],
        [b, c, d],
        [c, a, d],
        [a, mid, b],
    ];
    let m = mesh(p, t2);
    let i = MeshInfo::compute(&m);
    assert_eq!((i.zero_area_faces, i.degenerate_faces), (1, 0));
    assert!(i.closed && i.is_manifold() && i.consistently_oriented);
    assert_eq!(i.genus, Some(0));
    let out = fix(&m);
    assert!(out.report.is_clean());
    assert_eq!(out.mesh, m);
}

#[test]
fn welding_can_make_faces_degenerate() {
    // vertex 3 duplicates vertex 0, so face [0, 1, 3] repeats an index once welded
    let mut p = quad_points();
    p.push([0.0; 3]);
    let m = mesh(p, vec![[0, 1, 2], [0, 1, 4], [0, 2, 3]]);
    let i = MeshInfo::compute(&m);
    assert_eq!((i.degenerate_faces, i.zero_area_faces), (0, 1));
    let out = fix(&m);
    assert_eq!(
        (out.report.welded_vertices, out.report.degenerate_faces),
        (1, 1)
    );
    assert_eq!(out.input_face, vec![0, u32::MAX, 1]);
    assert_eq!(
        out.report.to_string(),
        "welded 1 vertex, dropped 1 degenerate face"
    );
}

#[test]
fn unreferenced_vertices_are_removed() {
    let mut p = quad_points();
    p.insert(0, [9.0; 3]);
    p.push([7.0; 3]);
    let m = mesh(p, vec![[1, 2, 3], [1, 3, 4]]);
    assert_eq!(MeshInfo::compute(&m).unreferenced_vertices, 2);
    let out = fix(&m);
    assert_eq!(out.report.unreferenced_vertices, 2);
    assert_eq!(out.mesh.triangles(), &[[0, 1, 2], [0, 2, 3]]);
    assert_eq!(out.vertex_source, vec![1, 2, 3, 4]);
}

#[test]
fn only_degenerate_faces_is_an_error() {
    let mut p = quad_points();
    p.push([1.0, 0.0, 0.0]);
    let m = mesh(p, vec![[0, 0, 1], [1, 4, 2]]);
    let err = repair(&m, &RepairOptions::default()).unwrap_err();
    assert_eq!(err, RepairError::AllFacesDegenerate { faces: 2 });
    assert!(err.to_string().contains("all 2 faces are degenerate"));
    // without welding, face 1 survives
    let mut o = RepairOptions::default();
    o.weld_vertices = false;
    assert_eq!(repair(&m, &o).unwrap().mesh.num_faces(), 1);
}

#[test]
fn every_step_can_be_switched_off() {
    // a soup cube with a flipped face, a duplicate, a degenerate face and a fin
    let cube = shapes::cube(1);
    let mut p = Vec::new();
    let mut t = Vec::new();
    for f in 0..cube.num_faces() {
        let base = p.len() as u32;
        p.extend(cube.corners(f));
        t.push([base, base + 1, base + 2]);
    }
    t[2].swap(0, 1);
    t.push([t[3][1], t[3][2], t[3][0]]);
    t.push([0, 0, 1]);
    let m = mesh(p, t);

    let none = repair(&m, &RepairOptions::none()).unwrap();
    assert!(none.report.is_clean());
    assert_eq!(none.mesh, m);

    let mut o = RepairOptions::none();
    o.weld_vertices = true;
    let r = repair(&m, &o).unwrap().report;
    // (`RepairReport` is `#[non_exhaustive]`: no struct literal outside the crate)
    let mut welded = RepairReport::default();
    welded.welded_vertices = 28;
    assert_eq!(r, welded);

    o.drop_degenerate_faces = true;
    o.drop_duplicate_faces = true;
    let out = repair(&m, &o).unwrap();
    assert_eq!(
        (out.report.degenerate_faces, out.report.duplicate_faces),
        (1, 1)
    );
    assert_eq!(MeshInfo::compute(&out.mesh).inconsistent_edges, 3);

    o.orient = true;
    let out = repair(&m, &o).unwrap();
    assert_eq!(out.report.flipped_faces, 1);
    assert_eq!(oriented_faces(&out.mesh), oriented_faces(&cube));
}

#[test]
fn kept_degenerate_faces_join_the_first_fan_when_cutting() {
    // bow-tie plus a degenerate face on the shared vertex, degenerate faces kept
    let p = vec![
        [0.0; 3],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [-1.0, 0.0, 0.0],
        [-1.0, -1.0, 0.0],
    ];
    let m = mesh(p, vec![[0, 0, 3], [0, 1, 2], [0, 3, 4]]);
    let mut o = RepairOptions::default();
    o.drop_degenerate_faces = false;
    let out = repair(&m, &o).unwrap();
    assert_eq!(out.report.vertices_added, 1);
    let info = MeshInfo::compute(&out.mesh);
    assert!(info.is_manifold());
    assert_eq!(info.degenerate_faces, 1);
    // vertex 0's copies: 0 (the fan of face 1, holding the lowest regular corner) and 1
    assert_eq!(out.mesh.triangles(), &[[0, 0, 4], [0, 2, 3], [1, 4, 5]]);
}
