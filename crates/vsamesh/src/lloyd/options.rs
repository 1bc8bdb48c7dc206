//! Options of the Lloyd pipeline.

use super::ApproxError;
use crate::metric::MetricKind;
use crate::smoothing::SmoothingOptions;
use std::fmt;
use std::str::FromStr;

/// How the first `k` seeds are placed (paper §3.3 and §3.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Seeding {
    /// `k` faces drawn at random (area-weighted, one per component first), each starting with
    /// its own plane. O(F log F).
    Random,
    /// Farthest-point (§3.5): one region at a time, the next seed at the face of maximum error
    /// against its region's seed plane, with no fitting in between. O(k · F log F).
    Incremental,
    /// Batches that double the count: the worst regions (by their worst face) are split in
    /// two — the new proxy seeded at the worst face — by a flood restricted to those regions,
    /// then refitted; with teleportation enabled, a batch teleportation follows each level.
    /// O(F log F · log k). The default: close to the best method in our measurements at a
    /// fraction of the cost (README).
    #[default]
    Hierarchical,
}

impl Seeding {
    /// Canonical lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Seeding::Random => "random",
            Seeding::Incremental => "incremental",
            Seeding::Hierarchical => "hierarchical",
        }
    }
}

impl fmt::Display for Seeding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The error of parsing an unknown seeding name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown seeding {0:?}: expected \"random\", \"incremental\" (or \"farthest\") or \"hierarchical\"")]
pub struct UnknownSeeding(pub String);

impl FromStr for Seeding {
    type Err = UnknownSeeding;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "random" => Ok(Seeding::Random),
            "incremental" | "farthest" | "farthest-point" => Ok(Seeding::Incremental),
            "hierarchical" => Ok(Seeding::Hierarchical),
            _ => Err(UnknownSeeding(s.to_string())),
        }
    }
}

/// How a Lloyd iteration reassigns faces to proxies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Assignment {
    /// The paper's (§3.3): re-seed every region at its face of least error and flood the whole
    /// mesh again from those seeds. O(F log F) per iteration. The default.
    #[default]
    Flood,
    /// One flood, then boundary relaxation (module `flood::relax`): the first iteration
    /// after seeding or any other change of the partition (insertion, merge, split,
    /// teleportation) floods as [`Assignment::Flood`] does; each following one moves faces on
    /// region boundaries to an adjacent region wherever that lowers the two regions'
    /// distortion with their proxies refitted (Hartigan's rule, from the regions' moments in
    /// O(1)), keeping regions connected, then refits. They visit only the boundaries (a small
    /// fraction of the faces once regions are more than a few faces across) and never raise
    /// the distortion. The partition reached differs from the flood's (README, "Assignment",
    /// for the measured errors).
    Boundary,
    /// Exact floods while they pay, then boundary relaxation: each iteration floods as
    /// [`Assignment::Flood`] does until a flood lowers the distortion by less than the fraction
    /// [`AUTO_FLOOD_GAIN`] of its value before (or raises it); the following iterations relax
    /// the boundaries as [`Assignment::Boundary`] does (never raising the distortion). A
    /// teleportation (a full flood of its own with [`TeleportFlood::Full`]) is followed by
    /// relaxation, not by another flood; any other change of the partition (seeding,
    /// insertion, merge, split) starts with floods again. After hierarchical seeding the first
    /// flood usually gains less than that, so a default run is one flood, the teleportations'
    /// floods and relaxation: on the 48 benchmark configurations its final distortion is
    /// 0.92× [`Assignment::Flood`]'s (geometric mean) in about half the iteration time
    /// (README, "Assignment"). Not the default: the relaxed boundaries are more ragged, and the
    /// output mesh of [`crate::meshing`] gets more vertices and a larger Hausdorff distance on
    /// scans (armadillo k = 50 L²: 487 vertices at 8.9 % of the diagonal against the flood's
    /// 296 at 5.1 %); for a segmentation alone it is the better choice.
    Auto,
}

