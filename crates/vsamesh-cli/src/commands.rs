//! The subcommands: each parses files, calls the library, and reports.

use crate::args::{
    AssignArg, Cli, Command, ComponentsArg, InfoArgs, MetricArg, PartitionArgs, PartitionOpts,
    RepairArgs, SeedingArg,
};
use crate::report::{write_text_atomic, Reporter};
use crate::CliError;
use serde_json::{json, Value};
use std::path::Path;
use std::time::Instant;
use vsamesh::mesh::io::{read_mesh, writable_format, LoadedMesh};
use vsamesh::mesh::per_face::{self, PerFaceError};
use vsamesh::mesh::repair::{repair, RepairOptions, RepairReport, Repaired};
use vsamesh::mesh::stats::MeshInfo;
use vsamesh::mesh::PolyMesh;
use vsamesh::smoothing::SmoothingOptions;
use vsamesh::{
    ApproxError, Assignment, Components, MetricKind, ModelOptions, Partition, PartitionOptions,
    Progress, Seeding,
};

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    let (quiet, verbose) = (cli.quiet, cli.verbose);
    match cli.command {
        Command::Info(a) => info(&a),
        Command::Partition(a) => partition_cmd(&a, quiet, verbose),
        Command::Approximate(a) => crate::commands::approximate::run(&a, quiet, verbose),
        Command::Eval(a) => eval::run(&a, quiet),
        Command::View(a) => crate::view::run(&a, quiet, verbose),
        Command::Render(a) => crate::render::run(&a, quiet),
        Command::Batch(a) => batch::run(&a, quiet),
    }
}

mod approximate;
mod batch;
mod eval;
mod points;

/// A loaded and repaired input. The mesh as read is not kept: only the repaired one is
/// needed downstream, and holding both would add a full mesh to the pipeline's peak memory.
pub struct Input {
    /// Number of triangles as read (before repair).
    pub input_faces: usize,
    /// Number of vertices in the file (STL: three per triangle).
    pub input_vertices: usize,
    /// The repaired mesh and its correspondence to the loaded one.
    pub repaired: Repaired,
    /// Seconds spent reading.
    pub load_s: f64,
    /// Seconds spent repairing.
    pub repair_s: f64,
}

fn repair_options(a: &RepairArgs) -> RepairOptions {
    if a.no_repair {
        return RepairOptions::none();
    }
    RepairOptions {
        weld_vertices: !a.no_weld,
        drop_duplicate_faces: !a.keep_duplicates,
        orient: !a.no_orient,
        cut_nonmanifold: !a.keep_nonmanifold,
        ..RepairOptions::default()
    }
}

/// Checks that `path` names a format the writers support (and is not a directory), before
/// any work is done.
pub fn check_output_format(path: &Path) -> Result<(), CliError> {
    writable_format(path)
        .map(|_| ())
        .map_err(|e| CliError::Usage(e.to_string()))
}

/// Reads and repairs `path`; the mesh as read is dropped once repaired.
pub fn load(path: &Path, repair_args: &RepairArgs) -> Result<Input, CliError> {
    Ok(load_keeping(path, repair_args)?.1)
}

/// [`load`], also returning the mesh as read.
fn load_keeping(path: &Path, repair_args: &RepairArgs) -> Result<(LoadedMesh, Input), CliError> {
    let t = Instant::now();
    let loaded = read_mesh(path).map_err(|e| {
        // a file that reads as points but holds no face (or is .xyz/.pts text): say why a
        // mesh command cannot use it; other errors (truncated, malformed) are reported as is
        let no_faces = matches!(
            &e,
            vsamesh::mesh::io::IoError::Empty { vertices: 1.., .. }
                | vsamesh::mesh::io::IoError::UnknownFormat { .. }
        );
        if no_faces && points::is_point_cloud(path) {
            CliError::Input(format!(
                "{}: a point cloud (no faces): only `vsamesh partition` reads point clouds",
                path.display()
            ))
        } else {
            CliError::Input(e.to_string())
        }
    })?;
    let load_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let repaired = repair(&loaded.mesh, &repair_options(repair_args))
        .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))?;
    let repair_s = t.elapsed().as_secs_f64();
    let input = Input {
        input_faces: loaded.mesh.num_faces(),
        input_vertices: loaded.file_vertices,
        repaired,
        load_s,
        repair_s,
    };
    Ok((loaded, input))
}

