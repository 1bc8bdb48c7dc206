//! `MeshInfo` against every figure of ../shared/meshes/MANIFEST.tsv, and `repair` on every
//! shared mesh: the result must be manifold, free of degenerate and duplicate faces, and
//! consistently oriented.
//!
//! `VSAMESH_MESHES` overrides the folder; without the collection the test prints a note and
//! passes. Meshes over 200k faces (the dragon) only run in release builds. Timings:
//! `cargo test --release -p vsamesh --test repair_manifest -- --nocapture`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use std::time::Instant;
use vsamesh::mesh::io::read_mesh;
use vsamesh::mesh::repair::{repair, RepairOptions};
use vsamesh::mesh::stats::MeshInfo;
use vsamesh::mesh::topology::Topology;
use vsamesh::TriMesh;

/// Plain union-find for the brute-force figures below.
fn find(parent: &mut [usize], mut x: usize) -> usize {
    while parent[x] != x {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    x
}

/// The manifest's other definitions, brute force: components of faces sharing a *vertex*, and
/// boundary loops as connected pieces of the graph of boundary edges. They agree with `info`
/// whenever there is no non-manifold vertex.
fn vertex_connected(mesh: &TriMesh) -> (usize, usize) {
    let nv = mesh.num_vertices();
    let mut parent: Vec<usize> = (0..nv).collect();
    for t in mesh.triangles() {
        for i in 0..2 {
            let (a, b) = (
                find(&mut parent, t[i] as usize),
                find(&mut parent, t[i + 1] as usize),
            );
            parent[a.max(b)] = a.min(b);
        }
    }
    let mut roots: Vec<usize> = mesh
        .triangles()
        .iter()
        .map(|t| find(&mut parent, t[0] as usize))
        .collect();
    roots.sort_unstable();
    roots.dedup();
    let components = roots.len();

    let mut count = std::collections::HashMap::new();
    for t in mesh.triangles() {
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            *count.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    let mut parent: Vec<usize> = (0..nv).collect();
    let mut on_boundary = vec![false; nv];
    for (&(a, b), &n) in &count {
        if n == 1 {
            on_boundary[a as usize] = true;
            on_boundary[b as usize] = true;
            let (ra, rb) = (find(&mut parent, a as usize), find(&mut parent, b as usize));
            parent[ra.max(rb)] = ra.min(rb);
        }
    }
    let loops = (0..nv)
        .filter(|&v| on_boundary[v] && find(&mut parent, v) == v)
        .count();
    (components, loops)
}

/// Checks every figure the manifest's notes state. Components and boundary loops are compared
/// with `info` where no vertex is non-manifold, and with the vertex-connected definitions the
/// manifest uses otherwise.
fn check_notes(name: &str, notes: &str, info: &MeshInfo, mesh: &TriMesh) -> Vec<String> {
    let (vertex_components, vertex_loops) = if info.nonmanifold_vertices == 0 {
        (info.components, info.boundary_loops)
    } else {
        vertex_connected(mesh)
    };
    let mut bad = Vec::new();
    let mut expect = |what: &str, want: i64, got: i64| {
        if want != got {
            bad.push(format!("{name}: {what}: manifest {want}, info {got}"));
        }
    };
    for part in notes.split("; ") {
        let words: Vec<&str> = part.split_whitespace().collect();
        let num = |i: usize| {
            words
                .get(i)
                .and_then(|w| w.trim_end_matches(',').parse::<i64>().ok())
        };
        match words.as_slice() {
            ["closed"] => expect("boundary edges", 0, info.boundary_edges as i64),
            ["open:", _, "boundary", "edges", "in", _, "loops"] => {
                expect(
                    "boundary edges",
                    num(1).unwrap(),
                    info.boundary_edges as i64,
                );
                expect("boundary loops", num(5).unwrap(), vertex_loops as i64);
            }
            ["manifold"] => {
                expect("non-manifold edges", 0, info.nonmanifold_edges as i64);
                expect("non-manifold vertices", 0, info.nonmanifold_vertices as i64);
            }
            ["NON-MANIFOLD:", _, "edges,", _, "vertices"] => {
                expect(
                    "non-manifold edges",
                    num(1).unwrap(),
                    info.nonmanifold_edges as i64,
                );
                expect(
                    "non-manifold vertices",
                    num(3).unwrap(),
                    info.nonmanifold_vertices as i64,
                );
            }
            [_, "component" | "components"] => {
                expect("components", num(0).unwrap(), vertex_components as i64)
            }
            ["consistently", "oriented"] => {
                expect("inconsistent edges", 0, info.inconsistent_edges as i64)
            }
            ["euler", _] => expect("euler", num(1).unwrap(), info.euler),
            ["genus", _] => expect(
                "genus",
                num(1).unwrap(),
                info.genus.map_or(-1, |g| g as i64),
            ),
            [_, "unreferenced", "vertices"] => expect(
                "unreferenced vertices",
                num(0).unwrap(),
                info.unreferenced_vertices as i64,
            ),
            [_, "duplicate", "vertex", "positions"] => expect(
                "duplicate vertices",
                num(0).unwrap(),
                info.duplicate_vertices as i64,
            ),
            [_, "zero-area", "faces"] => expect(
                "zero-area faces",
                num(0).unwrap(),
                info.zero_area_faces as i64,
            ),
            _ => {}
        }
    }
    bad
}

#[test]
fn info_matches_manifest_and_repair_cleans_every_shared_mesh() {
    let Some(dir) = support::shared_meshes() else {
        eprintln!("note: shared meshes not found (set VSAMESH_MESHES); skipping");
        return;
    };
    let mut bad = Vec::new();
    let (mut checked, mut skipped) = (0, 0);
    for e in support::manifest(&dir) {
        let (name, file, notes) = (e.name.as_str(), e.file.as_str(), e.notes.as_str());
        if cfg!(debug_assertions) && e.faces > 200_000 {
            println!("{name}: skipped in debug builds (run with --release)");
            skipped += 1;
            continue;
        }
        let mesh = read_mesh(&dir.join(file)).unwrap().mesh;
        let t = Instant::now();
        let info = MeshInfo::compute(&mesh);
        let info_s = t.elapsed().as_secs_f64();
        bad.extend(check_notes(name, notes, &info, &mesh));
        assert_eq!(info.faces, e.faces, "{name}");

        let t = Instant::now();
        let fixed = repair(&mesh, &RepairOptions::default()).unwrap();
        let repair_s = t.elapsed().as_secs_f64();
        println!(
            "{name:22} {:>7} F  info {info_s:.3} s  repair {repair_s:.3} s  {}",
            info.faces, fixed.report
        );
        let after = MeshInfo::compute(&fixed.mesh);
        assert!(after.is_manifold(), "{name}: {after:?}");
        assert_eq!(after.duplicate_faces + after.degenerate_faces, 0, "{name}");
        let topo = Topology::new(&fixed.mesh);
        assert_eq!(topo.nonmanifold_edges, 0, "{name}");
        if fixed.report.non_orientable_components == 0 {
            assert_eq!(topo.inconsistent_edges, 0, "{name}");
        }
        checked += 1;
    }
    assert_eq!(checked + skipped, 21);
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}