/// [`Assignment::Auto`] floods again after a flood that lowered the distortion by at least
/// this fraction of its previous value.
pub const AUTO_FLOOD_GAIN: f64 = 0.05;

impl Assignment {
    /// Canonical lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Assignment::Flood => "flood",
            Assignment::Boundary => "boundary",
            Assignment::Auto => "auto",
        }
    }
}

impl fmt::Display for Assignment {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The error of parsing an unknown assignment name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown assignment {0:?}: expected \"auto\", \"flood\" or \"boundary\"")]
pub struct UnknownAssignment(pub String);

impl FromStr for Assignment {
    type Err = UnknownAssignment;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "flood" => Ok(Assignment::Flood),
            "boundary" => Ok(Assignment::Boundary),
            "auto" => Ok(Assignment::Auto),
            _ => Err(UnknownAssignment(s.to_string())),
        }
    }
}

/// How a teleportation (§3.5) re-partitions the mesh once its moves are chosen (each move
/// merges two adjacent regions and re-inserts the freed proxy in the worst region).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum TeleportFlood {
    /// Every region re-seeded at its face of least error and the whole mesh flooded again
    /// (one full flood per teleportation step, whatever the number of moves). The default.
    #[default]
    Full,
    /// Local: each merged pair takes one label (no flood), each receiving region is split in
    /// two by a flood restricted to its faces, as [`crate::Approximator::split`] does; only
    /// the touched regions are refitted. The partition differs from the full flood's.
    Local,
    /// [`TeleportFlood::Local`] after the levels of hierarchical seeding but the last,
    /// [`TeleportFlood::Full`] after the last level and in the Lloyd iterations.
    Seeding,
}

impl TeleportFlood {
    /// Canonical lower-case name (`"full"`, `"local"`, `"seeding"`).
    pub fn name(self) -> &'static str {
        match self {
            TeleportFlood::Full => "full",
            TeleportFlood::Local => "local",
            TeleportFlood::Seeding => "seeding",
        }
    }
}

impl fmt::Display for TeleportFlood {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The error of parsing an unknown teleportation flood name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown teleportation flood {0:?}: expected \"full\", \"local\" or \"seeding\"")]
pub struct UnknownTeleportFlood(pub String);

impl FromStr for TeleportFlood {
    type Err = UnknownTeleportFlood;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "full" => Ok(TeleportFlood::Full),
            "local" => Ok(TeleportFlood::Local),
            "seeding" => Ok(TeleportFlood::Seeding),
            _ => Err(UnknownTeleportFlood(s.to_string())),
        }
    }
}

/// Whether regions may span several connected components (through proximity adjacency,
/// [`crate::proximity`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Components {
    /// [`Components::Proximity`] when it is needed: when a k below the number of connected
    /// components is asked (and not raised by `raise_k`); otherwise [`Components::Separate`].
    /// The default.
    #[default]
    Auto,
    /// Faces of different components near each other are neighbours, and the closest faces
    /// of components left apart are bridged, so the mesh is one component of the extended
    /// graph: any k ≥ 1 works, a region may own faces of several components.
    Proximity,
    /// Regions never cross components: every component needs its own proxy (k below their
    /// number is refused, or raised with `raise_k`).
    Separate,
}

impl Components {
    /// Canonical lower-case name (`"auto"`, `"proximity"`, `"separate"`).
    pub fn name(self) -> &'static str {
        match self {
            Components::Auto => "auto",
            Components::Proximity => "proximity",
            Components::Separate => "separate",
        }
    }
}

impl fmt::Display for Components {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The error of parsing an unknown components mode.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown components mode {0:?}: expected \"auto\", \"proximity\" or \"separate\"")]
pub struct UnknownComponents(pub String);

