//! The reports of a run: what the CLI prints with `--json` and what Python returns as a dict.
//!
//! One home for the report's fields and their names: [`Report`] (a mesh partitioned, and with
//! [`Report::output`] meshed) and [`PointReport`] (a point cloud partitioned) are built from the
//! core's results by [`Report::new`], [`Report::set_meshing`] and [`PointReport::new`];
//! [`InfoReport`] (`vsamesh info`), [`DistanceSummary`] and [`DistortionSummary`]
//! (`vsamesh eval`) from the mesh statistics and the evaluation results; with the
//! `serde` feature they and everything they hold implement `serde::Serialize` (the option enums
//! as their [`name`](MetricKind::name)s), and the front ends only serialise them — a field added
//! here appears in the CLI's JSON and in Python at once.
//!
//! The key names are a public contract (the CLI's JSON since its first release): renamed
//! vocabulary keeps the old key next to the new one for one release (`faces` / `face_count` of a
//! region, `repaired_regions` / `refinement.rejected_regions`).

#[cfg(feature = "serde")]
use crate::eval::SampleKind;
use crate::eval::{DistanceOptions, DistanceReport, DistortionReport, OneSided, Sampling};
use crate::lloyd::{Assignment, Components, Partition, PartitionOptions, Seeding};
use crate::mesh::io::LoadedMesh;
use crate::mesh::repair::{RepairReport, Repaired};
use crate::mesh::stats::MeshInfo;
use crate::mesh::TriMesh;
use crate::meshing::{Meshing, MeshingTimings, RefineCounts, TargetMeshing, ValidationReport};
use crate::metric::MetricKind;
use crate::points::{PointOptions, PointPartition, PointProxy};

#[cfg(feature = "serde")]
use serde::{Serialize, Serializer};

/// The counts of the input a report starts from: the mesh as given and as repaired.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct InputCounts {
    /// Triangles as read (before repair).
    pub input_faces: usize,
    /// Vertices in the file (STL: three per triangle).
    pub input_vertices: usize,
    /// Triangles after repair (those partitioned).
    pub faces: usize,
    /// What the load-time repair changed.
    pub repair: RepairReport,
}

impl InputCounts {
    /// The counts of a mesh given as is, without load-time repair (the Python arrays).
    pub fn unrepaired(mesh: &TriMesh) -> Self {
        Self {
            input_faces: mesh.num_faces(),
            input_vertices: mesh.num_vertices(),
            faces: mesh.num_faces(),
            repair: RepairReport::default(),
        }
    }

    /// The counts of a mesh of `input_faces` triangles over `input_vertices` vertices that
    /// load-time repair turned into `faces` triangles, as `repair` says.
    pub fn repaired(
        input_faces: usize,
        input_vertices: usize,
        faces: usize,
        repair: RepairReport,
    ) -> Self {
        Self {
            input_faces,
            input_vertices,
            faces,
            repair,
        }
    }
}

/// The load-time repair as reported: every count of [`RepairReport`] and `faces_dropped`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(Serialize))]
#[non_exhaustive]
pub struct RepairSummary {
    /// The counts.
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub counts: RepairReport,
    /// [`RepairReport::faces_dropped`].
    pub faces_dropped: usize,
}

impl From<RepairReport> for RepairSummary {
    fn from(counts: RepairReport) -> Self {
        Self {
            counts,
            faces_dropped: counts.faces_dropped(),
        }
    }
}

/// One region of a partitioned mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize))]
#[non_exhaustive]
pub struct RegionReport {
    /// A point of the proxy plane (the region's area barycenter).
    pub center: [f64; 3],
    /// The proxy's unit normal.
    pub normal: [f64; 3],
    /// Area of the region.
    pub area: f64,
    /// Distortion of the region.
    pub error: f64,
    /// Number of faces (the old name of `face_count`, kept one release).
    pub faces: usize,
    /// Number of faces.
    pub face_count: usize,
}

