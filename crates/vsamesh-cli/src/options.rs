//! The command line's partition and meshing flags as the library's [`PartitionOptions`] and
//! [`MeshingOptions`], checked by the library, whose errors are turned into the command line's
//! (flags for option names, exit codes by kind).

use crate::args::{
    ApproximateArgs, AssignArg, MetricArg, PartitionOpts, SeedingArg, TeleportFloodArg,
};
use crate::input::{read_weights, Input};
use crate::CliError;
use vsamesh::lloyd::TeleportFlood;
use vsamesh::meshing::{MeshingError, MeshingOptions, OutputKind};
use vsamesh::smoothing::SmoothingOptions;
use vsamesh::{ApproxError, Assignment, MetricKind, PartitionOptions, Seeding};

pub fn metric(m: MetricArg) -> MetricKind {
    match m {
        MetricArg::L21 => MetricKind::L21,
        MetricArg::L2 => MetricKind::L2,
    }
}

pub fn seeding(s: SeedingArg) -> Seeding {
    match s {
        SeedingArg::Hierarchical => Seeding::Hierarchical,
        SeedingArg::Random => Seeding::Random,
        SeedingArg::Incremental => Seeding::Incremental,
    }
}

pub fn assignment(a: AssignArg) -> Assignment {
    match a {
        AssignArg::Flood => Assignment::Flood,
        AssignArg::Boundary => Assignment::Boundary,
        AssignArg::Auto => Assignment::Auto,
    }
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
pub fn library_options(
    o: &PartitionOpts,
    weights: Option<Vec<f64>>,
) -> Result<PartitionOptions, CliError> {
    let mut options = PartitionOptions::default();
    options.model.metric = metric(o.metric);
    options.model.weights = weights;
    options.model.smoothing = o.smooth_normals.then_some({
        let mut smoothing = SmoothingOptions::default();
        smoothing.angle_degrees = o.smooth_angle;
        smoothing.max_faces = o.smooth_faces;
        smoothing
    });
    options.model.components = o.components;
    options.k = o.k;
    options.max_error = o.max_error;
    options.max_relative_error = o.max_relative_error;
    options.seeding = seeding(o.seeding);
    options.seed = o.seed;
    options.iterations = o.iterations;
    options.assignment = assignment(o.assign);
    options.tolerance = o.tolerance;
    options.teleport_every = o.teleport_every;
    options.teleport_max = o.teleport_max;
    options.teleport_flood = match o.teleport_flood {
        TeleportFloodArg::Full => TeleportFlood::Full,
        TeleportFloodArg::Local => TeleportFlood::Local,
        TeleportFloodArg::Seeding => TeleportFlood::Seeding,
    };
    options.raise_k = o.raise_k;
    options.validate().map_err(approx_error)?;
    Ok(options)
}

pub fn approx_error(e: ApproxError) -> CliError {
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
        } => invalid_flag(name, value, &format!("expected {expected}")),
        _ => CliError::Usage(e.to_string()),
    }
}

/// The meshing options of the command line, checked.
pub fn meshing_options(a: &ApproximateArgs) -> Result<MeshingOptions, CliError> {
    let mut options = MeshingOptions::default();
    // the criterion comes with the library's default threshold
    options.chord = match a.chord_threshold {
        Some(t) => a.chord_criterion.with_threshold(t),
        None => a.chord_criterion,
    };
    options.output = if a.triangles {
        OutputKind::Triangles
    } else {
        OutputKind::Polygons
    };
    options.polygon_angle_degrees = a.polygon_angle;
    options.placement = a.placement;
    // the library checks the ranges; the command line names its options as flags
    options.validate().map_err(|e| match e {
        MeshingError::InvalidOption {
            name,
            value,
            expected,
        } => invalid_flag(name, value, expected),
        e => CliError::Usage(e.to_string()),
    })?;
    Ok(options)
}

/// A library option out of its range, named as its flag (`chord threshold`, `teleport_max` →
/// `--chord-threshold`, `--teleport-max`).
fn invalid_flag(name: &str, value: f64, expected: &str) -> CliError {
    CliError::Usage(format!(
        "--{} {value} is invalid: {expected}",
        name.replace(['_', ' '], "-")
    ))
}
