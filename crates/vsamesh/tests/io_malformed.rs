//! The malformed-file corpus: each file gives the error variant, and the location, listed in
//! `tests/data/malformed/EXPECTED.tsv` (files made by `generate.py` there).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::collections::BTreeSet;
use std::path::Path;
use vsamesh::mesh::io::{read_mesh, read_mesh_bytes, Format, IoError};

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/malformed");

fn variant(e: &IoError) -> &'static str {
    match e {
        IoError::Io { .. } => "Io",
        IoError::UnknownFormat { .. } => "UnknownFormat",
        IoError::Truncated { .. } => "Truncated",
        IoError::BadNumber { .. } => "BadNumber",
        IoError::Malformed { .. } => "Malformed",
        IoError::CountMismatch { .. } => "CountMismatch",
        IoError::IndexOutOfRange { .. } => "IndexOutOfRange",
        IoError::NonFinite { .. } => "NonFinite",
        IoError::UnsupportedProperty { .. } => "UnsupportedProperty",
        IoError::AbsurdCount { .. } => "AbsurdCount",
        IoError::Empty { .. } => "Empty",
        IoError::Mesh { .. } => "Mesh",
        IoError::InvalidOutput { .. } => "InvalidOutput",
        IoError::IsDirectory { .. } => "IsDirectory",
    }
}

fn expected() -> Vec<(String, String, String)> {
    let text = std::fs::read_to_string(Path::new(DIR).join("EXPECTED.tsv")).unwrap();
    text.lines()
        .skip(1)
        .filter(|l| !l.is_empty())
        .map(|l| {
            let mut c = l.split('\t');
            let f = c.next().unwrap().to_owned();
            let v = c.next().unwrap().to_owned();
            let at = c.next().unwrap_or("").to_owned();
            (f, v, at)
        })
        .collect()
}

#[test]
fn every_malformed_file_gives_its_error() {
    let rows = expected();
    assert!(rows.len() >= 25, "corpus too small: {}", rows.len());
    let mut seen = BTreeSet::new();
    let mut failures = Vec::new();
    for (file, want, at) in &rows {
        let path = Path::new(DIR).join(file);
        let err = match read_mesh(&path) {
            Ok(m) => {
                failures.push(format!("{file}: loaded ({} faces)", m.mesh.num_faces()));
                continue;
            }
            Err(e) => e,
        };
        let msg = err.to_string();
        println!("{msg}");
        if variant(&err) != want {
            failures.push(format!(
                "{file}: expected {want}, got {}: {msg}",
                variant(&err)
            ));
            continue;
        }
        if !err.file().ends_with(file.as_str()) || !msg.contains(file.as_str()) {
            failures.push(format!("{file}: error does not name the file: {msg}"));
        }
        if !at.is_empty() {
            let loc = err.location().map(|l| l.to_string()).unwrap_or_default();
            if !loc.contains(at.as_str()) {
                failures.push(format!("{file}: location {loc:?} lacks {at:?}: {msg}"));
            }
        }
        let ext = Path::new(file)
            .extension()
            .unwrap()
            .to_str()
            .unwrap()
            .to_owned();
        seen.insert((ext, want.clone()));
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));

    // every reader error kind occurs, and each format has its share of kinds
    let kinds: BTreeSet<&str> = seen.iter().map(|(_, v)| v.as_str()).collect();
    for k in [
        "UnknownFormat",
        "Truncated",
        "BadNumber",
        "Malformed",
        "CountMismatch",
        "IndexOutOfRange",
        "NonFinite",
        "UnsupportedProperty",
        "AbsurdCount",
        "Empty",
    ] {
        assert!(kinds.contains(k), "no corpus file gives {k}");
    }
    for ext in ["obj", "off", "ply", "stl"] {
        let n = seen.iter().filter(|(e, _)| e == ext).count();
        assert!(n >= 5, "only {n} error kinds for .{ext}");
    }
}

/// The same bytes, read with every other format forced, must still fail cleanly (or load).
#[test]
fn corpus_never_panics_in_any_reader() {
    for entry in std::fs::read_dir(DIR).unwrap() {
        let path = entry.unwrap().path();
        let bytes = std::fs::read(&path).unwrap();
        for f in [
            None,
            Some(Format::Obj),
            Some(Format::Off),
            Some(Format::Ply),
            Some(Format::Stl),
        ] {
            let _ = read_mesh_bytes(&bytes, f, "corpus");
        }
    }
}

#[test]
fn missing_file_is_an_io_error_naming_it() {
    let err = read_mesh(Path::new("/nonexistent/dir/mesh.obj")).unwrap_err();
    assert!(matches!(err, IoError::Io { .. }));
    assert!(err.to_string().contains("/nonexistent/dir/mesh.obj"));
}

#[test]
fn error_type_stays_small() {
    // keeps `Result<_, IoError>` cheap to return through every parser layer
    assert!(
        std::mem::size_of::<IoError>() <= 128,
        "{}",
        std::mem::size_of::<IoError>()
    );
}