/// Wall-clock seconds of each stage (0 for a stage that did not run, such as loading arrays
/// given in memory).
#[derive(Debug, Clone, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(Serialize))]
#[non_exhaustive]
pub struct Timings {
    /// Reading the file.
    pub load_s: f64,
    /// Load-time repair.
    pub repair_s: f64,
    /// Building the approximator (adjacency, per-face data, flood order).
    pub setup_s: f64,
    /// Seeding.
    pub seeding_s: f64,
    /// Lloyd iterations (or the error-target search) after seeding.
    pub iterations_s: f64,
    /// Meshing (all attempts of a deviation target), when the partition was meshed.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub meshing_s: Option<f64>,
    /// The meshing's stages (of the output kept).
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub meshing: Option<MeshingTimings>,
    /// Writing the output mesh, when a front end wrote it.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub write_s: Option<f64>,
    /// The whole run (the front ends set the wall clock; built here, the sum of the stages).
    pub total_s: f64,
}

impl Timings {
    /// The sum of the stages.
    fn sum(&self) -> f64 {
        self.load_s
            + self.repair_s
            + self.setup_s
            + self.seeding_s
            + self.iterations_s
            + self.meshing_s.unwrap_or(0.0)
            + self.write_s.unwrap_or(0.0)
    }
}

/// The deviation target of a meshing ([`crate::meshing::extract_mesh_within`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize))]
#[non_exhaustive]
pub struct DeviationReport {
    /// The target: largest deviation, fraction of the bounding-box diagonal.
    pub max_deviation: f64,
    /// The measured symmetric Hausdorff distance over the diagonal.
    pub hausdorff_relative: f64,
    /// Whether the target was met.
    pub target_met: bool,
    /// The working threshold of the output kept (0 when it is the default chords' output).
    pub deviation_threshold: f64,
    /// The chord criterion of the output kept: `"balanced"` (the default chords were within
    /// the target with the fewest vertices) or `"deviation"`.
    pub deviation_criterion: &'static str,
    /// Meshing attempts made.
    pub deviation_attempts: usize,
}

/// The output mesh of a run.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize))]
#[non_exhaustive]
pub struct OutputReport {
    /// The file written, when a front end wrote one.
    pub file: Option<String>,
    /// Output vertices.
    pub vertices: usize,
    /// Output faces (polygons or triangles).
    pub faces: usize,
    /// Triangles of the triangulation before polygon merging.
    pub triangles: usize,
    /// Whether the faces are polygons (else triangles).
    pub polygons: bool,
    /// The validator's verdict ([`ValidationReport::ok`]).
    pub valid: bool,
    /// No boundary edge.
    pub closed: bool,
    /// No non-manifold edge or vertex.
    pub manifold: bool,
    /// Consistently oriented.
    pub oriented: bool,
    /// Boundary loops.
    pub boundary_loops: usize,
    /// Connected components.
    pub components: usize,
    /// The validator's failures, in words.
    pub problems: Vec<String>,
    /// Anchors (= output vertices).
    pub anchors: usize,
    /// Largest distance between an anchor and its input vertex.
    pub max_anchor_displacement: f64,
    /// `max_anchor_displacement` over the input's bounding-box diagonal.
    pub max_anchor_displacement_relative: f64,
    /// The partition's flatness bound of the balanced chords ([`Meshing::flatness_relative`]).
    pub flatness_relative: Option<f64>,
    /// Faces the meshing moved to another region ([`Meshing::relabelled_faces`]).
    pub relabelled_faces: usize,
    /// The old name of `refinement.rejected_regions`, kept one release.
    pub repaired_regions: usize,
    /// Every refinement count by name ([`RefineCounts::named`]).
    #[cfg_attr(feature = "serde", serde(serialize_with = "named_counts"))]
    pub refinement: RefineCounts,
    /// The validator's whole report.
    pub validation: ValidationReport,
    /// The deviation target, when one was set (its keys sit beside the others).
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub deviation: Option<DeviationReport>,
}