impl FromStr for Components {
    type Err = UnknownComponents;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "auto" => Ok(Components::Auto),
            "proximity" => Ok(Components::Proximity),
            "separate" => Ok(Components::Separate),
            _ => Err(UnknownComponents(s.to_string())),
        }
    }
}

/// Options fixed when an [`crate::Approximator`] is built: they change the per-face data.
#[derive(Debug, Clone, Default, PartialEq)]
#[non_exhaustive]
pub struct ModelOptions {
    /// Distortion metric. Default L²,¹.
    pub metric: MetricKind,
    /// Per-face weights (`#F`, in input face order, each finite and ≥ 0) multiplying the face
    /// areas in every metric — the paper's "painting". Default: none (all 1).
    pub weights: Option<Vec<f64>>,
    /// Normal-field smoothing before partitioning (§3.5); affects L²,¹ only (L² ignores it).
    /// Default: off.
    pub smoothing: Option<SmoothingOptions>,
    /// Whether regions may span connected components (proximity adjacency). Default
    /// [`Components::Auto`]: only when a k below the number of components is asked.
    pub components: Components,
}

/// Default number of proxies without a distortion target ([`PartitionOptions::k`]).
pub const DEFAULT_K: usize = 50;
/// Default number of Lloyd iterations after seeding ([`PartitionOptions::iterations`]).
pub const DEFAULT_ITERATIONS: usize = 20;
/// Default Lloyd iterations after each insertion of the error-target search
/// ([`PartitionOptions::refine_iterations`]).
pub const DEFAULT_REFINE_ITERATIONS: usize = 3;
/// Default teleportation period in iterations ([`PartitionOptions::teleport_every`]).
pub const DEFAULT_TELEPORT_EVERY: usize = 5;
/// Default most proxies moved by one teleportation step ([`PartitionOptions::teleport_max`]).
pub const DEFAULT_TELEPORT_MAX: usize = 1000;
/// Default random seed ([`PartitionOptions::seed`]).
pub const DEFAULT_SEED: u64 = 0;

/// Everything [`crate::partition()`] needs: model options, target, seeding, iterations.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PartitionOptions {
    /// Model options (metric, weights, smoothing).
    pub model: ModelOptions,
    /// Number of proxies. Without a distortion target (`max_error`, `max_relative_error`)
    /// `None` means [`DEFAULT_K`]; with one, `k` is the upper bound of the search and `None`
    /// means no bound but the number of faces. Default `None`. Range: #components ..= #faces.
    pub k: Option<usize>,
    /// Absolute distortion target: when set, proxies are inserted one at a time (each
    /// followed by `refine_iterations` Lloyd iterations) until the distortion is at most this
    /// — the smallest k found by insertion — or `k` is reached (then
    /// [`crate::Partition::target_met`] is `Some(false)`). Default: none. Range ≥ 0.
    pub max_error: Option<f64>,
    /// Relative distortion target: the fraction of the distortion with one proxy per
    /// connected component (the error of the best single plane of each component) to reach,
    /// as CGAL's `min_error_drop`; scale-free, unlike `max_error`. With both, the smaller
    /// absolute target applies. Default: none. Range [0, 1].
    pub max_relative_error: Option<f64>,
    /// Lloyd iterations run during the error-target search after each insertion. Default
    /// [`DEFAULT_REFINE_ITERATIONS`].
    pub refine_iterations: usize,
    /// Seeding method. Default [`Seeding::Hierarchical`].
    pub seeding: Seeding,
    /// Random seed (used by every seeding method to choose the first face of each component
    /// and by random seeding). Default [`DEFAULT_SEED`].
    pub seed: u64,
    /// Lloyd iterations after seeding (the maximum when `tolerance` is set). Default
    /// [`DEFAULT_ITERATIONS`].
    pub iterations: usize,
    /// How each Lloyd iteration reassigns faces. Default [`Assignment::Flood`] (the paper's).
    pub assignment: Assignment,
    /// Stop early once an iteration lowers the distortion by less than this fraction.
    /// Default: none (run all `iterations`). Range ≥ 0.
    pub tolerance: Option<f64>,
    /// Attempt a teleportation (§3.5) after every this many iterations; 0 = never. Default
    /// [`DEFAULT_TELEPORT_EVERY`].
    pub teleport_every: usize,
    /// Most proxies teleported at once (one flood for all, see
    /// [`crate::Approximator::teleport_batch`]). Default [`DEFAULT_TELEPORT_MAX`] (in
    /// practice: every move that passes the paper's test). Range ≥ 1.
    pub teleport_max: usize,
    /// How a teleportation re-partitions the mesh (in seeding and in the Lloyd loop).
    /// Default [`TeleportFlood::Full`].
    pub teleport_flood: TeleportFlood,
    /// When `k` is below the number of connected components, raise it to that number (and
    /// report it) instead of failing. Default false.
    pub raise_k: bool,
}

