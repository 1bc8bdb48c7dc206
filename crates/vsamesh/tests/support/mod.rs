//! What the integration tests share: the shared meshes and their manifest, loading, and the
//! partition invariants several suites check. Each test file uses part of it.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};
use vsamesh::mesh::topology::{Topology, NO_FACE};
use vsamesh::TriMesh;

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

/// One row of MANIFEST.tsv.
#[derive(Debug, Clone)]
pub struct Entry {
    /// Column `name`.
    pub name: String,
    /// Column `file`.
    pub file: String,
    /// The file's path in the folder.
    pub path: PathBuf,
    /// Column `vertices` (as the file stores them).
    pub vertices: usize,
    /// Column `faces` (as the file stores them).
    pub faces: usize,
    /// Column `notes`: sizes and defects in words.
    pub notes: String,
}

impl Entry {
    /// Whether the notes say the mesh is closed and manifold.
    pub fn closed_manifold(&self) -> bool {
        self.notes.contains("closed; manifold")
    }
}

/// The rows of the folder's MANIFEST.tsv, in manifest order (columns found by name).
pub fn manifest(dir: &Path) -> Vec<Entry> {
    let text = std::fs::read_to_string(dir.join("MANIFEST.tsv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split('\t').collect();
    let col = |name: &str| {
        head.iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("MANIFEST.tsv has no column {name}"))
    };
    let (name, file, v, f, notes) = (
        col("name"),
        col("file"),
        col("vertices"),
        col("faces"),
        col("notes"),
    );
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let c: Vec<&str> = l.split('\t').collect();
            Entry {
                name: c[name].to_owned(),
                file: c[file].to_owned(),
                path: dir.join(c[file]),
                vertices: c[v].parse().unwrap(),
                faces: c[f].parse().unwrap(),
                notes: c[notes].to_owned(),
            }
        })
        .collect()
}

/// The mesh files listed in the folder's MANIFEST.tsv, in manifest order.
pub fn manifest_files(dir: &Path) -> Vec<PathBuf> {
    manifest(dir).into_iter().map(|e| e.path).collect()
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

/// Whether every label in `0..k` has faces and they are edge-connected (through `topo`).
pub fn regions_connected(topo: &Topology, labels: &[u32], k: usize) -> bool {
    let mut count = vec![0usize; k];
    for &l in labels {
        if l as usize >= k {
            return false;
        }
        count[l as usize] += 1;
    }
    // per label, the faces reachable from its first face inside the label
    let mut seen = vec![false; labels.len()];
    let mut done = vec![false; k];
    let mut stack = Vec::new();
    for f in 0..labels.len() {
        let l = labels[f] as usize;
        if done[l] {
            continue;
        }
        done[l] = true;
        let mut reached = 0;
        seen[f] = true;
        stack.push(f);
        while let Some(g) = stack.pop() {
            reached += 1;
            for &h in &topo.neighbors[g] {
                if h != NO_FACE && !seen[h as usize] && labels[h as usize] as usize == l {
                    seen[h as usize] = true;
                    stack.push(h as usize);
                }
            }
        }
        if reached != count[l] {
            return false;
        }
    }
    done.iter().all(|&d| d)
}
