//! Issue 6, limits: no recursion that can overflow the stack on large meshes. The whole
//! pipeline (read, repair, partition, meshing) runs on the largest shared mesh, the 871 K-face
//! Stanford dragon, with every thread — the caller and each rayon worker — limited to 1 MiB of
//! stack (the default is 8 MiB for the main thread and 2 MiB for spawned ones;
//! `VSAMESH_STACK_KIB` sets another size).
//!
//! Ignored by default (about half a minute in release mode):
//! `cargo test --release -p vsamesh --test robust_limits -- --ignored --nocapture`.
//! The shared meshes are found by `support::shared_meshes` (`VSAMESH_MESHES` overrides).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use std::path::PathBuf;
use std::time::Instant;
use vsamesh::mesh::io::read_mesh;
use vsamesh::mesh::repair::{repair, RepairOptions};
use vsamesh::meshing::{extract_mesh, MeshingOptions};
use vsamesh::PartitionOptions;

/// Stack size of every thread, bytes: 1 MiB, or `VSAMESH_STACK_KIB` KiB.
fn stack() -> usize {
    std::env::var("VSAMESH_STACK_KIB")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
        .map_or(1 << 20, |k| k << 10)
}

fn dragon() -> Option<PathBuf> {
    let path = support::shared_meshes()?.join("stanford-dragon.ply");
    if path.is_file() {
        Some(path)
    } else {
        eprintln!("note: {} not found; skipping", path.display());
        None
    }
}

#[test]
#[ignore = "slow: the 871 K-face dragon; run in release mode with --ignored"]
fn dragon_pipeline_runs_on_1_mib_stacks() {
    let Some(path) = dragon() else { return };
    let stack = stack();
    let worker = std::thread::Builder::new()
        .name("small-stack".into())
        .stack_size(stack)
        .spawn(move || {
            let pool = rayon::ThreadPoolBuilder::new()
                .stack_size(stack)
                .build()
                .unwrap();
            pool.install(|| {
                let t = Instant::now();
                let loaded = read_mesh(&path).unwrap();
                let mesh = repair(&loaded.mesh, &RepairOptions::default())
                    .unwrap()
                    .mesh;
                let mut options = PartitionOptions::default();
                options.k = Some(200);
                options.iterations = 5;
                let (p, _) = vsamesh::partition(&mesh, &options).unwrap();
                let m =
                    extract_mesh(&mesh, &p.labels, &p.proxies, &MeshingOptions::default()).unwrap();
                println!(
                    "dragon: {} faces, k = {}, error {:.4e}, output {} faces (valid: {}), {:.1} s \
                     on {} threads with {} KiB stacks",
                    mesh.num_faces(),
                    p.proxies.len(),
                    p.error,
                    m.validation.faces,
                    m.validation.ok,
                    t.elapsed().as_secs_f64(),
                    rayon::current_num_threads(),
                    stack >> 10
                );
            });
        })
        .unwrap();
    worker.join().expect("no stack overflow or panic");
}
