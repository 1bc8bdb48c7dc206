//! What a batch runs on: the input meshes (from paths, directories and manifest files) and
//! the name of each one's output files. The same rules as the Python `vsamesh.batch`.

use crate::CliError;
use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

/// Mesh file extensions a directory is searched for (case-insensitive).
const MESH_SUFFIXES: [&str; 4] = ["obj", "off", "ply", "stl"];
/// Extensions of manifest files: one mesh path per line (`#` comments), or a CSV/TSV table
/// with a `path` or `file` column; relative entries are relative to the manifest's folder.
const MANIFEST_SUFFIXES: [&str; 5] = ["txt", "lst", "list", "csv", "tsv"];

/// One input mesh of a batch.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Item {
    /// The path as the inputs name it (a directory's files joined to the directory as
    /// given): the table's `path` column and its sort key.
    pub path: String,
    /// The absolute path, which (with the options hash) identifies the journal row.
    pub key: PathBuf,
    /// The output mesh, relative to the output directory (`/`-separated).
    pub output: String,
}

impl Item {
    /// The output name with its extension replaced by `suffix` (e.g. `.labels.txt`).
    pub fn sibling(&self, suffix: &str) -> String {
        match self.output.rfind('.') {
            Some(dot) if !self.output[dot..].contains('/') => {
                format!("{}{suffix}", &self.output[..dot])
            }
            _ => format!("{}{suffix}", self.output),
        }
    }
}

fn extension(p: &Path) -> String {
    p.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}

/// `p` made absolute and lexically normalised (`.` and `..` removed; symlinks kept).
pub fn absolute(p: &Path) -> PathBuf {
    let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            c => out.push(c),
        }
    }
    out
}

fn manifest_entries(manifest: &Path) -> Result<Vec<String>, CliError> {
    let text = std::fs::read_to_string(manifest)
        .map_err(|e| CliError::Input(format!("{}: {e}", manifest.display())))?;
    let lines: Vec<&str> = text
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .collect();
    let Some(head) = lines.first() else {
        return Ok(Vec::new());
    };
    let delimiter = if head.contains('\t') {
        Some('\t')
    } else if head.contains(',') {
        Some(',')
    } else {
        None
    };
    let Some(d) = delimiter else {
        return Ok(lines.iter().map(|l| l.trim().to_string()).collect());
    };
    let columns: Vec<String> = head
        .split(d)
        .map(|c| c.trim().to_ascii_lowercase())
        .collect();
    let Some(col) = ["path", "file"]
        .iter()
        .find_map(|name| columns.iter().position(|c| c == name))
    else {
        return Err(CliError::Input(format!(
            "{}: a table manifest needs a 'path' or 'file' column (its header is {head:?})",
            manifest.display()
        )));
    };
    Ok(lines[1..]
        .iter()
        .filter_map(|l| l.split(d).nth(col))
        .map(|f| f.trim().trim_matches('"').to_string())
        .filter(|f| !f.is_empty())
        .collect())
}

fn walk(dir: &Path, out_dir: &Path, found: &mut Vec<PathBuf>) -> Result<(), CliError> {
    let read =
        std::fs::read_dir(dir).map_err(|e| CliError::Input(format!("{}: {e}", dir.display())))?;
    let mut entries: Vec<PathBuf> = read.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    for p in entries {
        // symlinked folders are not followed (no cycles); symlinked files are
        let is_real_dir = std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_dir());
        if is_real_dir {
            if !absolute(&p).starts_with(out_dir) {
                walk(&p, out_dir, found)?;
            }
        } else if MESH_SUFFIXES.contains(&extension(&p).as_str()) && p.is_file() {
            found.push(p);
        }
    }
    Ok(())
}

fn expand_one(p: &Path, out_dir: &Path, found: &mut Vec<PathBuf>) -> Result<(), CliError> {
    if p.is_dir() {
        walk(p, out_dir, found)
    } else if MANIFEST_SUFFIXES.contains(&extension(p).as_str()) && p.is_file() {
        let base = p.parent().unwrap_or(Path::new(""));
        for entry in manifest_entries(p)? {
            let e = PathBuf::from(entry);
            found.push(if e.is_absolute() { e } else { base.join(e) });
        }
        Ok(())
    } else {
        // a mesh file, or a missing path: its row will say so
        found.push(p.to_path_buf());
        Ok(())
    }
}

