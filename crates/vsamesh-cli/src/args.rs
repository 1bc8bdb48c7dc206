//! Command-line syntax. Every option's help states its default and range.

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::net::IpAddr;
use std::path::PathBuf;
use vsamesh::meshing::{
    ChordCriterion, Placement, DEFAULT_CHORD_THRESHOLD, DEFAULT_DEVIATION_THRESHOLD,
    DEFAULT_DISTANCE_THRESHOLD,
};
use vsamesh::Components;

/// Variational Shape Approximation: partition a triangle mesh into k planar proxies
/// (Cohen-Steiner, Alliez, Desbrun 2004) and build a concise polygonal mesh from them.
#[derive(Debug, Parser)]
#[command(name = "vsamesh", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    /// Print nothing on stderr except errors (no progress bar, no summary).
    #[arg(short, long, global = true)]
    pub quiet: bool,
    /// Log each stage on stderr (load and repair, seeding, every iteration or insertion,
    /// meshing), also when stderr is not a terminal.
    #[arg(short, long, global = true)]
    pub verbose: bool,
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

impl Cli {
    /// `--threads` of the subcommand, if it has one.
    pub fn threads(&self) -> Option<usize> {
        match &self.command {
            Command::Partition(a) => a.partition.threads,
            Command::Approximate(a) => a.partition.threads,
            Command::Eval(a) => a.threads,
            Command::View(a) => a.partition.threads,
            // one thread per mesh unless asked: the batch is parallel across meshes
            Command::Batch(a) => Some(a.approximate.partition.threads.unwrap_or(1)),
            Command::Info(_) | Command::Render(_) => None,
        }
    }
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Counts, bounding box, components, boundary loops, non-manifold elements, duplicates,
    /// degenerate faces, orientation — and what load-time repair would change.
    Info(InfoArgs),
    /// Partition the faces into k regions with planar proxies (Lloyd iterations).
    Partition(PartitionArgs),
    /// Partition, then build the approximating polygon (or triangle) mesh.
    Approximate(ApproximateArgs),
    /// Distances between two meshes (Hausdorff, mean, RMS), or the distortion of a labelled
    /// mesh.
    Eval(EvalArgs),
    /// Interactive session in the browser (paper §3.5): a local web server showing the
    /// partition, its proxies and the output mesh, with run / insert / delete / split /
    /// teleport / paint / mesh / export.
    View(ViewArgs),
    /// Draw a mesh to a PNG picture: partition colours (PLY `proxy` property, a labels file,
    /// or one colour per polygon), region boundaries, optional wireframe.
    Render(RenderArgs),
    /// Approximate many meshes (files, directories, manifests) into a folder, in parallel
    /// worker processes with time and memory limits, resumably, with a results table.
    Batch(BatchArgs),
}

/// `vsamesh info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// Input mesh (.obj, .off, .ply, .stl).
    pub mesh: PathBuf,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Load-time repair switches (all repairs are on by default).
#[derive(Debug, Args, Clone, Default)]
pub struct RepairArgs {
    /// Disable every load-time repair (the mesh must then be free of repeated-index faces).
    #[arg(long, help_heading = "Repair")]
    pub no_repair: bool,
    /// Do not weld exactly coincident vertices.
    #[arg(long, help_heading = "Repair")]
    pub no_weld: bool,
    /// Keep duplicate faces.
    #[arg(long, help_heading = "Repair")]
    pub keep_duplicates: bool,
    /// Do not make the orientation consistent per component.
    #[arg(long, help_heading = "Repair")]
    pub no_orient: bool,
    /// Do not cut non-manifold edges and vertices apart.
    #[arg(long, help_heading = "Repair")]
    pub keep_nonmanifold: bool,
}

/// Metric choice.
#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum MetricArg {
    /// L2,1: area-weighted squared normal deviation.
    L21,
    /// L2: integral of the squared distance to the proxy plane.
    L2,
}

/// Seeding choice.
#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum SeedingArg {
    /// Batches that double the count at the worst faces of the worst regions.
    Hierarchical,
    /// Random faces (area-weighted).
    Random,
    /// Farthest point: one region at a time at the face of maximum error.
    #[value(alias = "farthest")]
    Incremental,
}

/// How the Lloyd iterations reassign faces.
#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum AssignArg {
    /// The paper's: re-seed every region and flood the whole mesh again (exact).
    Flood,
    /// Boundary faces move to a better-fitting adjacent region (fast; never raises the error).
    Boundary,
    /// Floods while each lowers the error by 5 % or more, then boundary relaxation.
    Auto,
}

