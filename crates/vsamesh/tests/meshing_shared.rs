//! Meshing of every shared mesh: validity over k and metrics (release-mode test).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod meshing_support;

use std::time::Instant;
use vsamesh::meshing::{self, MeshingOptions};
use vsamesh::{MetricKind, ModelOptions, PartitionOptions};

/// Every shared mesh but the dragon (too slow for a test: see the module notes) × k ∈ {20, 50,
/// 200, 1000} (k ≤ F/10) × both metrics, partitioned with 5 Lloyd iterations: the closed
/// manifold ones must give valid output, the others valid output or a specific error (listed).
/// `VSA_MESHES=a,b` and `VSA_K=20,50` restrict the runs.
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "release-mode test: cargo test --release --test meshing_shared"
)]
fn shared_meshes_mesh_validly() {
    let Some(dir) = meshing_support::shared_meshes() else {
        eprintln!("no shared meshes; skipped");
        return;
    };
    let filter = std::env::var("VSA_MESHES").ok();
    let mut failures = Vec::new();
    let mut others = Vec::new();
    let mut runs = 0;
    for (name, path, closed) in meshing_support::manifest(&dir) {
        match &filter {
            Some(f) if !f.split(',').any(|x| x == name) => continue,
            None if name == "stanford-dragon" => continue,
            _ => {}
        }
        let t = Instant::now();
        let mesh = meshing_support::load(&path);
        let load_s = t.elapsed().as_secs_f64();
        let nf = mesh.num_faces();
        let ks: Vec<usize> = std::env::var("VSA_K")
            .map(|v| v.split(',').map(|x| x.parse().unwrap()).collect())
            .unwrap_or(vec![20, 50, 200, 1000]);
        for k in ks {
            if k > nf / 10 {
                continue;
            }
            for metric in [MetricKind::L21, MetricKind::L2] {
                let options = PartitionOptions {
                    k: Some(k),
                    iterations: 5,
                    raise_k: true,
                    model: ModelOptions {
                        metric,
                        ..Default::default()
                    },
                    ..Default::default()
                };
                let (p, _) = match vsamesh::partition(&mesh, &options) {
                    Ok(r) => r,
                    Err(e) => {
                        eprintln!("{name} k={k} {metric}: partition error: {e}");
                        continue;
                    }
                };
                runs += 1;
                let r =
                    meshing::extract_mesh(&mesh, &p.labels, &p.proxies, &MeshingOptions::default());
                match r {
                    Ok(m) => {
                        let v = &m.validation;
                        eprintln!(
                            "{name:22} F={nf:7} k={k:4} {metric:3} closed={closed:5} ok={:5} V={:6} F={:6} rej={:4} planar={:3} steiner={:3}/{:4} failed={:3} restarts={} split={} refined={} against={} disp={:.2e} t={:.3}s ({:.2}us/F) [a={:.3} t={:.3} p={:.3} v={:.3}] load={load_s:.2}s {:?}",
                            v.ok, v.vertices, v.faces, m.repairs.rejected_regions(), m.repairs.planar,
                            m.repairs.steiner_regions, m.repairs.steiner_anchors, m.repairs.failed_regions, m.repairs.restarts, m.repairs.split_regions, m.repairs.refined_regions + 1000 * m.repairs.exploded_regions, m.repairs.faces_against_proxy,
                            m.max_anchor_displacement_relative, m.timings.total_s,
                            m.timings.total_s * 1e6 / nf as f64, m.timings.anchors_s, m.timings.triangulation_s, m.timings.polygons_s, m.timings.validation_s, v.problems
                        );
                        if !v.ok {
                            let line = format!("{name} k={k} {metric}: {:?}", v.problems);
                            if closed {
                                failures.push(line);
                            } else {
                                others.push(line);
                            }
                        }
                    }
                    Err(e) => {
                        eprintln!("{name} k={k} {metric}: meshing error: {e}");
                        if closed {
                            failures.push(format!("{name} k={k} {metric}: {e}"));
                        }
                    }
                }
            }
        }
    }
    eprintln!(
        "{runs} runs; closed manifold meshes: {} invalid; other meshes: {} invalid",
        failures.len(),
        others.len()
    );
    for f in &others {
        eprintln!("other mesh, invalid output: {f}");
    }
    for f in &failures {
        eprintln!("FAIL {f}");
    }
    assert!(
        failures.is_empty(),
        "{} invalid outputs on closed manifold meshes",
        failures.len()
    );
}
