//! Meshing of procedural shapes with known answers (paper §4).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use vsamesh::meshing::{self, MeshingOptions, OutputKind};
use vsamesh::{shapes, MetricKind, ModelOptions, PartitionOptions, TriMesh};

fn partition(mesh: &TriMesh, k: usize, metric: MetricKind, seed: u64) -> vsamesh::Partition {
    let options = PartitionOptions {
        k: Some(k),
        seed,
        model: ModelOptions {
            metric,
            ..Default::default()
        },
        ..Default::default()
    };
    vsamesh::partition(mesh, &options).unwrap().0
}

fn mesh_it(mesh: &TriMesh, p: &vsamesh::Partition, output: OutputKind) -> meshing::Meshing {
    let options = MeshingOptions {
        output,
        ..Default::default()
    };
    meshing::extract_mesh(mesh, &p.labels, &p.proxies, &options).unwrap()
}

#[test]
fn cube_k6_gives_8_vertices_and_6_quads() {
    for n in [1, 2, 5] {
        let mesh = shapes::cube(n);
        for metric in [MetricKind::L21, MetricKind::L2] {
            let p = partition(&mesh, 6, metric, 0);
            let m = mesh_it(&mesh, &p, OutputKind::Polygons);
            assert!(m.validation.ok, "{:?}", m.validation.problems);
            assert_eq!(m.mesh.positions.len(), 8, "n={n} {metric}");
            assert_eq!(m.mesh.num_faces(), 6, "n={n} {metric}");
            assert!(m.mesh.faces().all(|f| f.len() == 4));
            assert_eq!(m.triangles.len(), 12);
            assert!(m.max_anchor_displacement < 1e-12);
            let t = mesh_it(&mesh, &p, OutputKind::Triangles);
            assert!(t.validation.ok, "{:?}", t.validation.problems);
            assert_eq!(t.mesh.num_faces(), 12);
        }
    }
}