/// `--teleport-flood`: how a teleportation re-partitions the mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TeleportFloodArg {
    /// Re-seed every region and flood the whole mesh again (one full flood per step).
    Full,
    /// Merge by relabelling and split the receiving regions by a flood of their faces only.
    Local,
    /// Local after the levels of hierarchical seeding but the last, full elsewhere.
    Seeding,
}

/// `--components`: the core's [`Components`] names and parser, with the help of each value.
fn components_parser() -> impl TypedValueParser<Value = Components> {
    PossibleValuesParser::new([
        PossibleValue::new(Components::Auto.name())
            .help("Proximity adjacency when k is below the number of components"),
        PossibleValue::new(Components::Proximity.name())
            .help("Nearby faces of different components are neighbours; far ones are bridged"),
        PossibleValue::new(Components::Separate.name())
            .help("Regions never cross components (k >= #components)"),
    ])
    .try_map(|s| s.parse::<Components>())
}

/// Options shared by `partition` and `approximate`.
#[derive(Debug, Args, Clone)]
pub struct PartitionOpts {
    /// Input mesh (.obj, .off, .ply, .stl); for `partition`, also a point cloud (a .ply
    /// without faces, .xyz, .pts).
    pub mesh: PathBuf,
    /// Number of proxies. Default 50 (with --max-error or --max-relative-error: the upper
    /// bound of the search, default none). Range: #components ..= #faces.
    #[arg(
        allow_negative_numbers = true,
        short = 'k',
        long = "proxies",
        value_name = "K"
    )]
    pub k: Option<usize>,
    /// Distortion metric. Default l21.
    #[arg(long, value_enum, ignore_case = true, default_value_t = MetricArg::L21)]
    pub metric: MetricArg,
    /// Lloyd iterations after seeding (the maximum with --tolerance). Default 20, range >= 0.
    #[arg(allow_negative_numbers = true, long, default_value_t = vsamesh::DEFAULT_ITERATIONS)]
    pub iterations: usize,
    /// Stop once an iteration lowers the distortion by less than this fraction. Default: off
    /// (run all iterations). Range >= 0.
    #[arg(allow_negative_numbers = true, long, value_name = "T")]
    pub tolerance: Option<f64>,
    /// How each Lloyd iteration reassigns faces: `flood` (the paper's, exact, every
    /// iteration), `auto` (the paper's floods while each lowers the error by 5 % or more, then
    /// boundary relaxation; teleportations are not followed by a flood: lower distortion in
    /// less time, but more ragged regions, whose meshes have more vertices) or `boundary` (one
    /// flood after every change, then relax the region boundaries only: the error never rises,
    /// the partition differs). Default flood.
    #[arg(long, value_enum, ignore_case = true, default_value_t = AssignArg::Flood)]
    pub assign: AssignArg,
    /// Absolute distortion target: insert proxies until the distortion is at most E (the
    /// smallest k found by insertion; -k bounds the search, with a warning when the bound
    /// stops it). Default: off. Range >= 0.
    #[arg(allow_negative_numbers = true, long, value_name = "E")]
    pub max_error: Option<f64>,
    /// Relative distortion target: insert proxies until the distortion is at most R times
    /// the distortion with one proxy per connected component (scale-free). With --max-error
    /// too, the smaller target applies. Default: off. Range [0, 1].
    #[arg(allow_negative_numbers = true, long, value_name = "R")]
    pub max_relative_error: Option<f64>,
    /// Seeding method. Default hierarchical.
    #[arg(long, value_enum, ignore_case = true, default_value_t = SeedingArg::Hierarchical)]
    pub seeding: SeedingArg,
    /// Random seed. Default 0, range 0 ..= 2^64-1.
    #[arg(allow_negative_numbers = true, long, default_value_t = vsamesh::DEFAULT_SEED)]
    pub seed: u64,
    /// Attempt a region teleportation every N iterations; 0 = never. Default 5.
    #[arg(
        allow_negative_numbers = true,
        long,
        default_value_t = vsamesh::DEFAULT_TELEPORT_EVERY,
        value_name = "N"
    )]
    pub teleport_every: usize,
    /// Most proxies moved by one teleportation step (all in one flood). Default 1000, range
    /// >= 1; 1 is the paper's single teleportation.
    #[arg(
        allow_negative_numbers = true,
        long,
        default_value_t = vsamesh::DEFAULT_TELEPORT_MAX,
        value_name = "N"
    )]
    pub teleport_max: usize,
    /// How a teleportation re-partitions the mesh, in seeding and in the Lloyd iterations:
    /// `full` (every region re-seeded, the whole mesh flooded again) or `local` (merged pairs
    /// relabelled, receiving regions split by a flood of their own faces; fewer floods, the
    /// partition differs) or `seeding` (local between the levels of hierarchical seeding, full
    /// after its last level and in the iterations). Default full.
    #[arg(long, value_enum, ignore_case = true, default_value_t = TeleportFloodArg::Full)]
    pub teleport_flood: TeleportFloodArg,
    /// Per-face weights ("painting"): one number >= 0 per line, in input face order
    /// (triangles after polygon triangulation). Default: all 1.
    #[arg(long, value_name = "FILE")]
    pub weights: Option<PathBuf>,
    /// Smooth the normal field before partitioning (paper §3.5). Default: off.
    #[arg(long)]
    pub smooth_normals: bool,
    /// Smoothing: largest angle to the seed normal, degrees. Default 10, range (0, 180].
    #[arg(
        allow_negative_numbers = true,
        long,
        default_value_t = vsamesh::smoothing::DEFAULT_ANGLE_DEGREES,
        value_name = "DEG"
    )]
    pub smooth_angle: f64,
    /// Smoothing: most faces collected per neighbourhood. Default 20, range >= 1.
    #[arg(
        allow_negative_numbers = true,
        long,
        default_value_t = vsamesh::smoothing::DEFAULT_MAX_FACES,
        value_name = "N"
    )]
    pub smooth_faces: usize,
    /// If k is below the number of connected components, raise it (and report it) instead of
    /// failing. Default: off.
    #[arg(long)]
    pub raise_k: bool,
    /// Whether regions may span connected components: auto (proximity when k is below the
    /// number of components and --raise-k is not given), proximity (always link nearby
    /// components), separate (one proxy per component at least). Default auto.
    #[arg(
        long,
        ignore_case = true,
        value_parser = components_parser(),
        default_value = Components::default().name()
    )]
    pub components: Components,
    /// Write the partition labels, one integer per line in input face order (-1 for faces
    /// dropped by repair).
    #[arg(long, value_name = "FILE")]
    pub labels: Option<PathBuf>,
    /// Worker threads. Default: all cores (or RAYON_NUM_THREADS). Range >= 1.
    #[arg(allow_negative_numbers = true, long, value_name = "N")]
    pub threads: Option<usize>,
    /// Print one JSON object on stdout instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Load-time repair switches.
    #[command(flatten)]
    pub repair: RepairArgs,
}

