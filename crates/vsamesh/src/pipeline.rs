//! The whole pipeline in one call: load → repair → partition → mesh → validate → report.
//!
//! [`load`] reads a mesh file and repairs it ([`Input`]); [`approximate`] partitions the
//! repaired mesh ([`crate::partition_with_progress`]), meshes the partition
//! ([`crate::meshing::extract_mesh`], validated), or meets a deviation target
//! ([`crate::meshing::extract_mesh_within`], choosing `k` among [`target_ks`] when none is
//! given), and [`Approximation::report`] is the serialisable [`Report`] of the run. The CLI's
//! `approximate` and `batch` run this; each stage is also a public function of its own module
//! for finer control (Python drives them one by one through the [`crate::Approximator`]).

use crate::lloyd::{partition_with_progress, ApproxError, Partition, PartitionOptions, Progress};
use crate::mesh::io::{read_mesh, IoError, LoadedMesh};
use crate::mesh::repair::{repair, RepairError, RepairOptions, Repaired};
use crate::meshing::{
    extract_mesh, Attempt, Meshing, MeshingError, MeshingOptions, OutputKind, TargetInput,
    TargetMeshing,
};
use crate::report::{InputCounts, Report};
use std::path::{Path, PathBuf};
use std::time::Instant;
use thiserror::Error;

/// The values of `k` tried by a deviation target without `k` (nor `max_error`), in order, on
/// a mesh of at most `25 ·` [`TARGET_REGION_FACES`] faces (see [`target_ks`]): the one whose
/// output within the target has the fewest vertices is kept (a `k` of twice that many or more
/// is not tried).
pub const TARGET_KS: [usize; 5] = [25, 50, 100, 200, 400];

/// Most faces per region, on average, at the smallest `k` a deviation target tries: larger
/// regions of a scan take the deviation refinement minutes (each round that refines one
/// simplifies it again from its input faces) and end with more output vertices than more,
/// smaller regions do.
pub const TARGET_REGION_FACES: usize = 8_192;

/// The values of `k` a deviation target tries on a mesh of `faces` faces: [`TARGET_KS`],
/// all doubled as often as needed for the smallest to have at most [`TARGET_REGION_FACES`]
/// faces per region.
pub fn target_ks(faces: usize) -> [usize; 5] {
    let mut ks = TARGET_KS;
    while ks[0].saturating_mul(TARGET_REGION_FACES) < faces {
        ks = ks.map(|k| 2 * k);
    }
    ks
}

/// A loaded and repaired input. The mesh as read is not kept here (see [`load`]): only the
/// repaired one is needed downstream.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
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

impl Input {
    /// The counts a [`Report`] starts from.
    pub fn counts(&self) -> InputCounts {
        InputCounts::repaired(
            self.input_faces,
            self.input_vertices,
            self.repaired.mesh.num_faces(),
            self.repaired.report,
        )
    }
}

