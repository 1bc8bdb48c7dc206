//! Criterion benchmarks, one group per pipeline stage, throughput in faces.
//!
//! Meshes: `data/fandisk.obj` (shipped) and, when the shared test set is next to the repository
//! (`../shared/meshes`, or `VSAMESH_MESHES`), armadillo (86K faces) and the dragon (871K).
//! Run: `cargo bench -p vsamesh --bench stages` (a group: `-- lloyd_iteration`).
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use std::path::PathBuf;
use std::time::Duration;
use vsamesh::eval::{hausdorff, DistanceOptions};
use vsamesh::mesh::io::read_mesh;
use vsamesh::mesh::repair::{repair, RepairOptions};
use vsamesh::mesh::topology::Topology;
use vsamesh::meshing::{extract_mesh, MeshingOptions};
use vsamesh::{Approximator, Assignment, MetricKind, ModelOptions, Seeding, TriMesh};

fn meshes() -> Vec<(String, PathBuf)> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut out = vec![("fandisk".to_string(), root.join("data/fandisk.obj"))];
    let shared = std::env::var_os("VSAMESH_MESHES")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("../shared/meshes"));
    for (name, file) in [
        ("armadillo", "armadillo.obj"),
        ("dragon", "stanford-dragon.ply"),
    ] {
        let p = shared.join(file);
        if p.is_file() {
            out.push((name.to_string(), p));
        }
    }
    out
}

fn load(path: &std::path::Path) -> TriMesh {
    let loaded = read_mesh(path).unwrap();
    repair(&loaded.mesh, &RepairOptions::default())
        .unwrap()
        .mesh
}

fn stages(c: &mut Criterion) {
    for (name, path) in meshes() {
        let mesh = load(&path);
        let nf = mesh.num_faces() as u64;
        let big = nf > 500_000;
        let mut g = c.benchmark_group(name.as_str());
        g.throughput(Throughput::Elements(nf));
        g.sample_size(10);
        g.measurement_time(Duration::from_secs(if big { 20 } else { 5 }));
        g.bench_function("load", |b| b.iter(|| read_mesh(&path).unwrap()));
        g.bench_function("repair", |b| {
            b.iter(|| repair(&mesh, &RepairOptions::default()).unwrap())
        });
        g.bench_function("topology", |b| b.iter(|| Topology::new(&mesh)));
        for metric in [MetricKind::L21, MetricKind::L2] {
            let mut options = ModelOptions::default();
            options.metric = metric;
            g.bench_function(format!("fitting_setup/{metric}"), |b| {
                b.iter(|| Approximator::new(&mesh, &options).unwrap())
            });
            let mut base = Approximator::new(&mesh, &options).unwrap();
            base.seed(200, Seeding::Hierarchical, 0).unwrap();
            g.bench_function(format!("seeding_hierarchical_k200/{metric}"), |b| {
                b.iter_batched(
                    || Approximator::new(&mesh, &options).unwrap(),
                    |mut ap| ap.seed(200, Seeding::Hierarchical, 0).unwrap(),
                    BatchSize::LargeInput,
                )
            });
            g.bench_function(format!("lloyd_iteration_k200/{metric}"), |b| {
                b.iter_batched(
                    || base.clone(),
                    |mut ap| ap.iterate().unwrap(),
                    BatchSize::LargeInput,
                )
            });
            // boundary relaxation after its first flood: ten iterations and the final refit
            let mut relaxed = base.clone();
            relaxed.set_assignment(Assignment::Boundary);
            relaxed.run(1).unwrap();
            g.bench_function(format!("boundary_10_iterations_k200/{metric}"), |b| {
                b.iter_batched(
                    || relaxed.clone(),
                    |mut ap| ap.run(10).unwrap(),
                    BatchSize::LargeInput,
                )
            });
            g.bench_function(format!("merge_search_k200/{metric}"), |b| {
                b.iter(|| base.best_merge())
            });
            let (labels, proxies) = (base.labels(), base.proxies());
            g.bench_function(format!("meshing_k200/{metric}"), |b| {
                b.iter(|| {
                    extract_mesh(&mesh, &labels, &proxies, &MeshingOptions::default()).unwrap()
                })
            });
        }
        let mut ap = Approximator::new(&mesh, &ModelOptions::default()).unwrap();
        ap.seed(200, Seeding::Hierarchical, 0).unwrap();
        let out = extract_mesh(
            &mesh,
            &ap.labels(),
            &ap.proxies(),
            &MeshingOptions::default(),
        )
        .unwrap();
        let (tris, _) = out.mesh.fan_triangles();
        let approx = TriMesh::new(out.mesh.positions.clone(), tris).unwrap();
        let mut options = DistanceOptions::default();
        options.samples = 100_000;
        g.bench_function("eval_hausdorff_100k", |b| {
            b.iter(|| hausdorff(&mesh, &approx, &options).unwrap())
        });
        g.finish();
    }
}

criterion_group!(benches, stages);
criterion_main!(benches);