/// `vsamesh partition`.
#[derive(Debug, Args)]
pub struct PartitionArgs {
    /// Partition options.
    #[command(flatten)]
    pub partition: PartitionOpts,
    /// Output mesh with the partition (.ply gets per-face `proxy` and colour; .obj/.off; .glb:
    /// glTF 2.0 binary with per-vertex `_PROXY` ids and colours). For a point cloud: .ply
    /// (points with normals, per-point `proxy` and colour) or .json (the report).
    #[arg(short, long, value_name = "OUT")]
    pub output: Option<PathBuf>,
    /// Point-cloud options (used when the input is a point cloud).
    #[command(flatten)]
    pub points: PointArgs,
}

/// Options of `vsamesh partition` on a point cloud: a PLY without faces, or .xyz / .pts text.
#[derive(Debug, Args, Clone)]
pub struct PointArgs {
    /// Nearest neighbours per point, for the normals, the density weights and the flood
    /// graph. Default 10, range 2 ..= #points - 1.
    #[arg(
        long,
        allow_negative_numbers = true,
        default_value_t = vsamesh::points::DEFAULT_NEIGHBORS,
        value_name = "N",
        help_heading = "Point clouds"
    )]
    pub neighbors: usize,
    /// Estimate the normals (PCA over the neighbours, oriented by propagation) even when the
    /// file has normals.
    #[arg(long, help_heading = "Point clouds")]
    pub estimate_normals: bool,
    /// Weigh every point 1 instead of the area it stands for (pi r^2 / N, r the distance to
    /// its N-th neighbour): the errors then count points, and denser parts weigh more.
    #[arg(long, help_heading = "Point clouds")]
    pub no_density_weights: bool,
}

