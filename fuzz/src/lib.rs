//! The checks of vsamesh's fuzz targets, shared with the regression test that replays every
//! crash input kept under `crates/vsamesh/tests/data/fuzz-regressions/` in the normal test
//! suite (`crates/vsamesh/tests/robust_fuzz_regressions.rs` includes this file).
//!
//! Each check panics — which libFuzzer reports as a crash — when vsamesh panics or when a
//! promise of the library is broken: a loaded mesh inconsistent with its report, a partition
//! with NaN, a meshing error other than the documented input limitations, or an invalid
//! meshing of a closed, manifold, consistently oriented repaired input.
#![allow(clippy::panic)]

use vsamesh::mesh::io::{read_mesh_bytes, Format, LoadedMesh};
use vsamesh::mesh::repair::{repair, RepairOptions};
use vsamesh::mesh::stats::MeshInfo;
use vsamesh::meshing::{
    extract_mesh, validate, ChordCriterion, MeshingError, MeshingOptions, OutputKind,
    ValidationReference,
};
use vsamesh::{MetricKind, PartitionOptions, Seeding};

/// With this environment variable set (to anything), [`check_pipeline`] does not require a
/// valid meshing of closed manifold oriented inputs — for hunting panics, NaN and internal
/// errors without stopping at every known meshing defect.
pub const LENIENT_VAR: &str = "VSAMESH_FUZZ_LENIENT";

fn lenient() -> bool {
    static LENIENT: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *LENIENT.get_or_init(|| std::env::var_os(LENIENT_VAR).is_some())
}

/// Pipeline inputs with more triangles than this are only parsed: it keeps an execution in
/// the millisecond range, and large inputs are the shared-mesh sweep's job.
pub const PIPELINE_MAX_FACES: usize = 20_000;

/// Reads `bytes` (as `format`, or sniffed when `None`) and, if that succeeds, checks the
/// result against its own report. Never expected to panic.
pub fn check_parser(bytes: &[u8], format: Option<Format>) -> Option<LoadedMesh> {
    let loaded = read_mesh_bytes(bytes, format, "fuzz").ok()?;
    check_loaded(&loaded);
    Some(loaded)
}

/// The invariants of a [`LoadedMesh`].
pub fn check_loaded(m: &LoadedMesh) {
    let mesh = &m.mesh;
    assert!(mesh.num_faces() > 0, "a loaded mesh has faces");
    assert_eq!(
        m.source_face.len(),
        mesh.num_faces(),
        "one source face per triangle"
    );
    assert!(
        m.source_face.iter().all(|&f| (f as usize) < m.file_faces),
        "source faces index the file's faces"
    );
    assert!(
        m.source_face.windows(2).all(|w| w[0] <= w[1]),
        "source faces in file order"
    );
    assert!(m.skipped_faces <= m.file_faces);
    if let Some(p) = &m.face_proxy {
        assert_eq!(p.len(), m.file_faces, "one proxy id per file face");
    }
    assert!(
        mesh.positions().iter().flatten().all(|c| c.is_finite()),
        "finite coordinates"
    );
    let nv = mesh.num_vertices() as u32;
    assert!(
        mesh.triangles().iter().flatten().all(|&v| v < nv),
        "indices in range"
    );
}

/// The options the pipeline check derives from its two control bytes.
#[derive(Debug, Clone, Copy)]
pub struct PipelineControl {
    /// Requested proxies, 1..=16.
    pub k: usize,
    /// Raise k to the component count instead of failing.
    pub raise_k: bool,
    /// Seeding method.
    pub seeding: Seeding,
    /// Polygons or triangles.
    pub output: OutputKind,
    /// Chord criterion (paper or distance, default thresholds).
    pub chord: ChordCriterion,
    /// Lloyd iterations, 0..=3.
    pub iterations: usize,
}

impl PipelineControl {
    /// Decodes byte 0 (`k = 1 + b0 % 16`) and byte 1 (bit 0 raise k, bits 1–2 seeding, bit 3
    /// triangles, bit 4 distance criterion, bits 5–6 iterations).
    pub fn decode(b0: u8, b1: u8) -> Self {
        Self {
            k: 1 + usize::from(b0 % 16),
            raise_k: b1 & 1 != 0,
            seeding: match (b1 >> 1) & 3 {
                0 | 3 => Seeding::Hierarchical,
                1 => Seeding::Random,
                _ => Seeding::Incremental,
            },
            output: if b1 & 8 != 0 {
                OutputKind::Triangles
            } else {
                OutputKind::Polygons
            },
            chord: if b1 & 16 != 0 {
                ChordCriterion::Distance { threshold: 0.005 }
            } else {
                ChordCriterion::default()
            },
            iterations: usize::from((b1 >> 5) & 3),
        }
    }
}