impl OutputReport {
    /// The report of `meshing` (`polygons`: whether its faces are polygons), and of the
    /// deviation target `max_deviation` that `target` met or not.
    pub fn new(meshing: &Meshing, polygons: bool, target: Option<(&TargetMeshing, f64)>) -> Self {
        let v = &meshing.validation;
        Self {
            file: None,
            vertices: v.vertices,
            faces: v.faces,
            triangles: meshing.triangles.len(),
            polygons,
            valid: v.ok,
            closed: v.closed,
            manifold: v.manifold,
            oriented: v.oriented,
            boundary_loops: v.boundary_loops,
            components: v.components,
            problems: v.problems.clone(),
            anchors: meshing.anchors,
            max_anchor_displacement: meshing.max_anchor_displacement,
            max_anchor_displacement_relative: meshing.max_anchor_displacement_relative,
            flatness_relative: meshing.flatness_relative,
            relabelled_faces: meshing.relabelled_faces,
            repaired_regions: meshing.refinement.rejected_regions(),
            refinement: meshing.refinement.clone(),
            validation: v.clone(),
            deviation: target.map(|(t, max_deviation)| DeviationReport {
                max_deviation,
                hausdorff_relative: t.hausdorff_relative,
                target_met: t.target_met,
                deviation_threshold: t.threshold,
                deviation_criterion: t.chord.name(),
                deviation_attempts: t.attempts,
            }),
        }
    }
}

/// The report of a mesh partitioned ([`crate::partition()`]) and, with [`Report::output`],
/// meshed ([`crate::meshing::extract_mesh`]): `vsamesh partition --json`,
/// `vsamesh approximate --json`, Python's `Partition.report` and `Approximation.report`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize))]
#[non_exhaustive]
pub struct Report {
    /// The input file, when read from one.
    pub file: Option<String>,
    /// Triangles partitioned (after repair).
    pub faces: usize,
    /// Triangles as read.
    pub input_faces: usize,
    /// Vertices as read.
    pub input_vertices: usize,
    /// Number of proxies.
    pub proxies: usize,
    /// The metric.
    pub metric: MetricKind,
    /// The seeding method.
    pub seeding: Seeding,
    /// How the iterations reassigned faces.
    pub assign: Assignment,
    /// The random seed.
    pub seed: u64,
    /// Total distortion.
    pub error: f64,
    /// Distortion after seeding.
    pub seeding_error: f64,
    /// Distortion after each Lloyd iteration.
    pub history: Vec<f64>,
    /// Lloyd iterations run (`history`'s length).
    pub iterations: usize,
    /// The requested k when it was raised to the number of components.
    pub k_raised_from: Option<usize>,
    /// Whether regions could span connected components (the option).
    pub components: Components,
    /// Proximity links between components ([`Partition::proximity_links`]).
    pub proximity_links: usize,
    /// The absolute distortion target (option).
    pub max_error: Option<f64>,
    /// The relative distortion target (option).
    pub max_relative_error: Option<f64>,
    /// The absolute target the search aimed at.
    pub target_error: Option<f64>,
    /// Whether the target was met.
    pub target_met: Option<bool>,
    /// The load-time repair.
    pub repair: RepairSummary,
    /// The `k` regions, by proxy id.
    pub regions: Vec<RegionReport>,
    /// The output mesh, when the partition was meshed.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub output: Option<OutputReport>,
    /// Wall-clock seconds.
    pub timings: Timings,
}

impl Report {
    /// The report of partition `p` of `input` made with `options` (no output yet; timings of
    /// the partition, loading and repair at 0 until set).
    pub fn new(input: &InputCounts, options: &PartitionOptions, p: &Partition) -> Self {
        let mut timings = Timings {
            setup_s: p.setup_s,
            seeding_s: p.seeding_s,
            iterations_s: p.iterations_s,
            ..Timings::default()
        };
        timings.total_s = timings.sum();
        Self {
            file: None,
            faces: input.faces,
            input_faces: input.input_faces,
            input_vertices: input.input_vertices,
            proxies: p.k(),
            metric: p.metric,
            seeding: options.seeding,
            assign: options.assignment,
            seed: options.seed,
            error: p.error,
            seeding_error: p.seeding_error,
            history: p.history.clone(),
            iterations: p.history.len(),
            k_raised_from: p.k_raised_from,
            components: options.model.components,
            proximity_links: p.proximity_links,
            max_error: options.max_error,
            max_relative_error: options.max_relative_error,
            target_error: p.target_error,
            target_met: p.target_met,
            repair: input.repair.into(),
            regions: p
                .proxies
                .iter()
                .map(|q| RegionReport {
                    center: q.center,
                    normal: q.normal,
                    area: q.area,
                    error: q.error,
                    faces: q.faces,
                    face_count: q.faces,
                })
                .collect(),
            output: None,
            timings,
        }
    }