/// `--chord-criterion`: the core's [`ChordCriterion`] names and parser (each with its default
/// threshold), with the help of each value.
fn chord_parser() -> impl TypedValueParser<Value = ChordCriterion> {
    let named = |c: ChordCriterion, help: &'static str| PossibleValue::new(c.name()).help(help);
    PossibleValuesParser::new([
        named(
            ChordCriterion::Balanced {
                threshold: DEFAULT_CHORD_THRESHOLD,
            },
            "The paper's test (T defaults to 0.2), and a split wherever d·sin(Ni,Nj) exceeds \
             the partition's own deviation (the farthest input vertex from its region's plane); \
             no interior refinement",
        ),
        named(
            ChordCriterion::Deviation {
                threshold: DEFAULT_DEVIATION_THRESHOLD,
            },
            "Refine arcs and region interiors until the output and the input are within \
             T·diagonal of each other, both ways (measured locally); T defaults to 0.01",
        ),
        named(
            ChordCriterion::Paper {
                threshold: DEFAULT_CHORD_THRESHOLD,
            },
            "The paper's d·sin(Ni,Nj)/|ab| (T defaults to 0.2); no interior refinement",
        ),
        named(
            ChordCriterion::Distance {
                threshold: DEFAULT_DISTANCE_THRESHOLD,
            },
            "Plain distance d of the arc to its chord relative to the bounding-box diagonal (T \
             defaults to 0.005); no interior refinement",
        ),
    ])
    .try_map(|s| s.parse::<ChordCriterion>())
}

/// The `--placement` values: the core's [`Placement`] names and [`std::str::FromStr`].
fn placement_parser() -> impl TypedValueParser<Value = Placement> {
    let named = |p: Placement, help: &'static str| PossibleValue::new(p.name()).help(help);
    PossibleValuesParser::new([
        named(Placement::Anchors, "At the anchors"),
        named(
            Placement::Quadric,
            "At the quadric minimum of the input faces around each vertex, bounded and checked",
        ),
    ])
    .try_map(|s| s.parse::<Placement>())
}

/// Sampling choice of `eval`.
#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum SamplingArg {
    /// Vertices, edges (by length) and faces (by area), as Metro.
    Metro,
    /// Faces (by area) and vertices.
    Faces,
}

/// `vsamesh approximate`.
#[derive(Debug, Args, Clone)]
pub struct ApproximateArgs {
    /// Partition options.
    #[command(flatten)]
    pub partition: PartitionOpts,
    /// Output mesh (.obj and .off keep polygons; .ply gets per-face proxy id and colour, and
    /// polygons of mixed sizes as triangles with a `polygon` property; .glb: glTF 2.0 binary,
    /// triangles with per-vertex `_PROXY` ids and colours).
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
    /// Chord subdivision threshold (see --chord-criterion). Default: the library's.
    #[arg(
        allow_negative_numbers = true,
        long,
        value_name = "T",
        help_heading = "Meshing"
    )]
    pub chord_threshold: Option<f64>,
    /// Deviation target, fraction of the bounding-box diagonal: refine the meshing (and,
    /// without -k, choose k among 25, 50, 100, 200, 400, all doubled on meshes of more than
    /// 204,800 faces until at most 8,192 faces per region) until the output's measured symmetric
    /// Hausdorff distance to the input is at most D; the figure is reported as
    /// output.hausdorff_relative. Default: off. Range > 0.
    #[arg(
        long,
        allow_negative_numbers = true,
        value_name = "D",
        help_heading = "Meshing"
    )]
    pub max_deviation: Option<f64>,
    /// Chord subdivision criterion. Default balanced.
    #[arg(
        long,
        ignore_case = true,
        value_parser = chord_parser(),
        default_value = ChordCriterion::default().name(),
        help_heading = "Meshing"
    )]
    pub chord_criterion: ChordCriterion,
    /// Output vertex placement: at the anchors (the paper's projections), or moved to the
    /// least-squares point of the input faces' planes each vertex stands for (a bounded,
    /// checked move). Default anchors.
    #[arg(
        long,
        ignore_case = true,
        value_parser = placement_parser(),
        default_value = Placement::default().name(),
        help_heading = "Meshing"
    )]
    pub placement: Placement,
    /// Output polygons (the default).
    #[arg(long, conflicts_with = "triangles", help_heading = "Meshing")]
    pub polygons: bool,
    /// Output triangles instead of polygons.
    #[arg(long, help_heading = "Meshing")]
    pub triangles: bool,
    /// Largest normal deviation when merging triangles into polygons, degrees. Default 20,
    /// range [0, 90).
    #[arg(
        long,
        allow_negative_numbers = true,
        default_value_t = 20.0,
        value_name = "DEG",
        help_heading = "Meshing"
    )]
    pub polygon_angle: f64,
}