fn info_json(i: &MeshInfo) -> Value {
    json!({
        "vertices": i.vertices,
        "faces": i.faces,
        "referenced_vertices": i.referenced_vertices,
        "unreferenced_vertices": i.unreferenced_vertices,
        "bbox_min": i.bbox_min,
        "bbox_max": i.bbox_max,
        "diagonal": i.diagonal,
        "area": i.area,
        "edges": i.edges,
        "components": i.components,
        "boundary_edges": i.boundary_edges,
        "boundary_loops": i.boundary_loops,
        "nonmanifold_edges": i.nonmanifold_edges,
        "nonmanifold_vertices": i.nonmanifold_vertices,
        "duplicate_vertices": i.duplicate_vertices,
        "duplicate_faces": i.duplicate_faces,
        "degenerate_faces": i.degenerate_faces,
        "zero_area_faces": i.zero_area_faces,
        "inconsistent_edges": i.inconsistent_edges,
        "consistently_oriented": i.consistently_oriented,
        "non_orientable_components": i.non_orientable_components,
        "closed": i.closed,
        "manifold": i.is_manifold(),
        "euler": i.euler,
        "genus": i.genus,
    })
}

fn repair_json(r: &RepairReport) -> Value {
    json!({
        "welded_vertices": r.welded_vertices,
        "degenerate_faces": r.degenerate_faces,
        "duplicate_faces": r.duplicate_faces,
        "flipped_faces": r.flipped_faces,
        "non_orientable_components": r.non_orientable_components,
        "nonmanifold_edges_cut": r.nonmanifold_edges_cut,
        "nonmanifold_vertices_split": r.nonmanifold_vertices_split,
        "vertices_added": r.vertices_added,
        "unreferenced_vertices": r.unreferenced_vertices,
        "faces_dropped": r.faces_dropped(),
    })
}

fn info(a: &InfoArgs) -> Result<(), CliError> {
    let (loaded, input) = load_keeping(&a.mesh, &RepairArgs::default())?;
    let info = MeshInfo::compute(&loaded.mesh);
    let after = MeshInfo::compute(&input.repaired.mesh);
    if a.json {
        let mut v = info_json(&info);
        v["file"] = json!(a.mesh.display().to_string());
        v["format"] = json!(format!("{:?}", loaded.format).to_lowercase());
        v["file_faces"] = json!(loaded.file_faces);
        v["file_vertices"] = json!(loaded.file_vertices);
        v["stl_welded_vertices"] = json!(loaded.welded_vertices);
        v["repair"] = repair_json(&input.repaired.report);
        v["after_repair"] = info_json(&after);
        v["timings"] = json!({"load_s": input.load_s, "repair_s": input.repair_s});
        println!("{v}");
        return Ok(());
    }
    let i = &info;
    println!("file            {}", a.mesh.display());
    println!(
        "format          {:?} ({} faces in file)",
        loaded.format, loaded.file_faces
    );
    println!(
        "vertices        {} ({} unreferenced)",
        i.vertices, i.unreferenced_vertices
    );
    println!("faces           {} (triangles)", i.faces);
    println!(
        "bbox            {:?} .. {:?} (diagonal {:.6})",
        i.bbox_min, i.bbox_max, i.diagonal
    );
    println!("area            {:.6}", i.area);
    println!("components      {}", i.components);
    println!(
        "boundary        {} edges in {} loops{}",
        i.boundary_edges,
        i.boundary_loops,
        if i.closed { " (closed)" } else { "" }
    );
    println!(
        "non-manifold    {} edges, {} vertices",
        i.nonmanifold_edges, i.nonmanifold_vertices
    );
    println!(
        "duplicates      {} vertex positions, {} faces",
        i.duplicate_vertices, i.duplicate_faces
    );
    println!(
        "degenerate      {} repeated-index faces, {} zero-area faces",
        i.degenerate_faces, i.zero_area_faces
    );
    println!(
        "orientation     {} ({} inconsistent edges, {} non-orientable components)",
        if i.consistently_oriented {
            "consistent"
        } else {
            "inconsistent"
        },
        i.inconsistent_edges,
        i.non_orientable_components
    );
    match i.genus {
        Some(g) => println!("euler           {} (genus {g})", i.euler),
        None => println!("euler           {}", i.euler),
    }
    println!("repair on load  {}", input.repaired.report);
    Ok(())
}

fn metric(m: MetricArg) -> MetricKind {
    match m {
        MetricArg::L21 => MetricKind::L21,
        MetricArg::L2 => MetricKind::L2,
    }
}

fn seeding(s: SeedingArg) -> Seeding {
    match s {
        SeedingArg::Hierarchical => Seeding::Hierarchical,
        SeedingArg::Random => Seeding::Random,
        SeedingArg::Incremental => Seeding::Incremental,
    }
}

fn components(a: ComponentsArg) -> Components {
    match a {
        ComponentsArg::Auto => Components::Auto,
        ComponentsArg::Proximity => Components::Proximity,
        ComponentsArg::Separate => Components::Separate,
    }
}

fn assignment(a: AssignArg) -> Assignment {
    match a {
        AssignArg::Flood => Assignment::Flood,
        AssignArg::Boundary => Assignment::Boundary,
    }
}

