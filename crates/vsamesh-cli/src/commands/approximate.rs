//! `vsamesh approximate`: the core's pipeline (partition + meshing) with the command line's
//! options, progress and outputs.

use super::{load_reported, to_json, PartitionProgress, MESH_COMPONENTS};
use crate::args::ApproximateArgs;
use crate::input::{check_output_format, write_labels, Input};
use crate::options::{approx_error, meshing_options, partition_options};
use crate::report::Reporter;
use crate::CliError;
use std::time::Instant;
use vsamesh::mesh::io::{write_mesh, WriteOptions};
use vsamesh::meshing::MeshingError;
use vsamesh::pipeline::{ApproximateOptions, PipelineError};
use vsamesh::Partition;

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

/// Runs `approximate`, returning the report instead of printing it (`vsamesh batch` runs
/// each mesh through this).
pub fn approximate(
    a: &ApproximateArgs,
    quiet: bool,
    verbose: bool,
) -> Result<Approximated, CliError> {
    let t0 = Instant::now();
    let o = &a.partition;
    let meshing = meshing_options(a)?;
    check_output_format(&a.output)?;
    let reporter = Reporter::new(quiet, verbose, "loading");
    let input = load_reported(o, &reporter)?;
    let mut options = ApproximateOptions::default();
    options.partition = partition_options(o, &input)?;
    options.meshing = meshing;
    options.max_deviation = a.max_deviation;
    let mut progress = PartitionProgress::new(&reporter, MESH_COMPONENTS);
    let done = vsamesh::pipeline::approximate(&input, &options, &mut |s| progress.step(s))
        .map_err(|e| match e {
            PipelineError::Partition(e) => approx_error(e),
            PipelineError::Meshing(
                e @ (MeshingError::InvalidOption { .. } | MeshingError::ClosedRegion { .. }),
            ) => CliError::Usage(e.to_string()),
            PipelineError::Meshing(e) => CliError::Meshing(e.to_string()),
        })?;
    if let (Some(t), Some(d)) = (&done.target, a.max_deviation) {
        if !t.target_met && !quiet {
            eprintln!(
                "warning: --max-deviation {d} not met: the output is {:.4} of the diagonal \
                 from the input after {} attempts",
                t.hausdorff_relative, t.attempts
            );
        }
    }
    let (meshing, meshing_s) = (&done.meshing, done.meshing_s);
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
    write_labels(o.labels.as_deref(), &meshing.labels, &input)?;
    reporter.finish();
    let total_s = t0.elapsed().as_secs_f64();
    let p = &done.partition;
    let mut json = None;
    if o.json {
        let mut r = done.report(&input, &options);
        r.file = Some(o.mesh.display().to_string());
        if let Some(out) = &mut r.output {
            out.file = Some(a.output.display().to_string());
        }
        r.timings.write_s = Some(write_s);
        r.timings.total_s = total_s;
        json = Some(to_json(&r));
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
        partition: done.partition,
        input,
    })
}
