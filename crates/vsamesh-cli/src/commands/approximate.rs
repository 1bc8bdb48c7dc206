//! `vsamesh approximate`: partition + meshing.

use super::{
    check_output_format, load_reported, partition_json, run_partition_with, write_labels, Input,
};
use crate::args::{ApproximateArgs, ChordArg};
use crate::report::Reporter;
use crate::CliError;
use serde_json::json;
use std::time::Instant;
use vsamesh::mesh::io::{write_mesh, WriteOptions};
use vsamesh::meshing::{extract_mesh, ChordCriterion, MeshingError, MeshingOptions, OutputKind};
use vsamesh::Partition;

/// The values of k tried by `--max-deviation` without `-k`.
const TARGET_KS: [usize; 5] = [25, 50, 100, 200, 400];

/// Runs `approximate`.
pub fn run(a: &ApproximateArgs, quiet: bool, verbose: bool) -> Result<(), CliError> {
    if let Some(j) = approximate(a, quiet, verbose)?.json {
        println!("{j}");
    }
    Ok(())
}

/// What [`approximate`] did: the JSON report (with `--json`), the partition and the input.
pub struct Approximated {
    /// The `--json` report, or `None` without `--json` (the summary went to stderr).
    pub json: Option<serde_json::Value>,
    /// The partition.
    pub partition: Partition,
    /// The loaded and repaired input.
    pub input: Input,
}

/// The meshing options of the command line, checked.
pub fn meshing_options(a: &ApproximateArgs) -> Result<MeshingOptions, CliError> {
    let threshold = a.chord_threshold.unwrap_or(match a.chord_criterion {
        ChordArg::Deviation => vsamesh::meshing::DEFAULT_DEVIATION_THRESHOLD,
        ChordArg::Paper => vsamesh::meshing::DEFAULT_CHORD_THRESHOLD,
        ChordArg::Distance => vsamesh::meshing::DEFAULT_DISTANCE_THRESHOLD,
    });
    let options = MeshingOptions {
        chord: match a.chord_criterion {
            ChordArg::Deviation => ChordCriterion::Deviation { threshold },
            ChordArg::Paper => ChordCriterion::Paper { threshold },
            ChordArg::Distance => ChordCriterion::Distance { threshold },
        },
        output: if a.triangles {
            OutputKind::Triangles
        } else {
            OutputKind::Polygons
        },
        polygon_angle_degrees: a.polygon_angle,
        placement: match a.placement {
            crate::args::PlacementArg::Anchors => vsamesh::meshing::Placement::Anchors,
            crate::args::PlacementArg::Quadric => vsamesh::meshing::Placement::Quadric,
        },
        ..MeshingOptions::default()
    };
    // the library checks the ranges; the command line names its options as flags
    options.validate().map_err(|e| match e {
        MeshingError::InvalidOption {
            name,
            value,
            expected,
        } => CliError::Usage(format!(
            "--{} {value} is invalid: {expected}",
            name.replace(' ', "-")
        )),
        e => CliError::Usage(e.to_string()),
    })?;
    Ok(options)
}