fn common_dir(keys: &[PathBuf]) -> PathBuf {
    let mut common: Option<PathBuf> = None;
    for k in keys {
        let parent = k.parent().unwrap_or(k);
        common = Some(match common {
            None => parent.to_path_buf(),
            Some(c) => c
                .components()
                .zip(parent.components())
                .take_while(|(a, b)| a == b)
                .map(|(a, _)| a)
                .collect(),
        });
    }
    common.unwrap_or_default()
}

fn slashed(p: &Path) -> String {
    p.components()
        .map(|c| c.as_os_str().to_string_lossy())
        .collect::<Vec<_>>()
        .join("/")
}

/// The batch's meshes, sorted by `path`, without repeats (by absolute path). Output names are
/// the inputs' paths relative to the deepest folder holding them all, with the extension
/// replaced by `ext`; inputs that would share a name (`a.obj`, `a.off`) keep their extension
/// (`a.obj.ply`).
pub fn expand(inputs: &[PathBuf], out_dir: &Path, ext: &str) -> Result<Vec<Item>, CliError> {
    let out_abs = absolute(out_dir);
    let mut found = Vec::new();
    for p in inputs {
        expand_one(p, &out_abs, &mut found)?;
    }
    let mut by_key: BTreeMap<PathBuf, String> = BTreeMap::new();
    for f in found {
        by_key
            .entry(absolute(&f))
            .or_insert_with(|| f.display().to_string());
    }
    let mut keys: Vec<PathBuf> = by_key.keys().cloned().collect();
    keys.sort_by(|a, b| (&by_key[a], a).cmp(&(&by_key[b], b)));
    let root = common_dir(&keys);
    let rel: Vec<String> = keys
        .iter()
        .map(|k| slashed(k.strip_prefix(&root).unwrap_or(k)))
        .collect();
    let stem_name = |r: &str| match r.rfind('.') {
        Some(dot) if !r[dot..].contains('/') => format!("{}.{ext}", &r[..dot]),
        _ => format!("{r}.{ext}"),
    };
    let mut uses: BTreeMap<String, usize> = BTreeMap::new();
    for r in &rel {
        *uses.entry(stem_name(r)).or_default() += 1;
    }
    Ok(keys
        .into_iter()
        .zip(rel)
        .map(|(key, r)| {
            let name = stem_name(&r);
            let output = if uses[&name] == 1 {
                name
            } else {
                format!("{r}.{ext}")
            };
            Item {
                path: by_key[&key].clone(),
                key,
                output,
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("vsamesh-batch-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(d.join("sub")).unwrap();
        d
    }

    #[test]
    fn directory_manifest_and_name_clashes() {
        let d = temp_dir("inputs");
        for f in ["a.obj", "a.off", "b.STL", "sub/c.ply", "notes.md"] {
            std::fs::write(d.join(f), "").unwrap();
        }
        std::fs::write(d.join("list.txt"), "# meshes\nsub/c.ply\nmissing.obj\n").unwrap();
        std::fs::write(d.join("table.tsv"), "name\tfile\nx\ta.obj\n").unwrap();
        let out = d.join("out");
        std::fs::create_dir_all(&out).unwrap();
        std::fs::write(out.join("old.ply"), "").unwrap();
        let items = expand(
            &[d.clone(), d.join("list.txt"), d.join("table.tsv")],
            &out,
            "ply",
        )
        .unwrap();
        let outputs: Vec<&str> = items.iter().map(|i| i.output.as_str()).collect();
        assert_eq!(
            outputs,
            [
                "a.obj.ply",
                "a.off.ply",
                "b.ply",
                "missing.ply",
                "sub/c.ply"
            ]
        );
        assert_eq!(items[4].sibling(".labels.txt"), "sub/c.labels.txt");
        assert!(items.iter().all(|i| i.key.is_absolute()));
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn table_manifest_without_a_path_column_is_an_error() {
        let d = temp_dir("manifest");
        std::fs::write(d.join("m.csv"), "name,size\na,1\n").unwrap();
        assert!(matches!(
            expand(&[d.join("m.csv")], &d.join("out"), "ply"),
            Err(CliError::Input(m)) if m.contains("'path' or 'file'")
        ));
        let _ = std::fs::remove_dir_all(&d);
    }
}
