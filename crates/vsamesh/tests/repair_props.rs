//! Property tests: random triangle soups on a small vertex grid (many coincident positions,
//! repeated indices, duplicate faces, fins, bow-ties, Möbius-like tangles). `MeshInfo` must
//! agree with brute-force definitions; `repair` must never panic, always leave a manifold mesh,
//! and be idempotent.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use proptest::prelude::*;
use std::collections::{BTreeMap, BTreeSet};
use vsamesh::mesh::repair::{repair, RepairError, RepairOptions};
use vsamesh::mesh::stats::MeshInfo;
use vsamesh::mesh::topology::Topology;
use vsamesh::TriMesh;

/// A soup: `#V` vertices, each at one of the 18 points of a 3×3×2 grid (so positions repeat),
/// and up to 40 triangles with arbitrary indices.
fn soup() -> impl Strategy<Value = TriMesh> {
    (3usize..24)
        .prop_flat_map(|nv| {
            (
                prop::collection::vec(0usize..18, nv),
                prop::collection::vec([0..nv as u32, 0..nv as u32, 0..nv as u32], 1..40),
            )
        })
        .prop_map(|(points, tris)| {
            let p = points
                .into_iter()
                .map(|i| [(i % 3) as f64, (i / 3 % 3) as f64, (i / 9) as f64])
                .collect();
            TriMesh::new(p, tris).unwrap()
        })
}

fn degenerate(t: [u32; 3]) -> bool {
    t[0] == t[1] || t[1] == t[2] || t[0] == t[2]
}

