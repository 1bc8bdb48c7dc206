//! Issue 6's sweep: every mesh of the shared collection through load → repair → partition →
//! meshing at two k values (20 and 200, each capped at a tenth of the faces and raised to the
//! number of components) with both metrics. Asserts no panic, no NaN, and a valid meshing or a
//! documented error; prints one table row per run.
//!
//! The collection is found by `support::shared_meshes` (`VSAMESH_MESHES` overrides); without it
//! the test prints a note and passes. Meant
//! for release mode (about two minutes on two cores, most of it the 871 K-face dragon):
//! `cargo test --release -p vsamesh --test robust_shared_sweep -- --nocapture`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use std::time::Instant;
use vsamesh::mesh::io::read_mesh;
use vsamesh::mesh::repair::{repair, RepairOptions};
use vsamesh::meshing::{extract_mesh, MeshingError, MeshingOptions};
use vsamesh::{MetricKind, PartitionOptions};

/// Lloyd iterations per run: enough to move off the seeding, few enough for the time budget.
const ITERATIONS: usize = 5;

/// The k values of a mesh with `faces` faces and `components` components.
fn ks(faces: usize, components: usize) -> Vec<usize> {
    let mut ks: Vec<usize> = [20, 200]
        .iter()
        .map(|&k| k.min(faces / 10).max(components))
        .collect();
    ks.dedup();
    ks
}

/// One run's outcome: `Ok(summary)` or `Err(what is wrong)`.
fn run(mesh: &vsamesh::TriMesh, k: usize, metric: MetricKind) -> Result<String, String> {
    let mut options = PartitionOptions::default();
    options.model.metric = metric;
    options.k = Some(k);
    options.iterations = ITERATIONS;
    let (p, _) = vsamesh::partition(mesh, &options).map_err(|e| format!("partition: {e}"))?;
    if p.error.is_nan() || p.history.iter().any(|e| e.is_nan()) {
        return Err(format!("NaN distortion (history {:?})", p.history));
    }
    if let Some(i) = p
        .proxies
        .iter()
        .position(|q| !q.center.iter().chain(&q.normal).all(|c| c.is_finite()) || q.error.is_nan())
    {
        return Err(format!("proxy {i} not finite: {:?}", p.proxies[i]));
    }
    match extract_mesh(mesh, &p.labels, &p.proxies, &MeshingOptions::default()) {
        Ok(m) => {
            let v = &m.validation;
            if !m.max_anchor_displacement.is_finite()
                || m.mesh.positions.iter().flatten().any(|c| !c.is_finite())
            {
                return Err("non-finite output position".into());
            }
            if v.ok {
                Ok(format!("valid, {} faces", v.faces))
            } else {
                Err(format!("invalid: {}", v.problems.join("; ")))
            }
        }
        Err(e @ MeshingError::ClosedRegion { .. }) => Ok(format!("error (documented): {e}")),
        Err(e) => Err(format!("meshing error: {e}")),
    }
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release-mode test: cargo test --release -p vsamesh --test robust_shared_sweep"
)]
fn every_shared_mesh_through_the_pipeline() {
    let Some(dir) = support::shared_meshes() else {
        return;
    };
    let t_all = Instant::now();
    let mut failures = Vec::new();
    println!(
        "{:28} {:>7} {:>7}  {:44} {:>4} {:4}  {:>7}  result",
        "mesh", "faces", "comps", "repair", "k", "", "time s"
    );
    for path in support::manifest_files(&dir) {
        let file = path.file_name().unwrap().to_string_lossy().into_owned();
        let t = Instant::now();
        let loaded = read_mesh(&path).unwrap_or_else(|e| panic!("{file}: {e}"));
        let repaired = repair(&loaded.mesh, &RepairOptions::default())
            .unwrap_or_else(|e| panic!("{file}: repair: {e}"));
        let load_s = t.elapsed().as_secs_f64();
        let mesh = &repaired.mesh;
        let components = vsamesh::mesh::topology::Topology::new(mesh).num_components;
        let report = repaired.report.to_string();
        for k in ks(mesh.num_faces(), components) {
            for metric in [MetricKind::L21, MetricKind::L2] {
                let t = Instant::now();
                let outcome =
                    std::panic::catch_unwind(|| run(mesh, k, metric)).unwrap_or_else(|e| {
                        let msg = e
                            .downcast_ref::<String>()
                            .cloned()
                            .or_else(|| e.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                            .unwrap_or_default();
                        Err(format!("PANIC: {msg}"))
                    });
                let secs = t.elapsed().as_secs_f64();
                let text = match &outcome {
                    Ok(s) => s.clone(),
                    Err(e) => format!("FAIL {e}"),
                };
                println!(
                    "{file:28} {:>7} {components:>7}  {:44} {k:>4} {:4}  {secs:>7.2}  {text}",
                    mesh.num_faces(),
                    if report.is_empty() { "clean" } else { &report },
                    metric.name(),
                );
                if let Err(e) = outcome {
                    failures.push(format!("{file} k={k} {}: {e}", metric.name()));
                }
            }
        }
        println!("{file:28} (load + repair {load_s:.2} s)");
    }
    println!("total {:.1} s", t_all.elapsed().as_secs_f64());
    assert!(
        failures.is_empty(),
        "{} failing runs:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
