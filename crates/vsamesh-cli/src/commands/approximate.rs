//! `vsamesh approximate`: partition + meshing.

use super::{check_output_format, load_reported, partition_json, run_partition_with, write_labels};
use crate::args::{ApproximateArgs, ChordArg};
use crate::report::Reporter;
use crate::CliError;
use serde_json::json;
use std::time::Instant;
use vsamesh::mesh::io::{write_mesh, WriteOptions};
use vsamesh::meshing::{extract_mesh, ChordCriterion, MeshingError, MeshingOptions, OutputKind};

/// Runs `approximate`.
pub fn run(a: &ApproximateArgs, quiet: bool, verbose: bool) -> Result<(), CliError> {
    let t0 = Instant::now();
    let o = &a.partition;
    if !(0.0..90.0).contains(&a.polygon_angle) {
        return Err(CliError::Usage(format!(
            "--polygon-angle {} is out of range [0, 90)",
            a.polygon_angle
        )));
    }
    let threshold = a.chord_threshold.unwrap_or(match a.chord_criterion {
        ChordArg::Paper => vsamesh::meshing::DEFAULT_CHORD_THRESHOLD,
        ChordArg::Distance => 0.005,
    });
    if !(threshold.is_finite() && threshold >= 0.0) {
        return Err(CliError::Usage(format!(
            "--chord-threshold {threshold} is invalid: expected a finite number >= 0"
        )));
    }
    let options = MeshingOptions {
        chord: match a.chord_criterion {
            ChordArg::Paper => ChordCriterion::Paper { threshold },
            ChordArg::Distance => ChordCriterion::Distance { threshold },
        },
        output: if a.triangles {
            OutputKind::Triangles
        } else {
            OutputKind::Polygons
        },
        polygon_angle_degrees: a.polygon_angle,
        ..MeshingOptions::default()
    };
    check_output_format(&a.output)?;
    let reporter = Reporter::new(quiet, verbose, "loading");
    let input = load_reported(o, &reporter)?;
    let (p, _) = run_partition_with(o, &input, &reporter)?;
    reporter.stage("meshing");
    let t_mesh = Instant::now();
    let meshing = extract_mesh(&input.repaired.mesh, &p.labels, &p.proxies, &options).map_err(
        |e| match e {
            MeshingError::InvalidOption { .. } => CliError::Usage(e.to_string()),
            MeshingError::ClosedRegion { .. } => CliError::Usage(e.to_string()),
            _ => CliError::Meshing(e.to_string()),
        },
    )?;
    let meshing_s = t_mesh.elapsed().as_secs_f64();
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
    write_mesh(&a.output, &meshing.mesh, &WriteOptions::default())
        .map_err(|e| CliError::Output(e.to_string()))?;
    write_labels(o.labels.as_deref(), &p, &input)?;
    reporter.finish();
    let total_s = t0.elapsed().as_secs_f64();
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
            "repaired_regions": meshing.repairs.rejected_regions(),
        });
        j["timings"] = json!({
            "load_s": input.load_s,
            "repair_s": input.repair_s,
            "seeding_s": p.seeding_s,
            "iterations_s": p.iterations_s,
            "meshing_s": meshing_s,
            "meshing": {
                "anchors_s": meshing.timings.anchors_s,
                "triangulation_s": meshing.timings.triangulation_s,
                "polygons_s": meshing.timings.polygons_s,
                "validation_s": meshing.timings.validation_s,
            },
            "total_s": total_s,
        });
        println!("{j}");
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
    Ok(())
}
