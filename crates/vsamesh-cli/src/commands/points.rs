//! `vsamesh partition` on a point cloud: a PLY without faces, or .xyz / .pts text.

use super::{to_json, PartitionProgress};
use crate::args::PartitionArgs;
use crate::input::write_label_lines;
use crate::options::{approx_error, check_partition_options, library_options};
use crate::report::{write_text_atomic, Reporter};
use crate::CliError;
use std::path::Path;
use std::time::Instant;
use vsamesh::pipeline::Step;
use vsamesh::points::io::{read_points, write_points_ply, LoadedPoints};
use vsamesh::points::{
    partition_points_with_cancel, NormalSource, PointError, PointOptions, PointPartition,
};
use vsamesh::report::PointReport;
use vsamesh::Cancel;

/// Exit 2 for options out of range, 3 for clouds that cannot be partitioned (named by `file`):
/// a neighbour count above what the cloud holds is the cloud's problem (too few points), one
/// below [`vsamesh::points::MIN_NEIGHBORS`] the option's.
fn point_error(e: PointError, file: &Path) -> CliError {
    match e {
        PointError::Approx(e) => approx_error(e),
        PointError::InvalidNeighbors { neighbors, min, .. } if neighbors < min => {
            CliError::Usage(format!("--{e}"))
        }
        PointError::KExceedsPoints { .. } | PointError::KBelowComponents { .. } => {
            CliError::Usage(e.to_string())
        }
        PointError::InvalidNeighbors { .. } => {
            CliError::Input(format!("{}: too few points: --{e}", file.display()))
        }
        _ => CliError::Input(format!("{}: {e}", file.display())),
    }
}

/// Reads per-point weights: the per-face file grammar ([`vsamesh::mesh::per_face`]), one
/// value per point of the file.
fn read_point_weights(path: &Path, points: usize) -> Result<Vec<f64>, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))?;
    let w = vsamesh::mesh::per_face::parse_weights(&text)
        .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))?;
    if w.len() != points {
        return Err(CliError::Input(format!(
            "{}: {} weights for {points} points (one per point, in file order)",
            path.display(),
            w.len()
        )));
    }
    Ok(w)
}

/// The point-cloud report (`--json`, `-o out.json`), its total time to be set.
fn report(
    a: &PartitionArgs,
    loaded: &LoadedPoints,
    options: &PointOptions,
    p: &PointPartition,
    load_s: f64,
) -> PointReport {
    let mut r = PointReport::new(loaded.cloud.len(), options, p);
    r.file = Some(a.partition.mesh.display().to_string());
    r.format = Some(loaded.format.name());
    r.timings.load_s = load_s;
    r
}

/// `vsamesh partition` on a point cloud.
pub fn partition_cloud(a: &PartitionArgs, quiet: bool, verbose: bool) -> Result<(), CliError> {
    let t0 = Instant::now();
    let o = &a.partition;
    check_partition_options(o)?;
    if o.smooth_normals {
        return Err(CliError::Usage(
            "--smooth-normals walks mesh edges: it does not apply to point clouds".into(),
        ));
    }
    let out_kind = match &a.output {
        None => None,
        Some(out) => {
            let ext = out
                .extension()
                .and_then(|e| e.to_str())
                .map(str::to_ascii_lowercase);
            match ext.as_deref() {
                _ if out.is_dir() => {
                    return Err(CliError::Usage(format!(
                        "{} is a directory: give a file name ending in .ply or .json",
                        out.display()
                    )))
                }
                Some("ply") => Some(false),
                Some("json") => Some(true),
                _ => {
                    return Err(CliError::Usage(format!(
                        "{}: a partitioned point cloud is written as .ply or .json",
                        out.display()
                    )))
                }
            }
        }
    };
    let reporter = Reporter::new(quiet, verbose, "loading");
    let loaded = read_points(&o.mesh).map_err(|e| CliError::Input(e.to_string()))?;
    let load_s = t0.elapsed().as_secs_f64();
    reporter.log(&format!(
        "loaded {} points ({}{}{}) in {load_s:.3} s",
        loaded.cloud.len(),
        loaded.format.name(),
        if loaded.cloud.normals().is_some() {
            ", normals"
        } else {
            ""
        },
        if loaded.cloud.colors().is_some() {
            ", colours"
        } else {
            ""
        },
    ));
    let weights = match &o.weights {
        Some(path) => Some(read_point_weights(path, loaded.cloud.len())?),
        None => None,
    };
    let mut options = PointOptions::default();
    options.neighbors = a.points.neighbors;
    options.normals = if a.points.estimate_normals {
        NormalSource::Estimate
    } else {
        NormalSource::Auto
    };
    options.density_weights = !a.points.no_density_weights;
    // the mesh's options (no smoothing: refused above), checked
    options.partition = library_options(o, weights)?;
    reporter.stage("neighbours and normals");
    let mut progress = PartitionProgress::new(&reporter, "separate part of the point cloud");
    progress.expect(&options.partition);
    let p = partition_points_with_cancel(&loaded.cloud, &options, &Cancel::default(), &mut |e| {
        progress.step(Step::Lloyd(e))
    })
    .map_err(|e| point_error(e, &o.mesh))?;
    if let Some(from) = p.k_raised_from {
        reporter.note(&format!(
            "note: k raised from {from} to {} (one proxy per separate part of the point cloud)",
            p.k()
        ));
    }
    if let (Some(false), Some(target)) = (p.target_met, p.target_error) {
        reporter.note(&format!(
            "warning: the distortion target {target:.6e} was not met: the search stopped at k = \
             {} with error {:.6e}; raise the bound k (or leave it unset)",
            p.k(),
            p.error
        ));
    }
    reporter.stage("writing");
    let total = || t0.elapsed().as_secs_f64();
    let json = || {
        let mut r = report(a, &loaded, &options, &p, load_s);
        r.timings.total_s = total();
        to_json(&r)
    };
    if let (Some(out), Some(is_json)) = (&a.output, out_kind) {
        if is_json {
            let text = format!("{}\n", json());
            write_text_atomic(out, &text)
                .map_err(|e| CliError::Output(format!("{}: {e}", out.display())))?;
        } else {
            let labels: Vec<i64> = p.labels.iter().map(|&l| i64::from(l)).collect();
            write_points_ply(out, loaded.cloud.positions(), Some(&p.normals), &labels)
                .map_err(|e| CliError::Output(e.to_string()))?;
        }
    }
    if let Some(path) = &o.labels {
        let labels: Vec<i64> = p.labels.iter().map(|&l| i64::from(l)).collect();
        write_label_lines(path, &labels)?;
    }
    reporter.finish();
    if o.json {
        println!("{}", json());
    } else if !quiet {
        let worst = p.proxies.iter().map(|q| q.rms).fold(0.0, f64::max);
        eprintln!(
            "{} points ({} duplicates), k = {}, {} error {:.6e} (seeding {:.6e}), worst region \
             RMS {:.3e}, {} iterations, {:.3} s",
            loaded.cloud.len(),
            p.duplicates,
            p.k(),
            p.metric,
            p.error,
            p.seeding_error,
            worst,
            p.history.len(),
            total()
        );
    }
    Ok(())
}