/// Runs `approximate`, returning the report instead of printing it (`vsamesh batch` runs
/// each mesh through this).
pub fn approximate(
    a: &ApproximateArgs,
    quiet: bool,
    verbose: bool,
) -> Result<Approximated, CliError> {
    let t0 = Instant::now();
    let o = &a.partition;
    let options = meshing_options(a)?;
    check_output_format(&a.output)?;
    let reporter = Reporter::new(quiet, verbose, "loading");
    let input = load_reported(o, &reporter)?;
    let to_cli = |e: MeshingError| match e {
        MeshingError::InvalidOption { .. } => CliError::Usage(e.to_string()),
        MeshingError::ClosedRegion { .. } => CliError::Usage(e.to_string()),
        _ => CliError::Meshing(e.to_string()),
    };
    let (p, meshing, target, meshing_s) = match a.max_deviation {
        None => {
            let (p, _) = run_partition_with(o, &input, &reporter)?;
            reporter.stage("meshing");
            let t_mesh = Instant::now();
            let meshing = extract_mesh(&input.repaired.mesh, &p.labels, &p.proxies, &options)
                .map_err(to_cli)?;
            (p, meshing, None, t_mesh.elapsed().as_secs_f64())
        }
        Some(d) => {
            // with -k (or --max-error) the partition is given; without, k is chosen among
            // TARGET_KS as the one whose output within the target has the fewest vertices
            let ks: Vec<Option<usize>> = if o.k.is_some() || o.max_error.is_some() {
                vec![o.k]
            } else {
                TARGET_KS.iter().map(|&k| Some(k)).collect()
            };
            let mut best: Option<(Partition, vsamesh::meshing::TargetMeshing, f64)> = None;
            let mut last_err = None;
            for k in ks {
                let mut ok = o.clone();
                ok.k = k;
                let p = match run_partition_with(&ok, &input, &reporter) {
                    Ok((p, _)) => p,
                    Err(e @ CliError::Usage(_)) if o.k.is_none() => {
                        // a candidate k out of range for this mesh
                        last_err = Some(e);
                        continue;
                    }
                    Err(e) => return Err(e),
                };
                reporter.stage("meshing");
                let t_mesh = Instant::now();
                let t = vsamesh::meshing::extract_mesh_within(
                    &input.repaired.mesh,
                    &p.labels,
                    &p.proxies,
                    &options,
                    d,
                )
                .map_err(to_cli)?;
                let s = t_mesh.elapsed().as_secs_f64();
                let key = |t: &vsamesh::meshing::TargetMeshing| {
                    (!t.target_met, t.meshing.validation.vertices)
                };
                if best.as_ref().is_none_or(|b| key(&t) < key(&b.1)) {
                    best = Some((p, t, s));
                }
            }
            let Some((p, t, s)) = best else {
                return Err(last_err.unwrap_or_else(|| {
                    CliError::Usage("no k candidate fits this mesh".to_string())
                }));
            };
            if !t.target_met && !quiet {
                eprintln!(
                    "warning: --max-deviation {d} not met: the output is {:.4} of the diagonal \
                     from the input after {} attempts",
                    t.hausdorff_relative, t.attempts
                );
            }
            let meshing = t.meshing.clone();
            (p, meshing, Some(t), s)
        }
    };
    let v = &meshing.validation;
    if !v.ok {
        return Err(CliError::Meshing(format!(
            "the output failed validation ({}); nothing written",
            v.problems.join("; ")
        )));
    }
    reporter.log(&format!(
        "meshed in {meshing_s:.3} s: {} vertices, {} faces, valid",
        v.vertices, v.faces
    ));
    reporter.stage("writing");
    let t_write = Instant::now();
    write_mesh(&a.output, &meshing.mesh, &WriteOptions::default())
        .map_err(|e| CliError::Output(e.to_string()))?;
    let write_s = t_write.elapsed().as_secs_f64();
    // the labels written are those of the partition the output was built from (the meshing
    // changes it only where it cannot mesh a region as given: `relabelled_faces`)
    let built_from;
    let labelled = if meshing.relabelled_faces == 0 {
        &p
    } else {
        built_from = Partition {
            labels: meshing.labels.clone(),
            ..p.clone()
        };
        &built_from
    };
    write_labels(o.labels.as_deref(), labelled, &input)?;
    reporter.finish();
    let total_s = t0.elapsed().as_secs_f64();
    let mut json = None;
    if o.json {
        let mut j = partition_json(o, &p, &input);
        j["output"] = json!({
            "file": a.output.display().to_string(),
            "vertices": v.vertices,
            "faces": v.faces,
            "triangles": meshing.triangles.len(),
            "polygons": !a.triangles,
            "valid": v.ok,
            "closed": v.closed,
            "manifold": v.manifold,
            "oriented": v.oriented,
            "boundary_loops": v.boundary_loops,
            "components": v.components,
            "problems": v.problems,
            "anchors": meshing.anchors,
            "max_anchor_displacement": meshing.max_anchor_displacement,
            "max_anchor_displacement_relative": meshing.max_anchor_displacement_relative,
            "relabelled_faces": meshing.relabelled_faces,
            // the old name of refinement.rejected_regions, kept for one release
            "repaired_regions": meshing.refinement.rejected_regions(),
            "refinement": meshing
                .refinement
                .named()
                .into_iter()
                .map(|(k, n)| (k.to_string(), json!(n)))
                .collect::<serde_json::Map<_, _>>(),
        });
        if let (Some(t), Some(d)) = (&target, a.max_deviation) {
            j["output"]["max_deviation"] = json!(d);
            j["output"]["hausdorff_relative"] = json!(t.hausdorff_relative);
            j["output"]["target_met"] = json!(t.target_met);
            j["output"]["deviation_threshold"] = json!(t.threshold);
            j["output"]["deviation_attempts"] = json!(t.attempts);
        }
        j["timings"] = json!({
            "load_s": input.load_s,
            "repair_s": input.repair_s,
            "setup_s": p.setup_s,
            "seeding_s": p.seeding_s,
            "iterations_s": p.iterations_s,
            "meshing_s": meshing_s,
            "meshing": {
                "anchors_s": meshing.timings.anchors_s,
                "triangulation_s": meshing.timings.triangulation_s,
                "polygons_s": meshing.timings.polygons_s,
                "validation_s": meshing.timings.validation_s,
            },
            "write_s": write_s,
            "total_s": total_s,
        });
        json = Some(j);
    } else if !quiet {
        eprintln!(
            "{} faces -> {} vertices, {} {} (valid: {}{}), k = {}, {} error {:.6e}",
            input.repaired.mesh.num_faces(),
            v.vertices,
            v.faces,
            if a.triangles { "triangles" } else { "polygons" },
            if v.closed { "closed, " } else { "" },
            if v.manifold && v.oriented {
                "manifold, oriented"
            } else {
                "open"
            },
            p.k(),
            p.metric,
            p.error
        );
        eprintln!(
            "time: load {:.3} s, repair {:.3} s, seeding {:.3} s, iterations {:.3} s, meshing {:.3} s, total {:.3} s",
            input.load_s, input.repair_s, p.seeding_s, p.iterations_s, meshing_s, total_s
        );
    }
    Ok(Approximated {
        json,
        partition: p,
        input,
    })
}
