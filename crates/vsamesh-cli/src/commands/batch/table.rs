//! The results of a batch: the journal (one JSON line per finished mesh, fsync'd: what a
//! resumed run skips) and the CSV table rewritten from it atomically. The same files, line
//! format and columns as the Python `vsamesh.batch` (which also writes Parquet).
//!
//! Journal line: `{"key": absolute input path, "hash": options hash, "row": {column: value}}`.
//! A run killed while appending leaves at most one partial last line, cut off when the journal
//! is reopened. The last line of a key wins.

use crate::report::write_text_atomic;
use crate::CliError;
use serde_json::{json, Map, Value};
use std::collections::HashMap;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::Path;

/// A row of the table: column name → value (`null` where a step did not run).
pub type Row = Map<String, Value>;

/// The journal's file name in the output directory.
pub const JOURNAL: &str = "journal.jsonl";
/// The table's file name in the output directory.
pub const CSV_TABLE: &str = "results.csv";

/// The table's columns, in order (the Python package documents each one).
pub const COLUMNS: [&str; 37] = [
    "path",
    "status",
    "message",
    "output",
    "labels",
    "partition",
    "input_vertices",
    "input_faces",
    "faces",
    "repair_welded_vertices",
    "repair_degenerate_faces",
    "repair_duplicate_faces",
    "repair_flipped_faces",
    "repair_non_orientable_components",
    "repair_nonmanifold_edges_cut",
    "repair_nonmanifold_vertices_split",
    "repair_vertices_added",
    "repair_unreferenced_vertices",
    "k",
    "k_raised_from",
    "error",
    "seeding_error",
    "iterations",
    "output_vertices",
    "output_faces",
    "output_triangles",
    "valid",
    "closed",
    "manifold",
    "hausdorff",
    "hausdorff_relative",
    "load_s",
    "partition_s",
    "meshing_s",
    "hausdorff_s",
    "total_s",
    "peak_memory_mb",
];

/// A row with every column null but `path`.
pub fn empty_row(path: &str) -> Row {
    let mut row: Row = COLUMNS
        .iter()
        .map(|c| (c.to_string(), Value::Null))
        .collect();
    row.insert("path".into(), json!(path));
    row
}

/// The append-only journal of a batch.
pub struct Journal {
    file: File,
    rows: HashMap<(String, String), Row>,
}

fn output_error(path: &Path, e: std::io::Error) -> CliError {
    CliError::Output(format!("{}: {e}", path.display()))
}

impl Journal {
    /// Opens `out_dir`'s journal: read back with `resume` (a partial last line cut off),
    /// else emptied.
    pub fn open(out_dir: &Path, resume: bool) -> Result<Self, CliError> {
        let path = out_dir.join(JOURNAL);
        let mut rows = HashMap::new();
        if resume && path.exists() {
            let data = std::fs::read(&path).map_err(|e| output_error(&path, e))?;
            let end = data.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
            if end < data.len() {
                // a partial last line: the run was killed while appending it
                let f = OpenOptions::new()
                    .write(true)
                    .open(&path)
                    .map_err(|e| output_error(&path, e))?;
                f.set_len(end as u64).map_err(|e| output_error(&path, e))?;
            }
            for line in data[..end].split(|&b| b == b'\n') {
                let Ok(Value::Object(mut entry)) = serde_json::from_slice::<Value>(line) else {
                    continue;
                };
                if let (
                    Some(Value::String(key)),
                    Some(Value::String(hash)),
                    Some(Value::Object(row)),
                ) = (
                    entry.remove("key"),
                    entry.remove("hash"),
                    entry.remove("row"),
                ) {
                    rows.insert((key, hash), row);
                }
            }
        } else {
            std::fs::write(&path, b"").map_err(|e| output_error(&path, e))?;
        }
        let file = OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(|e| output_error(&path, e))?;
        Ok(Self { file, rows })
    }

    /// The row of a mesh finished with these options.
    pub fn finished(&self, key: &str, hash: &str) -> Option<&Row> {
        self.rows.get(&(key.to_string(), hash.to_string()))
    }

    /// Records a finished mesh durably (written and fsync'd before returning).
    pub fn append(&mut self, key: &str, hash: &str, row: Row) -> std::io::Result<()> {
        let line = json!({"key": key, "hash": hash, "row": row});
        self.file.write_all(format!("{line}\n").as_bytes())?;
        self.file.sync_data()?;
        self.rows.insert((key.to_string(), hash.to_string()), row);
        Ok(())
    }
}

fn csv_field(v: &Value) -> String {
    let s = match v {
        Value::Null => return String::new(),
        Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s
    }
}

/// The rows as CSV text with the [`COLUMNS`] header.
pub fn csv_text<'a>(rows: impl IntoIterator<Item = &'a Row>) -> String {
    let mut text = COLUMNS.join(",");
    text.push('\n');
    for row in rows {
        let fields: Vec<String> = COLUMNS
            .iter()
            .map(|c| csv_field(row.get(*c).unwrap_or(&Value::Null)))
            .collect();
        text.push_str(&fields.join(","));
        text.push('\n');
    }
    text
}

/// Writes the CSV table atomically.
pub fn write_csv<'a>(path: &Path, rows: impl IntoIterator<Item = &'a Row>) -> Result<(), CliError> {
    write_text_atomic(path, &csv_text(rows)).map_err(|e| output_error(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn journal_survives_a_partial_last_line() {
        let d = std::env::temp_dir().join(format!("vsamesh-journal-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let mut j = Journal::open(&d, false).unwrap();
        j.append("/a.obj", "h", empty_row("a.obj")).unwrap();
        drop(j);
        let path = d.join(JOURNAL);
        let mut text = std::fs::read_to_string(&path).unwrap();
        text.push_str("{\"key\": \"/b.obj\", \"ha");
        std::fs::write(&path, text).unwrap();
        let mut j = Journal::open(&d, true).unwrap();
        assert!(j.finished("/a.obj", "h").is_some());
        assert!(j.finished("/b.obj", "h").is_none());
        j.append("/b.obj", "h", empty_row("b.obj")).unwrap();
        drop(j);
        let j = Journal::open(&d, true).unwrap();
        assert!(j.finished("/b.obj", "h").is_some());
        assert!(j.finished("/a.obj", "other options").is_none());
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn csv_quotes_what_needs_it() {
        let mut row = empty_row("a, \"b\".obj");
        row.insert("k".into(), json!(3));
        row.insert("valid".into(), json!(true));
        let text = csv_text([&row]);
        let line = text.lines().nth(1).unwrap();
        assert!(line.starts_with("\"a, \"\"b\"\".obj\",,"));
        assert!(line.contains(",3,"));
        assert!(line.contains(",true,"));
    }
}