    /// Sets the loading and repair times (and updates `total_s`, the sum of the stages).
    pub fn set_load_times(&mut self, load_s: f64, repair_s: f64) {
        self.timings.load_s = load_s;
        self.timings.repair_s = repair_s;
        self.timings.total_s = self.timings.sum();
    }

    /// Adds the output: `meshing` (`polygons`: whether its faces are polygons; `target`: the
    /// deviation target and its result), made in `meshing_s` seconds.
    pub fn set_meshing(
        &mut self,
        meshing: &Meshing,
        polygons: bool,
        target: Option<(&TargetMeshing, f64)>,
        meshing_s: f64,
    ) {
        self.output = Some(OutputReport::new(meshing, polygons, target));
        self.timings.meshing_s = Some(meshing_s);
        self.timings.meshing = Some(meshing.timings.clone());
        self.timings.total_s = self.timings.sum();
    }
}

/// Wall-clock seconds of a point-cloud partition.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(Serialize))]
#[non_exhaustive]
pub struct PointTimings {
    /// Reading the file (0 for arrays given in memory).
    pub load_s: f64,
    /// Duplicates, neighbours, normals and the graph.
    pub prepare_s: f64,
    /// Seeding.
    pub seeding_s: f64,
    /// Lloyd iterations after seeding.
    pub iterations_s: f64,
    /// The whole run (the front ends set the wall clock; built here, the sum of the stages).
    pub total_s: f64,
}

/// The report of a partitioned point cloud ([`crate::points::partition_points`]): `vsamesh
/// partition --json` on a point cloud and Python's `PointPartition.report`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize))]
#[non_exhaustive]
pub struct PointReport {
    /// The input file, when read from one.
    pub file: Option<String>,
    /// Always `"points"`.
    pub input: &'static str,
    /// The file format (`"ply"`, `"xyz"`, `"pts"`), `None` for arrays.
    pub format: Option<&'static str>,
    /// Input points.
    pub points: usize,
    /// Points after merging duplicates.
    pub distinct_points: usize,
    /// Duplicates merged.
    pub duplicates: usize,
    /// Neighbours per point used.
    pub neighbors: usize,
    /// Connected components of the neighbour graph.
    pub components: usize,
    /// `"estimated"` or `"file"` (given).
    pub normals: &'static str,
    /// Points whose neighbourhood was collinear.
    pub degenerate_neighborhoods: usize,
    /// Whether density weights were used (option).
    pub density_weights: bool,
    /// Number of proxies.
    pub proxies: usize,
    /// The metric.
    pub metric: MetricKind,
    /// The seeding method.
    pub seeding: Seeding,
    /// How the iterations reassigned points.
    pub assign: Assignment,
    /// The random seed.
    pub seed: u64,
    /// Total distortion.
    pub error: f64,
    /// Distortion after seeding.
    pub seeding_error: f64,
    /// Distortion after each Lloyd iteration.
    pub history: Vec<f64>,
    /// Lloyd iterations run.
    pub iterations: usize,
    /// The requested k when it was raised to the number of components.
    pub k_raised_from: Option<usize>,
    /// The absolute distortion target (option).
    pub max_error: Option<f64>,
    /// The relative distortion target (option).
    pub max_relative_error: Option<f64>,
    /// The absolute target the search aimed at.
    pub target_error: Option<f64>,
    /// Whether the target was met.
    pub target_met: Option<bool>,
    /// The `k` regions and their planes.
    pub regions: Vec<PointProxy>,
    /// Wall-clock seconds.
    pub timings: PointTimings,
}

