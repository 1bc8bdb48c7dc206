//! `vsamesh eval`: distances between two meshes, or the distortion of a labelled mesh.

use super::to_json;
use crate::args::{EvalArgs, MetricArg, SamplingArg};
use crate::CliError;
use serde_json::Value;
use vsamesh::eval::{distortion, hausdorff, parse_labels, DistanceOptions, SampleKind, Sampling};
use vsamesh::mesh::io::read_mesh;
use vsamesh::report::{DistanceSummary, DistortionSummary};
use vsamesh::MetricKind;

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
                let mut report = DistanceSummary::new(&r, &options);
                report.a = Some(a.a.display().to_string());
                report.b = Some(b.display().to_string());
                println!("{}", to_json(&report));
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
                    let [x, y, z] = s.max_at;
                    let on = match s.max_on {
                        SampleKind::Edge => "an edge",
                        SampleKind::Face => "a face",
                        SampleKind::Vertex => "a vertex",
                    };
                    println!(
                        "{name}     max {:.6e} (on {on}, at {x:.6e} {y:.6e} {z:.6e}), mean {:.6e}, \
                         rms {:.6e} ({} face, {} edge, {} vertex samples)",
                        s.max,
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
                out.insert(m.name().to_string(), to_json(&DistortionSummary::from(&r)));
            }
            if a.json {
                println!("{}", Value::Object(out));
            }
        }
    }
    Ok(())
}
