//! Command-line syntax. Every option's help states its default and range.

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// Variational Shape Approximation: partition a triangle mesh into k planar proxies
/// (Cohen-Steiner, Alliez, Desbrun 2004) and build a concise polygonal mesh from them.
#[derive(Debug, Parser)]
#[command(name = "vsamesh", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    /// Print nothing on stderr except errors (no progress bar, no summary).
    #[arg(short, long, global = true)]
    pub quiet: bool,
    /// More detail on stderr (repair report, per-iteration errors).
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
            Command::Info(_) => None,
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
    Incremental,
}

/// How the Lloyd iterations reassign faces.
#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum AssignArg {
    /// The paper's: re-seed every region and flood the whole mesh again (exact).
    Flood,
    /// Boundary faces move to a better-fitting adjacent region (fast; never raises the error).
    Boundary,
}

/// Options shared by `partition` and `approximate`.
#[derive(Debug, Args, Clone)]
pub struct PartitionOpts {
    /// Input mesh (.obj, .off, .ply, .stl).
    pub mesh: PathBuf,
    /// Number of proxies. Default 50 (with --max-error: the upper bound of the search).
    /// Range: #components ..= #faces.
    #[arg(
        allow_negative_numbers = true,
        short = 'k',
        long = "proxies",
        value_name = "K"
    )]
    pub k: Option<usize>,
    /// Distortion metric. Default l21.
    #[arg(long, value_enum, default_value_t = MetricArg::L21)]
    pub metric: MetricArg,
    /// Lloyd iterations after seeding (the maximum with --tolerance). Default 20, range >= 0.
    #[arg(allow_negative_numbers = true, long, default_value_t = 20)]
    pub iterations: usize,
    /// Stop once an iteration lowers the distortion by less than this fraction. Default: off
    /// (run all iterations). Range >= 0.
    #[arg(allow_negative_numbers = true, long, value_name = "T")]
    pub tolerance: Option<f64>,
    /// How each Lloyd iteration reassigns faces: `flood` (the paper's, exact) or `boundary`
    /// (relax the region boundaries only: much faster, the error never rises, the partition
    /// differs). Default flood.
    #[arg(long, value_enum, default_value_t = AssignArg::Flood)]
    pub assign: AssignArg,
    /// Absolute distortion tolerance: insert proxies until the distortion is at most E (the
    /// smallest k found by insertion). Default: off. Range >= 0.
    #[arg(allow_negative_numbers = true, long, value_name = "E")]
    pub max_error: Option<f64>,
    /// Seeding method. Default hierarchical.
    #[arg(long, value_enum, default_value_t = SeedingArg::Hierarchical)]
    pub seeding: SeedingArg,
    /// Random seed. Default 0, range 0 ..= 2^64-1.
    #[arg(allow_negative_numbers = true, long, default_value_t = 0)]
    pub seed: u64,
    /// Attempt a region teleportation every N iterations; 0 = never. Default 5.
    #[arg(
        allow_negative_numbers = true,
        long,
        default_value_t = 5,
        value_name = "N"
    )]
    pub teleport_every: usize,
    /// Most proxies moved by one teleportation step (all in one flood). Default 1000, range
    /// >= 1; 1 is the paper's single teleportation.
    #[arg(
        allow_negative_numbers = true,
        long,
        default_value_t = 1000,
        value_name = "N"
    )]
    pub teleport_max: usize,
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
        default_value_t = 10.0,
        value_name = "DEG"
    )]
    pub smooth_angle: f64,
    /// Smoothing: most faces collected per neighbourhood. Default 20, range >= 1.
    #[arg(
        allow_negative_numbers = true,
        long,
        default_value_t = 20,
        value_name = "N"
    )]
    pub smooth_faces: usize,
    /// If k is below the number of connected components, raise it (and report it) instead of
    /// failing. Default: off.
    #[arg(long)]
    pub raise_k: bool,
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
    /// Output mesh with the partition (.ply gets per-face `proxy` and colour; .obj/.off).
    #[arg(short, long, value_name = "OUT")]
    pub output: Option<PathBuf>,
}

/// Chord subdivision criterion.
#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum ChordArg {
    /// The paper's d·sin(Ni,Nj)/|ab|.
    Paper,
    /// Plain distance d relative to the bounding-box diagonal.
    Distance,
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
#[derive(Debug, Args)]
pub struct ApproximateArgs {
    /// Partition options.
    #[command(flatten)]
    pub partition: PartitionOpts,
    /// Output mesh (.obj and .off keep polygons; .ply gets per-face proxy id and colour).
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
    /// Chord subdivision criterion. Default paper.
    #[arg(long, value_enum, default_value_t = ChordArg::Paper, help_heading = "Meshing")]
    pub chord_criterion: ChordArg,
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
    #[arg(long, value_enum)]
    pub metric: Option<MetricArg>,
    /// Worker threads. Default: all cores. Range >= 1.
    #[arg(allow_negative_numbers = true, long, value_name = "N")]
    pub threads: Option<usize>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}