/// Reads a weights file ([`vsamesh::mesh::per_face`]: one finite number ≥ 0 per input
/// triangle, in input order); returned per repaired face.
fn read_weights(path: &Path, input: &Input) -> Result<Vec<f64>, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))?;
    let bad = |e: PerFaceError| {
        let file = path.display();
        CliError::Input(match e {
            PerFaceError::Count { expected, got } => {
                format!(
                    "{file}: {got} weights for {expected} faces (one per triangle, in input order)"
                )
            }
            // the line number joins the path, as compilers print it
            e => {
                let what = e.to_string();
                match what.strip_prefix("line ").and_then(|w| w.split_once(": ")) {
                    Some((line, what)) => format!("{file}:{line}: {what}"),
                    None => format!("{file}: {what}"),
                }
            }
        })
    };
    let w = per_face::parse_weights(&text).map_err(bad)?;
    per_face::to_repaired_faces(&w, input.input_faces, &input.repaired.face_map).map_err(bad)
}

/// Checks the partition options that do not depend on the mesh.
pub fn check_partition_options(o: &PartitionOpts) -> Result<(), CliError> {
    library_options(o, None).map(|_| ())
}

/// Builds the library options from the command line.
pub fn partition_options(o: &PartitionOpts, input: &Input) -> Result<PartitionOptions, CliError> {
    check_partition_options(o)?;
    let weights = match &o.weights {
        Some(p) => Some(read_weights(p, input)?),
        None => None,
    };
    library_options(o, weights)
}

/// The library options of the command line with `weights`, checked by the library's own
/// [`PartitionOptions::validate`] (its errors name the flags).
fn library_options(
    o: &PartitionOpts,
    weights: Option<Vec<f64>>,
) -> Result<PartitionOptions, CliError> {
    let options = PartitionOptions {
        model: ModelOptions {
            metric: metric(o.metric),
            weights,
            smoothing: o.smooth_normals.then_some(SmoothingOptions {
                angle_degrees: o.smooth_angle,
                max_faces: o.smooth_faces,
            }),
            components: components(o.components),
        },
        k: o.k,
        max_error: o.max_error,
        max_relative_error: o.max_relative_error,
        seeding: seeding(o.seeding),
        seed: o.seed,
        iterations: o.iterations,
        assignment: assignment(o.assign),
        tolerance: o.tolerance,
        teleport_every: o.teleport_every,
        teleport_max: o.teleport_max,
        raise_k: o.raise_k,
        ..PartitionOptions::default()
    };
    options.validate().map_err(approx_error)?;
    Ok(options)
}

fn approx_error(e: ApproxError) -> CliError {
    match e {
        ApproxError::Mesh(_) => CliError::Input(format!("{e} (enable load-time repair)")),
        ApproxError::WeightsLength { .. }
        | ApproxError::InvalidWeight { .. }
        | ApproxError::UnrepresentableScale { .. } => CliError::Input(e.to_string()),
        // the library names its options; the command line names them as flags
        ApproxError::InvalidOption {
            name,
            value,
            expected,
        } => CliError::Usage(format!(
            "--{} {value} is invalid: expected {expected}",
            name.replace('_', "-")
        )),
        _ => CliError::Usage(e.to_string()),
    }
}

/// Runs the partition, reporting through `reporter`: the bar follows the iterations (or, with a
/// distortion target, the proxies inserted towards the bound `k`), `-v` logs every step, and a
/// target the bound kept out of reach is a warning.
pub fn run_partition_with(
    o: &PartitionOpts,
    input: &Input,
    reporter: &Reporter,
) -> Result<(Partition, vsamesh::Approximator), CliError> {
    let options = partition_options(o, input)?;
    reporter.stage("seeding");
    let has_target = options.has_target();
    let result =
        vsamesh::partition_with_progress(&input.repaired.mesh, &options, &mut |p| match p {
            Progress::Seeded { k, error } => {
                match (has_target, options.k) {
                    (true, Some(bound)) => reporter.steps("k", bound as u64),
                    (true, None) => reporter.stage(&format!("k = {k}")),
                    (false, _) => reporter.steps("iterating", options.iterations as u64),
                }
                reporter.advance(if has_target { k as u64 } else { 0 }, None);
                reporter.log(&format!("seeded {k} proxies, error {error:.6e}"));
            }
            Progress::Iteration {
                iteration, error, ..
            } => {
                reporter.advance(iteration as u64, None);
                reporter.log(&format!("iteration {iteration}: error {error:.6e}"));
            }
            Progress::Inserted { k, error } => {
                reporter.advance(k as u64, Some(format!("k = {k}, error {error:.3e}")));
                reporter.log(&format!("inserted proxy {k}: error {error:.6e}"));
            }
        });
    let (p, ap) = result.map_err(approx_error)?;
    if let Some(from) = p.k_raised_from {
        reporter.note(&format!(
            "note: k raised from {from} to {} (one proxy per connected component)",
            p.k()
        ));
    }
    if let Some(w) = p.target_warning() {
        reporter.note(&format!("warning: {w}"));
    }
    Ok((p, ap))
}

