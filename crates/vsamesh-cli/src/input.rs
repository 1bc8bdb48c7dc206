//! The command line's inputs and per-face files: loading and repairing a mesh with the
//! repair flags, telling point clouds from meshes, weights files in, labels files out (in the
//! input's face order, `-1` for faces repair dropped).

use crate::args::RepairArgs;
use crate::report::write_text_atomic;
use crate::CliError;
use std::io::Read;
use std::path::Path;
use vsamesh::mesh::io::{writable_format, LoadedMesh};
use vsamesh::mesh::per_face::{self, PerFaceError};
use vsamesh::mesh::repair::RepairOptions;
use vsamesh::pipeline::LoadError;
use vsamesh::points::io::is_point_file;
use vsamesh::Partition;

/// A loaded and repaired input (the core's pipeline input).
pub use vsamesh::pipeline::Input;

/// Bytes read from the start of a file to tell a point cloud from a mesh (a PLY header).
const SNIFF_BYTES: u64 = 1 << 20;

/// Whether `path` is a point cloud: a .xyz / .pts file, or a PLY whose header declares no
/// face. Unreadable files are not (the mesh reader then reports why).
pub fn is_point_cloud(path: &Path) -> bool {
    let mut head = Vec::new();
    if let Ok(f) = std::fs::File::open(path) {
        // a read error leaves a prefix the sniffer rejects
        let _ = f.take(SNIFF_BYTES).read_to_end(&mut head);
    }
    is_point_file(path, &head)
}

pub fn repair_options(a: &RepairArgs) -> RepairOptions {
    if a.no_repair {
        return RepairOptions::none();
    }
    let mut repair = RepairOptions::default();
    repair.weld_vertices = !a.no_weld;
    repair.drop_duplicate_faces = !a.keep_duplicates;
    repair.orient = !a.no_orient;
    repair.cut_nonmanifold = !a.keep_nonmanifold;
    repair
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
pub fn load_keeping(
    path: &Path,
    repair_args: &RepairArgs,
) -> Result<(LoadedMesh, Input), CliError> {
    vsamesh::pipeline::load(path, &repair_options(repair_args)).map_err(|e| match e {
        LoadError::Read(e) => {
            // a file that reads as points but holds no face (or is .xyz/.pts text): say why a
            // mesh command cannot use it; other errors (truncated, malformed) are reported as is
            let no_faces = matches!(
                &e,
                vsamesh::mesh::io::IoError::Empty { vertices: 1.., .. }
                    | vsamesh::mesh::io::IoError::UnknownFormat { .. }
            );
            if no_faces && is_point_cloud(path) {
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

/// Reads a weights file ([`vsamesh::mesh::per_face`]: one finite number ≥ 0 per input
/// triangle, in input order); returned per repaired face.
pub fn read_weights(path: &Path, input: &Input) -> Result<Vec<f64>, CliError> {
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
