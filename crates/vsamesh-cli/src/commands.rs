//! The subcommands: each parses files, calls the library, and reports.

use crate::args::{Cli, Command, InfoArgs, PartitionArgs, PartitionOpts, RepairArgs};
use crate::input::{check_output_format, load, load_keeping, write_labels, Input};
use crate::options::{approx_error, partition_options};
use crate::report::Reporter;
use crate::CliError;
use serde::Serialize;
use serde_json::Value;
use std::time::Instant;
use vsamesh::mesh::PolyMesh;
use vsamesh::pipeline::Step;
use vsamesh::report::{InfoReport, Report};
use vsamesh::{Partition, PartitionOptions, Progress};

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    let (quiet, verbose) = (cli.quiet, cli.verbose);
    match cli.command {
        Command::Info(a) => info(&a),
        Command::Partition(a) => partition_cmd(&a, quiet, verbose),
        Command::Approximate(a) => approximate::run(&a, quiet, verbose),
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

/// A report as JSON: the core's serialisable reports are what `--json` prints (keys sorted, as
/// `serde_json` maps are).
pub fn to_json<T: Serialize>(report: &T) -> Value {
    // cannot fail: the reports hold no map with non-string keys
    serde_json::to_value(report).unwrap_or(Value::Null)
}

fn info(a: &InfoArgs) -> Result<(), CliError> {
    let (loaded, input) = load_keeping(&a.mesh, &RepairArgs::default())?;
    let report = InfoReport::new(
        a.mesh.display().to_string(),
        &loaded,
        &input.repaired,
        input.load_s,
        input.repair_s,
    );
    if a.json {
        println!("{}", to_json(&report));
        return Ok(());
    }
    let i = &report.input.info;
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
            Step::Attempt(a) => reporter.log(&format!(
                "deviation attempt {}: {}, {} vertices, H {}{:.4} % ({})",
                a.attempt,
                match a.chord {
                    vsamesh::meshing::ChordCriterion::Deviation { threshold } => {
                        format!("threshold {:.4} %", 100.0 * threshold)
                    }
                    c => format!("{} chords", c.name()),
                },
                a.vertices,
                if a.below { "<= " } else { "" },
                100.0 * a.hausdorff_relative,
                match (a.within, a.valid) {
                    (true, _) => "within",
                    (false, true) => "over",
                    (false, false) => "invalid",
                },
            )),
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
    if crate::input::is_point_cloud(&a.partition.mesh) {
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
