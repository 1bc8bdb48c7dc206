//! What the command-line tests share: running the binary, the repository's files, scratch
//! folders, reading JSON and error output. Each test file uses part of it.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `vsamesh` binary under test.
pub const EXE: &str = env!("CARGO_BIN_EXE_vsamesh");

/// The repository root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A mesh shipped in `data/`, as a path.
pub fn data_path(name: &str) -> PathBuf {
    repo().join("data").join(name)
}

/// A mesh shipped in `data/`, as a command-line argument.
pub fn data(name: &str) -> String {
    data_path(name).display().to_string()
}

/// Runs `vsamesh args…` (whatever its exit status).
pub fn vsamesh(args: &[&str]) -> Output {
    Command::new(EXE)
        .args(args)
        .output()
        .expect("the binary runs")
}

/// Runs `vsamesh args…` and asserts that it succeeds.
pub fn vsamesh_ok(args: &[&str]) -> Output {
    let out = vsamesh(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The one JSON object a successful `--json` run prints.
pub fn json_of(out: &Output) -> Value {
    assert!(
        out.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

/// The run's stderr as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A fresh empty folder for one test (named after the test file, the process and `test`).
pub fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "vsamesh-{}-{}-{test}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A path in this test process's shared temporary folder.
pub fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "vsamesh-{}-{}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}