/// Whether the meshing must produce a valid output for this repaired mesh: closed, manifold,
/// consistently oriented, every face with three distinct vertices — and no zero-area face:
/// zero-area input faces reaching the output is a known meshing defect (pinned by the ignored
/// test `messy_meshes_with_zero_area_faces_mesh_validly` in `robust_props.rs`) that would
/// otherwise stop the fuzzer at its first collinear triangle. Drop that condition once fixed.
pub fn must_mesh_validly(info: &MeshInfo) -> bool {
    info.closed
        && info.is_manifold()
        && info.consistently_oriented
        && info.non_orientable_components == 0
        && info.degenerate_faces == 0
        && info.zero_area_faces == 0
}

/// `[k byte, options byte, file bytes…]` through read (format sniffed) → repair → partition
/// with both metrics → meshing → validation. Panics on any broken promise (see the crate
/// documentation).
pub fn check_pipeline(data: &[u8]) {
    let [b0, b1, file @ ..] = data else { return };
    let control = PipelineControl::decode(*b0, *b1);
    let Some(loaded) = check_parser(file, None) else {
        return;
    };
    if loaded.mesh.num_faces() > PIPELINE_MAX_FACES {
        return;
    }
    let Ok(repaired) = repair(&loaded.mesh, &RepairOptions::default()) else {
        return;
    };
    let mesh = &repaired.mesh;
    assert_eq!(repaired.face_map.len(), mesh.num_faces());
    assert_eq!(repaired.input_face.len(), loaded.mesh.num_faces());
    let info = MeshInfo::compute(mesh);
    assert!(
        info.is_manifold(),
        "repair leaves no non-manifold edge or vertex"
    );
    let strict = must_mesh_validly(&info) && !lenient();
    for metric in [MetricKind::L21, MetricKind::L2] {
        let mut options = PartitionOptions::default();
        options.model.metric = metric;
        options.k = Some(control.k);
        options.raise_k = control.raise_k;
        options.seeding = control.seeding;
        options.iterations = control.iterations;
        options.teleport_every = 2;
        let Ok((partition, _)) = vsamesh::partition(mesh, &options) else {
            continue;
        };
        let k = partition.proxies.len();
        assert_eq!(
            partition.labels.len(),
            mesh.num_faces(),
            "one label per face"
        );
        assert!(partition.labels.iter().all(|&l| (l as usize) < k));
        assert!(!partition.error.is_nan(), "{metric}: NaN distortion");
        for (i, p) in partition.proxies.iter().enumerate() {
            assert!(
                p.center.iter().chain(&p.normal).all(|c| c.is_finite()),
                "{metric}: proxy {i} not finite: {p:?}"
            );
            assert!(!p.error.is_nan(), "{metric}: proxy {i} has a NaN error");
        }
        let mut meshing_options = MeshingOptions::default();
        meshing_options.chord = control.chord;
        meshing_options.output = control.output;
        match extract_mesh(
            mesh,
            &partition.labels,
            &partition.proxies,
            &meshing_options,
        ) {
            Ok(m) => {
                let v = &m.validation;
                assert_eq!(v.ok, v.problems.is_empty(), "{metric}: {:?}", v.problems);
                if strict {
                    assert!(
                        v.ok,
                        "{metric}, k = {k}: invalid meshing of a closed manifold oriented \
                         mesh: {:?}",
                        v.problems
                    );
                    // independently of the meshing's own reference (built from its cut
                    // surface): a closed input gives a closed output with as many components
                    let reference = ValidationReference {
                        boundary_loops: Some(0),
                        components: Some(info.components),
                        ..ValidationReference::default()
                    };
                    let again = validate(&m.mesh, &reference);
                    assert!(
                        again.ok,
                        "{metric}, k = {k}: output fails the validator against the input: {:?}",
                        again.problems
                    );
                }
            }
            Err(MeshingError::ClosedRegion { .. } | MeshingError::NoUsableFace) => {}
            Err(e) => panic!("{metric}, k = {k}: meshing error: {e}"),
        }
    }
}
