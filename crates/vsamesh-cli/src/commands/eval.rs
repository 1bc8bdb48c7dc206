//! `vsamesh eval`: distances between two meshes, or the distortion of a labelled mesh.

use crate::args::{EvalArgs, MetricArg, SamplingArg};
use crate::CliError;
use serde_json::{json, Value};
use vsamesh::eval::{distortion, hausdorff, parse_labels, DistanceOptions, OneSided, Sampling};
use vsamesh::mesh::io::read_mesh;
use vsamesh::MetricKind;

fn one_sided(s: &OneSided) -> Value {
    json!({
        "max": s.max, "mean": s.mean, "rms": s.rms,
        "max_relative": s.max_relative, "mean_relative": s.mean_relative, "rms_relative": s.rms_relative,
        "samples": s.samples, "face_samples": s.samples, "vertex_samples": s.vertex_samples,
        "edge_samples": s.edge_samples, "max_at": s.max_at, "max_on": s.max_on.name(),
        "max_upper": s.max_upper,
    })
}

/// Runs `eval`.
pub fn run(a: &EvalArgs, quiet: bool) -> Result<(), CliError> {
    let read = |p: &std::path::Path| read_mesh(p).map_err(|e| CliError::Input(e.to_string()));
    let ma = read(&a.a)?;
    match &a.b {
        Some(b) => {
            let mb = read(b)?;
            let mut options = DistanceOptions::default();
            options.samples = a.samples;
            options.seed = a.seed;
            options.include_vertices = !a.no_vertices;
            options.sampling = match a.sampling {
                SamplingArg::Metro => Sampling::Metro,
                SamplingArg::Faces => Sampling::Faces,
            };
            options.upper_bound = a.upper_bound;
            let r = hausdorff(&ma.mesh, &mb.mesh, &options)
                .map_err(|e| CliError::Usage(e.to_string()))?;
            if a.json {
                println!(
                    "{}",
                    json!({
                        "a": a.a.display().to_string(), "b": b.display().to_string(),
                        "hausdorff": r.hausdorff, "mean": r.mean, "rms": r.rms,
                        "hausdorff_relative": r.hausdorff_relative, "mean_relative": r.mean_relative,
                        "rms_relative": r.rms_relative, "diagonal": r.diagonal,
                        "a_to_b": one_sided(&r.a_to_b), "b_to_a": one_sided(&r.b_to_a),
                        "samples_a": r.a_to_b.samples, "samples_b": r.b_to_a.samples,
                        "sampling": options.sampling.name(),
                        "hausdorff_upper": r.hausdorff_upper,
                        "upper_converged": r.upper_converged,
                        "hausdorff_upper_relative": r.hausdorff_upper.map(|u| u / r.diagonal),
                        "include_vertices": options.include_vertices,
                    })
                );
            } else if !quiet {
                println!(
                    "hausdorff  {:.6e} ({:.4} % of A's diagonal {:.6})",
                    r.hausdorff,
                    100.0 * r.hausdorff_relative,
                    r.diagonal
                );
                if let Some(u) = r.hausdorff_upper {
                    println!(
                        "upper      {:.6e} ({:.4} %): a certified bound, H lies in [hausdorff, upper]",
                        u,
                        100.0 * u / r.diagonal
                    );
                }
                println!(
                    "mean       {:.6e} ({:.4} %)",
                    r.mean,
                    100.0 * r.mean_relative
                );
                println!("rms        {:.6e} ({:.4} %)", r.rms, 100.0 * r.rms_relative);
                for (name, s) in [("A -> B", &r.a_to_b), ("B -> A", &r.b_to_a)] {
                    println!(
                        "{name}     max {:.6e} (on a {}), mean {:.6e}, rms {:.6e} \
                         ({} face, {} edge, {} vertex samples)",
                        s.max,
                        s.max_on.name(),
                        s.mean,
                        s.rms,
                        s.samples,
                        s.edge_samples,
                        s.vertex_samples
                    );
                }
            }
        }
        None => {
            let labels = match &a.labels {
                Some(p) => {
                    let text = std::fs::read_to_string(p)
                        .map_err(|e| CliError::Input(format!("{}: {e}", p.display())))?;
                    parse_labels(&text)
                        .map_err(|e| CliError::Input(format!("{}: {e}", p.display())))?
                }
                None => ma.triangle_proxies().ok_or_else(|| {
                    CliError::Usage(format!(
                        "{} has no per-face `proxy` property: give a second mesh, or --labels FILE",
                        a.a.display()
                    ))
                })?,
            };
            let metrics: Vec<MetricKind> = match a.metric {
                Some(MetricArg::L21) => vec![MetricKind::L21],
                Some(MetricArg::L2) => vec![MetricKind::L2],
                None => vec![MetricKind::L21, MetricKind::L2],
            };
            let mut out = serde_json::Map::new();
            for m in metrics {
                let r =
                    distortion(&ma.mesh, &labels, m).map_err(|e| CliError::Input(e.to_string()))?;
                if !a.json && !quiet {
                    println!(
                        "{} distortion {:.6e} over {} regions (area {:.6})",
                        m,
                        r.error,
                        r.regions.len(),
                        r.area
                    );
                }
                out.insert(
                    m.name().to_string(),
                    json!({"error": r.error, "regions": r.regions.len(), "area": r.area}),
                );
            }
            if a.json {
                println!("{}", Value::Object(out));
            }
        }
    }
    Ok(())
}