/// `vsamesh eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The reference mesh A.
    pub a: PathBuf,
    /// The approximation B. Without B: the distortion of A's partition (labels from
    /// --labels, or A's PLY `proxy` face property).
    pub b: Option<PathBuf>,
    /// Area-uniform face samples per mesh, and as many edge samples with --sampling metro.
    /// Default 100000, range >= 1.
    #[arg(allow_negative_numbers = true, long, default_value_t = vsamesh::eval::DEFAULT_SAMPLES)]
    pub samples: usize,
    /// Sampling seed. Default 0.
    #[arg(allow_negative_numbers = true, long, default_value_t = 0)]
    pub seed: u64,
    /// Which points are samples: metro (every vertex, --samples points along the edges by
    /// length, --samples area-uniform points on the faces, as Metro and MeshLab) or faces (the
    /// face samples and the vertices). Default metro.
    #[arg(long, value_enum, default_value_t = SamplingArg::Metro)]
    pub sampling: SamplingArg,
    /// Do not use the vertices as samples (with --sampling faces: area-uniform samples only).
    #[arg(long)]
    pub no_vertices: bool,
    /// Also compute a certified upper bound on the Hausdorff distance (hausdorff_upper),
    /// refined to 1 % above the estimate where the work allows.
    #[arg(long)]
    pub upper_bound: bool,
    /// Labels file for the distortion of A (one integer per line, input face order).
    #[arg(long, value_name = "FILE")]
    pub labels: Option<PathBuf>,
    /// Metric for the distortion of A. Default: both.
    #[arg(long, value_enum, ignore_case = true)]
    pub metric: Option<MetricArg>,
    /// Worker threads. Default: all cores. Range >= 1.
    #[arg(allow_negative_numbers = true, long, value_name = "N")]
    pub threads: Option<usize>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// `vsamesh view`.
#[derive(Debug, Args)]
pub struct ViewArgs {
    /// Partition options (the session's starting partition; --iterations are run, streamed,
    /// once the page is up).
    #[command(flatten)]
    pub partition: PartitionOpts,
    /// TCP port. Default 0: any free port (the URL printed says which).
    #[arg(long, default_value_t = 0, help_heading = "Server")]
    pub port: u16,
    /// Do not open the system browser (just print the URL).
    #[arg(long, help_heading = "Server")]
    pub no_browser: bool,
    /// Address to listen on. Default 127.0.0.1 (this machine only).
    #[arg(
        long,
        default_value = "127.0.0.1",
        value_name = "ADDR",
        help_heading = "Server"
    )]
    pub bind: IpAddr,
}

/// Camera direction of `vsamesh render`.
#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum ViewDir {
    /// From the front-right-top corner (+x, +y, +z towards the viewer, y up).
    Iso,
    /// From the back-left-top corner (-x, +y, -z towards the viewer, y up).
    IsoBack,
    /// From +z, y up.
    Front,
    /// From -z, y up.
    Back,
    /// From -x, y up.
    Left,
    /// From +x, y up.
    Right,
    /// From +y, -z up.
    Top,
    /// From -y, +z up.
    Bottom,
}

/// `vsamesh render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Mesh to draw (.obj, .off, .ply, .stl): a partition PLY from `vsamesh partition -o`
    /// (coloured by its `proxy` property), an output mesh from `vsamesh approximate` (one
    /// colour per proxy or per polygon), or any mesh.
    pub mesh: PathBuf,
    /// Output picture (.png).
    #[arg(short, long, value_name = "PNG")]
    pub output: PathBuf,
    /// Camera direction. Default iso.
    #[arg(long, value_enum, default_value_t = ViewDir::Iso)]
    pub view: ViewDir,
    /// Picture size in pixels, WxH. Default 640x480, each side 16 ..= 8192.
    #[arg(long, default_value = "640x480", value_name = "WxH")]
    pub size: String,
    /// Colour by a labels file (one integer per line per triangle in input order, -1 = grey).
    #[arg(long, value_name = "FILE")]
    pub labels: Option<PathBuf>,
    /// Draw every edge (thin), not only region boundaries.
    #[arg(long)]
    pub wireframe: bool,
    /// Do not draw region boundaries.
    #[arg(long)]
    pub no_boundaries: bool,
}