/// Labels in input (loaded triangle) order, `-1` for faces dropped by repair.
pub fn input_labels(p: &Partition, input: &Input) -> Vec<i64> {
    let labels: Vec<i64> = p.labels.iter().map(|&l| i64::from(l)).collect();
    input.repaired.to_input_faces(&labels, -1)
}

/// Writes the labels file if asked.
pub fn write_labels(path: Option<&Path>, p: &Partition, input: &Input) -> Result<(), CliError> {
    let Some(path) = path else { return Ok(()) };
    let mut text = String::with_capacity(p.labels.len() * 4);
    for l in input_labels(p, input) {
        text.push_str(&l.to_string());
        text.push('\n');
    }
    write_text_atomic(path, &text).map_err(|e| CliError::Output(format!("{}: {e}", path.display())))
}

/// The partition part of the JSON report.
pub fn partition_json(o: &PartitionOpts, p: &Partition, input: &Input) -> Value {
    json!({
        "file": o.mesh.display().to_string(),
        "faces": input.repaired.mesh.num_faces(),
        "input_faces": input.input_faces,
        "input_vertices": input.input_vertices,
        "proxies": p.k(),
        "metric": p.metric.name(),
        "seeding": seeding(o.seeding).name(),
        "assign": assignment(o.assign).name(),
        "seed": o.seed,
        "error": p.error,
        "seeding_error": p.seeding_error,
        "history": p.history,
        "iterations": p.history.len(),
        "k_raised_from": p.k_raised_from,
        "components": components(o.components).name(),
        "proximity_links": p.proximity_links,
        "max_error": o.max_error,
        "max_relative_error": o.max_relative_error,
        "target_error": p.target_error,
        "target_met": p.target_met,
        "repair": repair_json(&input.repaired.report),
        "regions": p.proxies.iter().map(|q| json!({
            "center": q.center, "normal": q.normal, "area": q.area, "error": q.error,
            // `face_count` is the name shared with Python; `faces` is kept one release
            "faces": q.faces, "face_count": q.faces,
        })).collect::<Vec<_>>(),
    })
}

/// Loads and repairs the input of a partitioning command, reporting both stages.
pub fn load_reported(o: &PartitionOpts, reporter: &Reporter) -> Result<Input, CliError> {
    reporter.stage("loading");
    let input = load(&o.mesh, &o.repair)?;
    reporter.log(&format!(
        "loaded {} triangles in {:.3} s; repair ({:.3} s): {}",
        input.input_faces, input.load_s, input.repair_s, input.repaired.report
    ));
    Ok(input)
}

fn partition_cmd(a: &PartitionArgs, quiet: bool, verbose: bool) -> Result<(), CliError> {
    if points::is_point_cloud(&a.partition.mesh) {
        return points::partition_cloud(a, quiet, verbose);
    }
    let t0 = Instant::now();
    let o = &a.partition;
    if let Some(out) = &a.output {
        check_output_format(out)?;
    }
    let reporter = Reporter::new(quiet, verbose, "loading");
    let input = load_reported(o, &reporter)?;
    let (p, _) = run_partition_with(o, &input, &reporter)?;
    reporter.stage("writing");
    if let Some(out) = &a.output {
        let m = &input.repaired.mesh;
        let poly = PolyMesh::from_triangles(
            m.positions().to_vec(),
            m.triangles(),
            Some(p.labels.clone()),
        );
        vsamesh::mesh::io::write_mesh(out, &poly, &vsamesh::mesh::io::WriteOptions::default())
            .map(|_| ())
            .map_err(|e| CliError::Output(e.to_string()))?;
    }
    write_labels(o.labels.as_deref(), &p, &input)?;
    reporter.finish();
    let total_s = t0.elapsed().as_secs_f64();
    if o.json {
        let mut v = partition_json(o, &p, &input);
        v["timings"] = json!({
            "load_s": input.load_s,
            "repair_s": input.repair_s,
            "setup_s": p.setup_s,
            "seeding_s": p.seeding_s,
            "iterations_s": p.iterations_s,
            "total_s": total_s,
        });
        println!("{v}");
    } else if !quiet {
        eprintln!(
            "{} faces, k = {}, {} error {:.6e} (seeding {:.6e}), {} iterations, {:.3} s",
            input.repaired.mesh.num_faces(),
            p.k(),
            p.metric,
            p.error,
            p.seeding_error,
            p.history.len(),
            total_s
        );
    }
    Ok(())
}
