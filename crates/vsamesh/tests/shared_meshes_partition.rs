//! Issue 2's sweep: every shared mesh loads (or gives a clear error), gets `info`, and
//! partitions at k ∈ {10, 200} with both metrics without panic or NaN, into connected regions
//! covering every face.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use std::time::Instant;
use vsamesh::mesh::io::read_mesh;
use vsamesh::mesh::repair::{repair, RepairOptions};
use vsamesh::mesh::stats::MeshInfo;
use vsamesh::mesh::topology::Topology;
use vsamesh::{MetricKind, PartitionOptions, Seeding};

#[test]
fn every_shared_mesh_partitions_at_k10_and_k200_with_both_metrics() {
    let Some(dir) = support::shared_meshes() else {
        return;
    };
    let files = support::manifest_files(&dir);
    assert!(files.len() >= 21, "manifest lists {} meshes", files.len());
    for path in files {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let big = std::fs::metadata(&path)
            .map(|m| m.len() > 10_000_000)
            .unwrap_or(false);
        if big && cfg!(debug_assertions) {
            eprintln!("{name}: skipped in debug builds (run with --release)");
            continue;
        }
        let loaded = read_mesh(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        let info = MeshInfo::compute(&loaded.mesh);
        assert!(info.diagonal.is_finite() && info.area.is_finite(), "{name}");
        let mesh = repair(&loaded.mesh, &RepairOptions::default())
            .unwrap()
            .mesh;
        let topo = Topology::new(&mesh);
        for metric in [MetricKind::L21, MetricKind::L2] {
            for k in [10, 200] {
                let t = Instant::now();
                let mut options = PartitionOptions::default();
                options.k = Some(k);
                options.iterations = 5;
                options.raise_k = true;
                options.seeding = Seeding::Hierarchical;
                options.model.metric = metric;
                let (p, _) = vsamesh::partition(&mesh, &options)
                    .unwrap_or_else(|e| panic!("{name} k={k} {metric}: {e}"));
                let k_used = p.k();
                assert_eq!(k_used, k.max(topo.num_components), "{name}");
                assert_eq!(p.k_raised_from.is_some(), k < topo.num_components, "{name}");
                assert!(
                    p.error.is_finite() && p.error >= 0.0,
                    "{name} k={k} {metric}: error {}",
                    p.error
                );
                assert!(p.history.iter().all(|e| e.is_finite()), "{name}");
                for q in &p.proxies {
                    assert!(
                        q.normal.iter().chain(&q.center).all(|c| c.is_finite()),
                        "{name}: NaN proxy"
                    );
                    assert!(q.error.is_finite() && q.faces > 0, "{name}");
                }
                assert_eq!(p.labels.len(), mesh.num_faces());
                assert!(
                    support::regions_connected(&topo, &p.labels, k_used),
                    "{name} k={k} {metric}: disconnected region"
                );
                eprintln!(
                    "{name:28} k={k_used:4} {metric:3}: error {:.4e} ({} faces, {:.2} s)",
                    p.error,
                    mesh.num_faces(),
                    t.elapsed().as_secs_f64()
                );
            }
        }
    }
}

#[test]
fn piecewise_planar_blade_is_exact_at_k200_with_defaults() {
    // blade is made of fewer than 200 planar facets: the default pipeline must find them all
    // (this pins the teleportation inside hierarchical seeding; without it the error is 0.40)
    let Some(dir) = support::shared_meshes() else {
        return;
    };
    let loaded = read_mesh(&dir.join("blade.off")).unwrap();
    let mesh = repair(&loaded.mesh, &RepairOptions::default())
        .unwrap()
        .mesh;
    let mut options = PartitionOptions::default();
    options.k = Some(200);
    let (p, _) = vsamesh::partition(&mesh, &options).unwrap();
    assert!(
        p.error < 1e-12 * mesh.area(),
        "blade k=200 L2,1 error {}",
        p.error
    );
}