/// Output mesh format of `batch`.
#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum FormatArg {
    /// Binary PLY with per-face proxy ids and colours.
    Ply,
    /// Wavefront OBJ, one group per proxy.
    Obj,
    /// OFF with per-face colours.
    Off,
}

/// `vsamesh batch`: the options of `approximate` (its mesh and `-o` become the inputs and the
/// output directory) and the batch's own.
#[derive(Debug, Args)]
#[command(
    mut_arg("mesh", |a| a
        .index(1)
        .value_name("INPUTS")
        .help("Input meshes, directories (searched recursively for .obj, .off, .ply, .stl) or \
               manifests (.txt/.lst: one path per line; .csv/.tsv: a `path` or `file` column)")),
    mut_arg("output", |a| a
        .value_name("OUT_DIR")
        .help("Output directory: one mesh per input (its path relative to the deepest folder \
               holding all inputs), journal.jsonl and results.csv")),
    mut_arg("labels", |a| a.hide(true)),
    mut_arg("weights", |a| a.hide(true)),
    mut_arg("json", |a| a.help("Print a JSON summary on stdout (counts per status, table path)")),
    mut_arg("threads", |a| a.help("Threads of each worker process. Default 1: the batch is \
                                   parallel across meshes (--jobs). Range >= 1")),
)]
pub struct BatchArgs {
    /// The approximation options.
    #[command(flatten)]
    pub approximate: ApproximateArgs,
    /// More inputs, as the first.
    #[arg(value_name = "INPUTS", index = 2)]
    pub more: Vec<PathBuf>,
    /// Meshes processed at once (one worker process each). Default: the number of cores.
    /// Range >= 1.
    #[arg(short, long, value_name = "N", help_heading = "Batch")]
    pub jobs: Option<usize>,
    /// Skip the meshes that OUT_DIR's journal already has a row for (same input path and
    /// options). Without it the journal starts afresh.
    #[arg(long, help_heading = "Batch")]
    pub resume: bool,
    /// Seconds a mesh may take (its worker process, start to exit); then it is killed and its
    /// row says `timeout`. Default: no limit. Range > 0.
    #[arg(long, value_name = "S", help_heading = "Batch")]
    pub timeout: Option<f64>,
    /// Address-space limit of each worker process, MiB (RLIMIT_AS); a mesh that needs more
    /// fails with `crashed`, "out of memory". Default: no limit. Range > 0.
    #[arg(long, value_name = "MIB", help_heading = "Batch")]
    pub max_memory: Option<f64>,
    /// How many more times a mesh runs when its worker process is killed from outside (an
    /// operator, the OOM killer). Default 1.
    #[arg(long, value_name = "N", default_value_t = 1, help_heading = "Batch")]
    pub retries: u32,
    /// Output mesh format. Default ply.
    #[arg(long, value_enum, default_value_t = FormatArg::Ply, help_heading = "Batch")]
    pub format: FormatArg,
    /// Also write `<name>.labels.txt`: one proxy id per input triangle (-1 for faces dropped
    /// by repair), as `approximate --labels` does.
    #[arg(long, help_heading = "Batch")]
    pub write_labels: bool,
    /// Also write `<name>.partition.ply`: the repaired input with a per-face `proxy` property.
    #[arg(long, help_heading = "Batch")]
    pub write_partition: bool,
    /// Also measure the symmetric Hausdorff distance between the repaired input and the
    /// output file (as `vsamesh eval`).
    #[arg(long, help_heading = "Batch")]
    pub hausdorff: bool,
    /// Samples per surface for --hausdorff. Default 100000, range >= 1.
    #[arg(
        long,
        value_name = "N",
        default_value_t = 100_000,
        help_heading = "Batch"
    )]
    pub hausdorff_samples: usize,
    /// Internal: process the one mesh of this task (JSON) and print its row — what the
    /// worker processes of a batch run.
    #[arg(long, hide = true, value_name = "TASK")]
    pub worker: Option<String>,
}