impl PointReport {
    /// The report of partition `p` of `points` input points made with `options`.
    pub fn new(points: usize, options: &PointOptions, p: &PointPartition) -> Self {
        let o = &options.partition;
        let mut timings = PointTimings {
            load_s: 0.0,
            prepare_s: p.prepare_s,
            seeding_s: p.seeding_s,
            iterations_s: p.iterations_s,
            total_s: 0.0,
        };
        timings.total_s = timings.prepare_s + timings.seeding_s + timings.iterations_s;
        Self {
            file: None,
            input: "points",
            format: None,
            points,
            distinct_points: points - p.duplicates,
            duplicates: p.duplicates,
            neighbors: p.neighbors,
            components: p.components,
            normals: if p.estimated_normals {
                "estimated"
            } else {
                "file"
            },
            degenerate_neighborhoods: p.degenerate_neighborhoods,
            density_weights: options.density_weights,
            proxies: p.k(),
            metric: p.metric,
            seeding: o.seeding,
            assign: o.assignment,
            seed: o.seed,
            error: p.error,
            seeding_error: p.seeding_error,
            history: p.history.clone(),
            iterations: p.history.len(),
            k_raised_from: p.k_raised_from,
            max_error: o.max_error,
            max_relative_error: o.max_relative_error,
            target_error: p.target_error,
            target_met: p.target_met,
            regions: p.proxies.clone(),
            timings,
        }
    }
}

/// A mesh's statistics as reported: every figure of [`MeshInfo`] and whether it is manifold.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize))]
#[non_exhaustive]
pub struct InfoSummary {
    /// The figures.
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub info: MeshInfo,
    /// [`MeshInfo::is_manifold`].
    pub manifold: bool,
}

impl From<MeshInfo> for InfoSummary {
    fn from(info: MeshInfo) -> Self {
        Self {
            manifold: info.is_manifold(),
            info,
        }
    }
}

/// Seconds spent reading and repairing a file.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize))]
#[non_exhaustive]
pub struct LoadTimings {
    /// Reading the file.
    pub load_s: f64,
    /// The load-time repair.
    pub repair_s: f64,
}

/// A mesh file described: `vsamesh info --json`. The statistics of the mesh as read are at
/// the top level, those after the load-time repair under `after_repair`; built by
/// [`InfoReport::new`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize))]
#[non_exhaustive]
pub struct InfoReport {
    /// The mesh as read.
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub input: InfoSummary,
    /// The file.
    pub file: String,
    /// Its format (`"obj"`, `"ply"`, `"off"`, `"stl"`).
    pub format: String,
    /// Faces in the file (polygons count once).
    pub file_faces: usize,
    /// Vertices in the file (STL: three per triangle).
    pub file_vertices: usize,
    /// STL: vertices merged while reading (STL has no shared vertices).
    pub stl_welded_vertices: usize,
    /// What the load-time repair changed.
    pub repair: RepairSummary,
    /// The mesh after the load-time repair.
    pub after_repair: InfoSummary,
    /// Wall-clock seconds.
    pub timings: LoadTimings,
}

impl InfoReport {
    /// The report of `file`, read as `loaded` in `load_s` seconds and repaired into
    /// `repaired` in `repair_s` seconds (both meshes' statistics are computed here).
    pub fn new(
        file: String,
        loaded: &LoadedMesh,
        repaired: &Repaired,
        load_s: f64,
        repair_s: f64,
    ) -> Self {
        Self {
            input: MeshInfo::compute(&loaded.mesh).into(),
            file,
            format: format!("{:?}", loaded.format).to_lowercase(),
            file_faces: loaded.file_faces,
            file_vertices: loaded.file_vertices,
            stl_welded_vertices: loaded.welded_vertices,
            repair: RepairSummary::from(repaired.report),
            after_repair: MeshInfo::compute(&repaired.mesh).into(),
            timings: LoadTimings { load_s, repair_s },
        }
    }
}

/// One side of a surface distance as reported: every figure of [`OneSided`] (`max_on` by
/// name), with `face_samples` beside `samples` (its old name).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize))]
#[non_exhaustive]
pub struct OneSidedReport {
    /// The figures.
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub side: OneSided,
    /// The same as [`OneSided::samples`].
    pub face_samples: usize,
}

impl From<&OneSided> for OneSidedReport {
    fn from(s: &OneSided) -> Self {
        Self {
            side: *s,
            face_samples: s.samples,
        }
    }
}

