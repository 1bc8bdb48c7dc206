//! The subcommands: each parses files, calls the library, and reports.

use crate::args::{
    AssignArg, Cli, Command, InfoArgs, MetricArg, PartitionArgs, PartitionOpts, RepairArgs,
    SeedingArg,
};
use crate::report::{write_text_atomic, Reporter};
use crate::CliError;
use serde::Serialize;
use serde_json::{json, Value};
use std::path::Path;
use std::time::Instant;
use vsamesh::mesh::io::{writable_format, LoadedMesh};
use vsamesh::mesh::per_face::{self, PerFaceError};
use vsamesh::mesh::repair::RepairOptions;
use vsamesh::mesh::stats::MeshInfo;
use vsamesh::mesh::PolyMesh;
use vsamesh::pipeline::{LoadError, Step};
use vsamesh::report::{RepairSummary, Report};
use vsamesh::smoothing::SmoothingOptions;
use vsamesh::{
    ApproxError, Assignment, MetricKind, ModelOptions, Partition, PartitionOptions, Progress,
    Seeding,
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

/// A loaded and repaired input (the core's pipeline input).
pub use vsamesh::pipeline::Input;

/// A report as JSON: the core's serialisable reports are what `--json` prints (keys sorted, as
/// `serde_json` maps are).
pub fn to_json<T: Serialize>(report: &T) -> Value {
    // cannot fail: the reports hold no map with non-string keys
    serde_json::to_value(report).unwrap_or(Value::Null)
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
    vsamesh::pipeline::load(path, &repair_options(repair_args)).map_err(|e| match e {
        LoadError::Read(e) => {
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
        }
        e => CliError::Input(e.to_string()),
    })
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
        v["repair"] = to_json(&RepairSummary::from(input.repaired.report));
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
            components: o.components,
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

/// The progress of partitions on stderr: the bar follows the iterations (or, with a
/// distortion target, the proxies inserted towards the bound `k`), `-v` logs every step, and
/// the partition's notes (k raised, a target the bound kept out of reach) are printed.
pub struct PartitionProgress<'a> {
    reporter: &'a Reporter,
    has_target: bool,
    bound: Option<usize>,
    iterations: usize,
    /// What a raised k means, for the note: "one proxy per {components}".
    components: &'static str,
}

impl<'a> PartitionProgress<'a> {
    /// The progress of partitions through `reporter`; `components` names the parts one proxy
    /// each was needed for when k is raised.
    pub fn new(reporter: &'a Reporter, components: &'static str) -> Self {
        Self {
            reporter,
            has_target: false,
            bound: None,
            iterations: 0,
            components,
        }
    }

    /// Sets the bar's plan for a partition with options `o` (without entering a stage).
    pub fn expect(&mut self, o: &PartitionOptions) {
        (self.has_target, self.bound, self.iterations) = (o.has_target(), o.k, o.iterations);
    }

    /// Reports one step of the pipeline.
    pub fn step(&mut self, step: Step<'_>) {
        let reporter = self.reporter;
        match step {
            Step::Partitioning(o) => {
                reporter.stage("seeding");
                self.expect(o);
            }
            Step::Lloyd(Progress::Seeded { k, error }) => {
                match (self.has_target, self.bound) {
                    (true, Some(bound)) => reporter.steps("k", bound as u64),
                    (true, None) => reporter.stage(&format!("k = {k}")),
                    (false, _) => reporter.steps("iterating", self.iterations as u64),
                }
                reporter.advance(if self.has_target { k as u64 } else { 0 }, None);
                reporter.log(&format!("seeded {k} proxies, error {error:.6e}"));
            }
            Step::Lloyd(Progress::Iteration {
                iteration, error, ..
            }) => {
                reporter.advance(iteration as u64, None);
                reporter.log(&format!("iteration {iteration}: error {error:.6e}"));
            }
            Step::Lloyd(Progress::Inserted { k, error }) => {
                reporter.advance(k as u64, Some(format!("k = {k}, error {error:.3e}")));
                reporter.log(&format!("inserted proxy {k}: error {error:.6e}"));
            }
            Step::Partitioned(p) => {
                if let Some(from) = p.k_raised_from {
                    reporter.note(&format!(
                        "note: k raised from {from} to {} (one proxy per {})",
                        p.k(),
                        self.components
                    ));
                }
                if let Some(w) = p.target_warning() {
                    reporter.note(&format!("warning: {w}"));
                }
            }
            Step::Meshing => reporter.stage("meshing"),
        }
    }
}

/// What a raised k of a mesh means: one proxy per connected component.
pub const MESH_COMPONENTS: &str = "connected component";

/// Runs the partition, reporting through `reporter` ([`PartitionProgress`]); returns the
/// options it ran with too.
pub fn run_partition_with(
    o: &PartitionOpts,
    input: &Input,
    reporter: &Reporter,
) -> Result<(Partition, PartitionOptions), CliError> {
    let options = partition_options(o, input)?;
    let mut progress = PartitionProgress::new(reporter, MESH_COMPONENTS);
    progress.step(Step::Partitioning(&options));
    let (p, _) = vsamesh::partition_with_progress(&input.repaired.mesh, &options, &mut |e| {
        progress.step(Step::Lloyd(e))
    })
    .map_err(approx_error)?;
    progress.step(Step::Partitioned(&p));
    Ok((p, options))
}

/// Labels in input (loaded triangle) order, `-1` for faces dropped by repair.
pub fn input_labels(p: &Partition, input: &Input) -> Vec<i64> {
    let labels: Vec<i64> = p.labels.iter().map(|&l| i64::from(l)).collect();
    input.repaired.to_input_faces(&labels, -1)
}

/// Writes `labels` (one per line) to `path`, atomically.
pub fn write_label_lines(path: &Path, labels: &[i64]) -> Result<(), CliError> {
    let mut text = String::with_capacity(labels.len() * 4);
    for l in labels {
        text.push_str(&l.to_string());
        text.push('\n');
    }
    write_text_atomic(path, &text).map_err(|e| CliError::Output(format!("{}: {e}", path.display())))
}

/// Writes the labels file if asked: `labels` (per repaired face) in input face order.
pub fn write_labels(path: Option<&Path>, labels: &[u32], input: &Input) -> Result<(), CliError> {
    let Some(path) = path else { return Ok(()) };
    let labels: Vec<i64> = labels.iter().map(|&l| i64::from(l)).collect();
    write_label_lines(path, &input.repaired.to_input_faces(&labels, -1))
}

/// The partition report of the command line: the core's [`Report`] with the input file and
/// the load times.
pub fn partition_report(
    o: &PartitionOpts,
    options: &PartitionOptions,
    p: &Partition,
    input: &Input,
) -> Report {
    let mut r = Report::new(&input.counts(), options, p);
    r.file = Some(o.mesh.display().to_string());
    r.set_load_times(input.load_s, input.repair_s);
    r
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
    let (p, options) = run_partition_with(o, &input, &reporter)?;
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
    write_labels(o.labels.as_deref(), &p.labels, &input)?;
    reporter.finish();
    let total_s = t0.elapsed().as_secs_f64();
    if o.json {
        let mut r = partition_report(o, &options, &p, &input);
        r.timings.total_s = total_s;
        println!("{}", to_json(&r));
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
