//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// The shared test meshes folder: `VSAMESH_MESHES`, or `shared/meshes` beside the repository
/// (CI), or beside the worktree folder (developers' worktrees). `None` (with a note on stderr)
/// when absent, so tests that need it can skip.
pub fn shared_meshes() -> Option<PathBuf> {
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let found = std::env::var_os("VSAMESH_MESHES")
        .map(PathBuf::from)
        .into_iter()
        .chain([
            root.join("../shared/meshes"),
            root.join("../../shared/meshes"),
        ])
        .find(|d| d.join("MANIFEST.tsv").is_file());
    if found.is_none() {
        eprintln!(
            "note: shared meshes not found beside {} (set VSAMESH_MESHES); skipping",
            root.display()
        );
    }
    found
}

/// The mesh files listed in the folder's MANIFEST.tsv (column `file`), in manifest order.
pub fn manifest_files(dir: &std::path::Path) -> Vec<PathBuf> {
    let text = std::fs::read_to_string(dir.join("MANIFEST.tsv")).unwrap_or_default();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap_or("").split('\t').collect();
    let Some(col) = head.iter().position(|h| *h == "file") else {
        return Vec::new();
    };
    lines
        .filter_map(|l| l.split('\t').nth(col))
        .map(|f| dir.join(f))
        .collect()
}