/// Why [`load`] failed.
#[derive(Debug, Error)]
pub enum LoadError {
    /// The file could not be read as a mesh.
    #[error(transparent)]
    Read(#[from] IoError),
    /// Repair left nothing to partition.
    #[error("{}: {source}", path.display())]
    Repair {
        /// The file.
        path: PathBuf,
        /// What repair found.
        source: RepairError,
    },
}

/// Reads `path` and repairs it with `options`; returns the mesh as read too (for callers that
/// report on it, such as `vsamesh info`; drop it to keep one mesh in memory).
///
/// # Errors
/// [`LoadError::Read`] for a file that cannot be read as a mesh, [`LoadError::Repair`] when
/// no face survives repair.
pub fn load(path: &Path, options: &RepairOptions) -> Result<(LoadedMesh, Input), LoadError> {
    // read
    let t = Instant::now();
    let loaded = read_mesh(path)?;
    let load_s = t.elapsed().as_secs_f64();
    // repair
    let t = Instant::now();
    let repaired = repair(&loaded.mesh, options).map_err(|source| LoadError::Repair {
        path: path.to_path_buf(),
        source,
    })?;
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

/// Everything [`approximate`] needs.
#[derive(Debug, Clone, PartialEq, Default)]
#[non_exhaustive]
pub struct ApproximateOptions {
    /// The partition.
    pub partition: PartitionOptions,
    /// The meshing.
    pub meshing: MeshingOptions,
    /// Deviation target of the output (fraction of the bounding-box diagonal, > 0): the
    /// meshing refines until the output is within it ([`crate::meshing::extract_mesh_within`]); without
    /// `partition.k` and `partition.max_error`, `k` is chosen among [`target_ks`]. Default:
    /// none.
    pub max_deviation: Option<f64>,
}

/// A step of [`approximate`], for progress reports.
#[derive(Debug, Clone, Copy)]
pub enum Step<'a> {
    /// A partition starts with these options (one per candidate `k` of a deviation target).
    Partitioning(&'a PartitionOptions),
    /// Progress of the partition.
    Lloyd(Progress),
    /// The partition is done.
    Partitioned(&'a Partition),
    /// Meshing starts.
    Meshing,
    /// A meshing attempt of a deviation target was measured.
    Attempt(Attempt),
}

/// Why [`approximate`] failed.
#[derive(Debug, Error)]
pub enum PipelineError {
    /// The partition failed (options out of range for this mesh, a mesh the metric cannot
    /// use...).
    #[error(transparent)]
    Partition(#[from] ApproxError),
    /// The meshing failed.
    #[error(transparent)]
    Meshing(#[from] MeshingError),
}

/// What [`approximate`] made.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct Approximation {
    /// The partition meshed (the candidate kept, with a deviation target).
    pub partition: Partition,
    /// The output (its [`Meshing::validation`] says whether it is valid: the caller decides
    /// what to do with an invalid one).
    pub meshing: Meshing,
    /// The deviation target's result, when one was set.
    pub target: Option<TargetMeshing>,
    /// Seconds spent meshing the partition kept.
    pub meshing_s: f64,
}

impl Approximation {
    /// The report of this run on `input` with `options` (no file names and no write time:
    /// the front ends set those).
    pub fn report(&self, input: &Input, options: &ApproximateOptions) -> Report {
        let mut r = Report::new(&input.counts(), &options.partition, &self.partition);
        r.set_load_times(input.load_s, input.repair_s);
        let target = match (&self.target, options.max_deviation) {
            (Some(t), Some(d)) => Some((t, d)),
            _ => None,
        };
        r.set_meshing(
            &self.meshing,
            options.meshing.output == OutputKind::Polygons,
            target,
            self.meshing_s,
        );
        r
    }
}

/// Whether a partition error says that a candidate `k` does not fit the mesh (too few faces,
/// fewer than its components...), rather than a problem of the mesh or the weights.
fn misfit(e: &ApproxError) -> bool {
    !matches!(
        e,
        ApproxError::Mesh(_)
            | ApproxError::WeightsLength { .. }
            | ApproxError::InvalidWeight { .. }
            | ApproxError::UnrepresentableScale { .. }
    )
}

/// Partitions `input`'s repaired mesh and meshes the partition (see the module
/// documentation), reporting each step to `on`. Deterministic.
///
/// # Errors
/// [`PipelineError::Partition`] or [`PipelineError::Meshing`] from the stage that failed
/// (with a deviation target and candidate `k`s, the last candidate's error when none fits).
pub fn approximate(
    input: &Input,
    options: &ApproximateOptions,
    on: &mut dyn FnMut(Step<'_>),
) -> Result<Approximation, PipelineError> {
    let mesh = &input.repaired.mesh;
    let o = &options.partition;
    let partition = |po: &PartitionOptions, on: &mut dyn FnMut(Step<'_>)| {
        on(Step::Partitioning(po));
        let (p, _) = partition_with_progress(mesh, po, &mut |e| on(Step::Lloyd(e)))?;
        on(Step::Partitioned(&p));
        Ok::<_, ApproxError>(p)
    };
    let Some(d) = options.max_deviation else {
        // partition, mesh
        let p = partition(o, on)?;
        on(Step::Meshing);
        let t = Instant::now();
        let meshing = extract_mesh(mesh, &p.labels, &p.proxies, &options.meshing)?;
        return Ok(Approximation {
            partition: p,
            meshing,
            target: None,
            meshing_s: t.elapsed().as_secs_f64(),
        });
    };
    // with k (or max_error) the partition is given; without, k is chosen among target_ks as
    // the one whose output within the target has the fewest vertices (none within: the
    // closest)
    let ks: Vec<Option<usize>> = if o.k.is_some() || o.max_error.is_some() {
        vec![o.k]
    } else {
        target_ks(mesh.num_faces()).map(Some).to_vec()
    };
    let mut best: Option<(Partition, TargetMeshing, f64)> = None;
    let mut last_err = None;
    let mut shared = TargetInput::new(mesh);
    for k in ks {
        // the fewest vertices within the target so far
        let beat = best
            .as_ref()
            .filter(|b| b.1.target_met)
            .map(|b| b.1.meshing.validation.vertices);
        // k regions take about k / 2 + 2 vertices at the very least (each a polygon of three
        // or more, a vertex joining three or more): twice as many regions as the best output
        // has vertices cannot beat it
        if let (Some(k), Some(b)) = (k, beat) {
            if k >= 2 * b {
                continue;
            }
        }
        let mut ok = o.clone();
        ok.k = k;
        let p = match partition(&ok, on) {
            Ok(p) => p,
            Err(e) if o.k.is_none() && misfit(&e) => {
                // a candidate k out of range for this mesh
                last_err = Some(e);
                continue;
            }
            Err(e) => return Err(e.into()),
        };
        on(Step::Meshing);
        let t_mesh = Instant::now();
        let t = shared.mesh_within(&p.labels, &p.proxies, &options.meshing, d, beat, &mut |a| {
            on(Step::Attempt(a))
        })?;
        let s = t_mesh.elapsed().as_secs_f64();
        if best.as_ref().is_none_or(|b| t.better_than(&b.1)) {
            best = Some((p, t, s));
        }
    }
    let Some((p, t, s)) = best else {
        // every candidate was a misfit (there is at least one: ZeroK is never returned)
        return Err(last_err.unwrap_or(ApproxError::ZeroK).into());
    };
    Ok(Approximation {
        partition: p,
        meshing: t.meshing.clone(),
        target: Some(t),
        meshing_s: s,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn large_meshes_try_larger_ks_under_a_deviation_target() {
        assert_eq!(target_ks(0), TARGET_KS);
        assert_eq!(target_ks(25 * TARGET_REGION_FACES), TARGET_KS);
        assert_eq!(
            target_ks(25 * TARGET_REGION_FACES + 1),
            TARGET_KS.map(|k| 2 * k)
        );
        // the dragon's 871,414 faces: regions of 4,357 faces at most on average
        let ks = target_ks(871_414);
        assert_eq!(ks, [200, 400, 800, 1600, 3200]);
        assert!(871_414 / ks[0] <= TARGET_REGION_FACES);
        assert_eq!(target_ks(usize::MAX)[0] % 25, 0);
    }
}