/// The distances between two surfaces ([`crate::eval::hausdorff`]) with the options they were
/// measured with: `vsamesh eval A B --json` and Python's `hausdorff`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize))]
#[non_exhaustive]
pub struct DistanceSummary {
    /// Surface A's file, when read from one.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub a: Option<String>,
    /// Surface B's file, when read from one.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub b: Option<String>,
    /// [`DistanceReport::hausdorff`].
    pub hausdorff: f64,
    /// [`DistanceReport::mean`].
    pub mean: f64,
    /// [`DistanceReport::rms`].
    pub rms: f64,
    /// [`DistanceReport::hausdorff_relative`].
    pub hausdorff_relative: f64,
    /// [`DistanceReport::mean_relative`].
    pub mean_relative: f64,
    /// [`DistanceReport::rms_relative`].
    pub rms_relative: f64,
    /// [`DistanceReport::diagonal`].
    pub diagonal: f64,
    /// From the samples of A to B.
    pub a_to_b: OneSidedReport,
    /// From the samples of B to A.
    pub b_to_a: OneSidedReport,
    /// Area samples of A.
    pub samples_a: usize,
    /// Area samples of B.
    pub samples_b: usize,
    /// The sampling (option), by name.
    pub sampling: Sampling,
    /// Whether the vertices were samples (option).
    pub include_vertices: bool,
    /// [`DistanceReport::hausdorff_upper`].
    pub hausdorff_upper: Option<f64>,
    /// `hausdorff_upper` over the diagonal.
    pub hausdorff_upper_relative: Option<f64>,
    /// [`DistanceReport::upper_converged`].
    pub upper_converged: Option<bool>,
}

impl DistanceSummary {
    /// The report of `r`, measured with `options` (no file names).
    pub fn new(r: &DistanceReport, options: &DistanceOptions) -> Self {
        Self {
            a: None,
            b: None,
            hausdorff: r.hausdorff,
            mean: r.mean,
            rms: r.rms,
            hausdorff_relative: r.hausdorff_relative,
            mean_relative: r.mean_relative,
            rms_relative: r.rms_relative,
            diagonal: r.diagonal,
            a_to_b: OneSidedReport::from(&r.a_to_b),
            b_to_a: OneSidedReport::from(&r.b_to_a),
            samples_a: r.a_to_b.samples,
            samples_b: r.b_to_a.samples,
            sampling: options.sampling,
            include_vertices: options.include_vertices,
            hausdorff_upper: r.hausdorff_upper,
            hausdorff_upper_relative: r.hausdorff_upper.map(|u| u / r.diagonal),
            upper_converged: r.upper_converged,
        }
    }
}

/// A partition's distortion in one metric, in brief: `vsamesh eval A --labels L --json`
/// prints one per metric (the full per-region figures are [`DistortionReport`]'s).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize))]
#[non_exhaustive]
pub struct DistortionSummary {
    /// Total distortion.
    pub error: f64,
    /// Number of regions.
    pub regions: usize,
    /// Total surface area.
    pub area: f64,
}

impl From<&DistortionReport> for DistortionSummary {
    fn from(r: &DistortionReport) -> Self {
        Self {
            error: r.error,
            regions: r.regions.len(),
            area: r.area,
        }
    }
}

#[cfg(feature = "serde")]
fn named_counts<S: Serializer>(counts: &RefineCounts, s: S) -> Result<S::Ok, S::Error> {
    s.collect_map(counts.named())
}

/// The option enums serialise as their names, the spelling their `FromStr` parses.
#[cfg(feature = "serde")]
macro_rules! serialize_by_name {
    ($($t:ty),*) => {$(
        impl Serialize for $t {
            fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str(self.name())
            }
        }
    )*};
}

#[cfg(feature = "serde")]
serialize_by_name!(MetricKind, Seeding, Assignment, Components, Sampling, SampleKind);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repair_summary_flattens_the_counts() {
        let s = RepairSummary::from(RepairReport {
            degenerate_faces: 2,
            duplicate_faces: 1,
            ..RepairReport::default()
        });
        assert_eq!(s.faces_dropped, 3);
    }
}
