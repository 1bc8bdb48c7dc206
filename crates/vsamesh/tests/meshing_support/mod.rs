//! Test-only helpers: the shared meshes and their manifest.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use vsamesh::TriMesh;

/// Directory of the shared meshes: `VSAMESH_MESHES`, or `shared/meshes` beside the repository
/// (CI) or beside the worktree folder (developers' worktrees).
pub fn shared_meshes() -> Option<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    std::env::var_os("VSAMESH_MESHES")
        .map(PathBuf::from)
        .into_iter()
        .chain([
            root.join("../shared/meshes"),
            root.join("../../shared/meshes"),
        ])
        .find(|d| d.join("MANIFEST.tsv").is_file())
}

/// Reads a mesh with the library's reader and drops the faces that repeat a vertex (which the
/// partition refuses); everything else (open, non-manifold, inconsistent) is kept as is.
pub fn load(path: &Path) -> TriMesh {
    let (positions, mut tris) = vsamesh::mesh::io::read_mesh(path)
        .unwrap()
        .mesh
        .into_parts();
    tris.retain(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
    TriMesh::new(positions, tris).unwrap()
}

/// (name, file, closed manifold?) from MANIFEST.tsv.
pub fn manifest(dir: &Path) -> Vec<(String, PathBuf, bool)> {
    let s = std::fs::read_to_string(dir.join("MANIFEST.tsv")).unwrap();
    s.lines()
        .skip(1)
        .filter_map(|l| {
            let c: Vec<&str> = l.split('\t').collect();
            if c.len() < 8 {
                return None;
            }
            let notes = c[7];
            let closed = notes.contains("closed; manifold");
            Some((c[0].to_string(), dir.join(c[1]), closed))
        })
        .collect()
}
