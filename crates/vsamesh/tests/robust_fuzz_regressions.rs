//! Every input the fuzzers found a bug with, replayed through the same check as its fuzz
//! target — in the normal test suite, no nightly toolchain needed.
//!
//! `tests/data/fuzz-regressions/<target>/<name>`: `<target>` is the fuzz target (`obj`, `off`,
//! `ply`, `stl`: the reader with that format forced; `pipeline`: two control bytes then a file,
//! see `fuzz/src/lib.rs`), `<name>` says what the bug was. The checks are `fuzz/src/lib.rs`,
//! included here so that the fuzzers and this test cannot drift apart.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

#[path = "../../../fuzz/src/lib.rs"]
mod checks;

use std::path::PathBuf;
use vsamesh::mesh::io::Format;

fn inputs(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/fuzz-regressions"
    ))
    .join(target);
    let mut out: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file() && p.file_name().is_some_and(|n| n != ".gitkeep"))
        .map(|p| {
            let bytes = std::fs::read(&p).unwrap();
            (p, bytes)
        })
        .collect();
    out.sort();
    out
}

/// Runs `check` on every input of `target`, naming the file of the first failure.
fn replay(target: &str, check: impl Fn(&[u8])) {
    for (path, bytes) in inputs(target) {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if let Err(e) = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| check(&bytes))) {
            let msg = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                .unwrap_or_default();
            panic!("{target}/{name}: {msg}");
        }
    }
}

#[test]
fn obj_regressions() {
    replay("obj", |b| {
        checks::check_parser(b, Some(Format::Obj));
    });
}

#[test]
fn off_regressions() {
    replay("off", |b| {
        checks::check_parser(b, Some(Format::Off));
    });
}

#[test]
fn ply_regressions() {
    replay("ply", |b| {
        checks::check_parser(b, Some(Format::Ply));
    });
}

#[test]
fn stl_regressions() {
    replay("stl", |b| {
        checks::check_parser(b, Some(Format::Stl));
    });
}

#[test]
fn pipeline_regressions() {
    replay("pipeline", checks::check_pipeline);
}

/// The pipeline check itself: a clean closed mesh goes all the way through and validates, and
/// every option byte decodes.
#[test]
fn pipeline_check_accepts_a_clean_cube() {
    let cube = vsamesh::shapes::cube(2);
    let mut file = b"OFF\n".to_vec();
    file.extend(format!("{} {} 0\n", cube.num_vertices(), cube.num_faces()).bytes());
    for p in cube.positions() {
        file.extend(format!("{} {} {}\n", p[0], p[1], p[2]).bytes());
    }
    for t in cube.triangles() {
        file.extend(format!("3 {} {} {}\n", t[0], t[1], t[2]).bytes());
    }
    for b1 in 0..=u8::MAX {
        let mut data = vec![5, b1];
        data.extend_from_slice(&file);
        checks::check_pipeline(&data);
    }
}