/// Brute force: (boundary, non-manifold edges, non-manifold vertices, duplicate faces, euler).
fn brute(m: &TriMesh) -> (usize, usize, usize, usize, i64) {
    let faces: Vec<[u32; 3]> = m
        .triangles()
        .iter()
        .copied()
        .filter(|&t| !degenerate(t))
        .collect();
    let mut edge_faces: BTreeMap<(u32, u32), Vec<usize>> = BTreeMap::new();
    for (f, t) in faces.iter().enumerate() {
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            edge_faces.entry((a.min(b), a.max(b))).or_default().push(f);
        }
    }
    let boundary = edge_faces.values().filter(|f| f.len() == 1).count();
    let nonmanifold = edge_faces.values().filter(|f| f.len() > 2).count();
    // fans: faces around v linked through manifold edges (v, x)
    let mut nm_vertices = 0;
    let vertices: BTreeSet<u32> = faces.iter().flatten().copied().collect();
    for &v in &vertices {
        let around: Vec<usize> = (0..faces.len())
            .filter(|&f| faces[f].contains(&v))
            .collect();
        let mut seen = vec![false; around.len()];
        let mut fans = 0;
        for start in 0..around.len() {
            if seen[start] {
                continue;
            }
            fans += 1;
            seen[start] = true;
            let mut stack = vec![start];
            while let Some(i) = stack.pop() {
                for &x in &faces[around[i]] {
                    if x == v {
                        continue;
                    }
                    let users = &edge_faces[&(v.min(x), v.max(x))];
                    if users.len() != 2 {
                        continue;
                    }
                    let other = if users[0] == around[i] {
                        users[1]
                    } else {
                        users[0]
                    };
                    let j = around.iter().position(|&g| g == other).unwrap();
                    if !seen[j] {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
        nm_vertices += usize::from(fans > 1);
    }
    let sets: BTreeSet<[u32; 3]> = faces
        .iter()
        .map(|t| {
            let mut k = *t;
            k.sort_unstable();
            k
        })
        .collect();
    let euler = vertices.len() as i64 - edge_faces.len() as i64 + faces.len() as i64;
    (
        boundary,
        nonmanifold,
        nm_vertices,
        faces.len() - sets.len(),
        euler,
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn info_matches_brute_force(m in soup()) {
        let i = MeshInfo::compute(&m);
        let (boundary, nm_edges, nm_vertices, duplicates, euler) = brute(&m);
        prop_assert_eq!(i.boundary_edges, boundary);
        prop_assert_eq!(i.nonmanifold_edges, nm_edges);
        prop_assert_eq!(i.nonmanifold_vertices, nm_vertices);
        prop_assert_eq!(i.duplicate_faces, duplicates);
        prop_assert_eq!(i.euler, euler);
        prop_assert_eq!(i.components, Topology::new(&m).num_components);
        prop_assert_eq!(
            i.degenerate_faces,
            m.triangles().iter().filter(|&&t| degenerate(t)).count()
        );
        prop_assert!(i.boundary_loops <= i.boundary_edges);
        prop_assert_eq!(i.boundary_loops == 0, i.boundary_edges == 0);
    }

    #[test]
    fn repair_always_yields_a_manifold_mesh_and_is_idempotent(m in soup()) {
        let out = match repair(&m, &RepairOptions::default()) {
            Ok(out) => out,
            Err(RepairError::AllFacesDegenerate { faces }) => {
                prop_assert_eq!(faces, m.num_faces());
                // every face repeats a position
                for f in 0..m.num_faces() {
                    let [a, b, c] = m.corners(f);
                    prop_assert!(a == b || b == c || a == c);
                }
                return Ok(());
            }
            Err(e) => panic!("{e}"),
        };
        let info = MeshInfo::compute(&out.mesh);
        prop_assert!(info.is_manifold(), "{:?}", info);
        prop_assert_eq!(info.degenerate_faces + info.duplicate_faces, 0);
        // the only coincident vertices left are the copies made by the cut
        prop_assert_eq!(info.duplicate_vertices, out.report.vertices_added);
        let topo = Topology::new(&out.mesh);
        prop_assert_eq!(topo.nonmanifold_edges, 0);
        if out.report.non_orientable_components == 0 {
            prop_assert_eq!(topo.inconsistent_edges, 0);
        }
        prop_assert_eq!(info.non_orientable_components, out.report.non_orientable_components);
        // correspondences
        for (o, &i) in out.face_map.iter().enumerate() {
            prop_assert_eq!(out.input_face[i as usize], o as u32);
        }
        for (v, &s) in out.vertex_source.iter().enumerate() {
            prop_assert_eq!(out.mesh.positions()[v], m.positions()[s as usize]);
        }
        // idempotent
        let again = repair(&out.mesh, &RepairOptions::default()).unwrap();
        prop_assert_eq!(&again.mesh, &out.mesh);
        prop_assert_eq!(again.report.faces_dropped() + again.report.flipped_faces, 0);
        prop_assert_eq!(again.report.welded_vertices, out.report.vertices_added);
        prop_assert_eq!(again.report.vertices_added, out.report.vertices_added);
    }

    #[test]
    fn any_options_never_panic(
        m in soup(),
        flags in prop::array::uniform5(any::<bool>()),
    ) {
        let mut o =RepairOptions::default();
        o.weld_vertices = flags[0];
        o.drop_degenerate_faces = flags[1];
        o.drop_duplicate_faces = flags[2];
        o.orient = flags[3];
        o.cut_nonmanifold = flags[4];
        if let Ok(out) = repair(&m, &o) {
            let info = MeshInfo::compute(&out.mesh);
            if o.cut_nonmanifold {
                prop_assert!(info.is_manifold(), "{:?}", info);
            }
            if o.orient && info.non_orientable_components == 0 {
                prop_assert_eq!(info.inconsistent_edges, 0);
            }
            prop_assert_eq!(out.face_map.len(), out.mesh.num_faces());
            prop_assert_eq!(out.input_face.len(), m.num_faces());
        }
    }

    #[test]
    fn counts_do_not_depend_on_numbering(
        (m, face_order, vertex_order) in soup().prop_flat_map(|m| {
            let (nf, nv) = (m.num_faces(), m.num_vertices());
            (
                Just(m),
                Just((0..nf).collect::<Vec<_>>()).prop_shuffle(),
                Just((0..nv as u32).collect::<Vec<_>>()).prop_shuffle(),
            )
        }),
    ) {
        let (p, t) = m.clone().into_parts();
        let mut p2 = vec![[0.0; 3]; p.len()];
        for (v, &to) in vertex_order.iter().enumerate() {
            p2[to as usize] = p[v];
        }
        let t2 = face_order.iter().map(|&f| t[f].map(|v| vertex_order[v as usize])).collect();
        let m2 = TriMesh::new(p2, t2).unwrap();
        let (a, b) = (MeshInfo::compute(&m), MeshInfo::compute(&m2));
        prop_assert_eq!(
            (a.boundary_edges, a.boundary_loops, a.nonmanifold_edges, a.nonmanifold_vertices),
            (b.boundary_edges, b.boundary_loops, b.nonmanifold_edges, b.nonmanifold_vertices)
        );
        prop_assert_eq!(
            (a.components, a.euler, a.inconsistent_edges, a.non_orientable_components),
            (b.components, b.euler, b.inconsistent_edges, b.non_orientable_components)
        );
        prop_assert_eq!(
            (a.duplicate_vertices, a.duplicate_faces, a.degenerate_faces, a.zero_area_faces),
            (b.duplicate_vertices, b.duplicate_faces, b.degenerate_faces, b.zero_area_faces)
        );
        match (repair(&m, &RepairOptions::default()), repair(&m2, &RepairOptions::default())) {
            (Ok(x), Ok(y)) => {
                let (mut rx, mut ry) = (x.report, y.report);
                // which class is the minority can depend on the order only through ties
                rx.flipped_faces = 0;
                ry.flipped_faces = 0;
                prop_assert_eq!(rx, ry);
                prop_assert_eq!(x.mesh.num_vertices(), y.mesh.num_vertices());
                prop_assert_eq!(x.mesh.num_faces(), y.mesh.num_faces());
            }
            (Err(x), Err(y)) => prop_assert_eq!(x, y),
            (x, y) => panic!("{x:?} vs {y:?}"),
        }
    }
}