impl PartitionOptions {
    /// Whether a distortion target (`max_error` or `max_relative_error`) is set.
    pub fn has_target(&self) -> bool {
        self.max_error.is_some() || self.max_relative_error.is_some()
    }

    /// Checks every value range (not those that depend on the mesh, such as `k` against the
    /// number of faces, which [`crate::partition()`] checks).
    ///
    /// # Errors
    /// [`ApproxError::ZeroK`] for `k = 0`, [`ApproxError::InvalidOption`] naming the first
    /// option out of its range.
    pub fn validate(&self) -> Result<(), ApproxError> {
        if self.k == Some(0) {
            return Err(ApproxError::ZeroK);
        }
        for (name, value) in [("tolerance", self.tolerance), ("max_error", self.max_error)] {
            if let Some(v) = value {
                check_range(name, v, 0.0, f64::INFINITY, "a finite number >= 0")?;
            }
        }
        if let Some(v) = self.max_relative_error {
            check_range("max_relative_error", v, 0.0, 1.0, "a number in [0, 1]")?;
        }
        if self.teleport_max == 0 {
            return Err(ApproxError::InvalidOption {
                name: "teleport_max",
                value: 0.0,
                expected: "an integer >= 1",
            });
        }
        self.model.validate()
    }
}

impl ModelOptions {
    /// Checks the smoothing ranges (weights are checked against the mesh when the
    /// [`crate::Approximator`] is built).
    ///
    /// # Errors
    /// [`ApproxError::InvalidOption`] naming the option out of its range.
    pub fn validate(&self) -> Result<(), ApproxError> {
        if let Some(s) = &self.smoothing {
            if !(s.angle_degrees > 0.0 && s.angle_degrees <= 180.0) {
                return Err(ApproxError::InvalidOption {
                    name: "smooth_angle",
                    value: s.angle_degrees,
                    expected: "a number in (0, 180]",
                });
            }
            if s.max_faces == 0 {
                return Err(ApproxError::InvalidOption {
                    name: "smooth_faces",
                    value: 0.0,
                    expected: "an integer >= 1",
                });
            }
        }
        Ok(())
    }
}

/// `Ok` when `lo <= value <= hi` and `value` is finite.
fn check_range(
    name: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    expected: &'static str,
) -> Result<(), ApproxError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ApproxError::InvalidOption {
            name,
            value,
            expected,
        })
    }
}

impl Default for PartitionOptions {
    fn default() -> Self {
        Self {
            model: ModelOptions::default(),
            k: None,
            max_error: None,
            max_relative_error: None,
            refine_iterations: DEFAULT_REFINE_ITERATIONS,
            seeding: Seeding::default(),
            seed: DEFAULT_SEED,
            iterations: DEFAULT_ITERATIONS,
            assignment: Assignment::Flood,
            tolerance: None,
            teleport_every: DEFAULT_TELEPORT_EVERY,
            teleport_max: DEFAULT_TELEPORT_MAX,
            teleport_flood: TeleportFlood::Full,
            raise_k: false,
        }
    }
}
