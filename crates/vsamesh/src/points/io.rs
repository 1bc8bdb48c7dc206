//! Point files: PLY without faces (ASCII or binary, the mesh reader of [`crate::mesh::io`] with
//! per-vertex normals and colours), and XYZ / PTS text; the labelled PLY writer.
//!
//! # XYZ and PTS text
//! One point per line, values separated by spaces, tabs, commas or semicolons; blank lines and
//! comment lines (starting with `#` or `//`) are skipped. A first line holding a single
//! integer is a point count (the PTS header) and must match the number of points. Every line
//! has the same number of values, read by that number:
//!
//! | values | meaning |
//! | --- | --- |
//! | 3 | `x y z` |
//! | 4 | `x y z intensity` (intensity ignored) |
//! | 6 | `x y z nx ny nz` when every row's last three values are a unit vector (to 1 %), else `x y z r g b` when they are all in 0..=255, else an error |
//! | 7 | `x y z intensity r g b` (the Leica PTS layout) |
//! | 9 | `x y z nx ny nz r g b` |
//!
//! Colours are 0..=255 (rounded and clamped). Non-finite values are errors naming the line.
//!
//! # The PLY writer
//! [`write_points_ply`]: binary little-endian, `vertex` with `double x y z`, `float nx ny nz`,
//! `int proxy` and `uchar red green blue` (the proxy's colour, [`crate::mesh::io::proxy_color`]),
//! no faces — read as a point cloud by trimesh, Open3D and vsamesh itself.

use super::PointCloud;
use crate::geometry::Vec3;
use crate::mesh::io::text::{self, Lines, NumError};
use crate::mesh::io::{ply, proxy_color, write, Encoding, IoError, Location};
use crate::mesh::MAX_ELEMENTS;
use std::io::Write;
use std::path::Path;

/// A point file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PointFormat {
    /// Stanford PLY with vertices and no faces.
    Ply,
    /// Text, one point per line (`.xyz`, `.txt`, `.csv`).
    Xyz,
    /// Text with an optional point-count first line (`.pts`).
    Pts,
}

impl PointFormat {
    /// The format named by a path's extension (`ply`, `xyz`, `pts`, `txt`, `csv`,
    /// case-insensitive).
    pub fn from_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "ply" => Some(Self::Ply),
            "xyz" | "txt" | "csv" => Some(Self::Xyz),
            "pts" => Some(Self::Pts),
            _ => None,
        }
    }

    /// Canonical lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ply => "ply",
            Self::Xyz => "xyz",
            Self::Pts => "pts",
        }
    }
}

/// A point cloud read from a file.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedPoints {
    /// The points, with the file's normals and colours when it has them.
    pub cloud: PointCloud,
    /// The format read.
    pub format: PointFormat,
    /// The encoding (PLY; text formats are ASCII).
    pub encoding: Encoding,
}

/// Whether the file at `path` with content `bytes` is a point cloud rather than a mesh: a
/// `.xyz` / `.pts` extension, or a PLY (by extension or content) whose header declares no
/// face. The front ends call it to choose between [`read_points_bytes`] and the mesh reader.
pub fn is_point_file(path: &Path, bytes: &[u8]) -> bool {
    match PointFormat::from_path(path) {
        Some(PointFormat::Xyz | PointFormat::Pts) => true,
        _ => {
            let b = text::strip_bom(bytes);
            (b.starts_with(b"ply\n") || b.starts_with(b"ply\r\n"))
                && ply::declares_no_faces(b) == Some(true)
        }
    }
}

/// Reads a point file, its format from the extension (PLY when unknown).
///
/// # Errors
/// [`IoError`]: unreadable file, malformed or truncated data, non-finite values, no points.
pub fn read_points(path: &Path) -> Result<LoadedPoints, IoError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| IoError::Io {
        file: file.clone(),
        source,
    })?;
    read_points_bytes(&bytes, PointFormat::from_path(path), &file)
}

/// Reads a point cloud from memory; `format` `None` means PLY when the content starts with
/// `ply`, else XYZ text. `name` names the data in errors.
///
/// # Errors
/// As [`read_points`].
pub fn read_points_bytes(
    bytes: &[u8],
    format: Option<PointFormat>,
    name: &str,
) -> Result<LoadedPoints, IoError> {
    let format = format.unwrap_or_else(|| {
        if text::strip_bom(bytes).starts_with(b"ply") {
            PointFormat::Ply
        } else {
            PointFormat::Xyz
        }
    });
    let (positions, normals, colors, encoding) = match format {
        PointFormat::Ply => {
            let raw = ply::read_with(text::strip_bom(bytes), name, true)?;
            (raw.positions, raw.normals, raw.colors, raw.encoding)
        }
        PointFormat::Xyz | PointFormat::Pts => {
            let (p, n, c) = read_text(bytes, name)?;
            (p, n, c, Encoding::Ascii)
        }
    };
    if positions.is_empty() {
        return Err(IoError::Malformed {
            file: name.to_owned(),
            at: Location::default(),
            detail: "empty point cloud: the file holds no point".into(),
        });
    }
    let cloud = PointCloud::new(positions, normals)
        .and_then(|c| c.with_colors(colors))
        .map_err(|e| IoError::Malformed {
            file: name.to_owned(),
            at: Location::default(),
            detail: e.to_string(),
        })?;
    Ok(LoadedPoints {
        cloud,
        format,
        encoding,
    })
}

type TextPoints = (Vec<Vec3>, Option<Vec<Vec3>>, Option<Vec<[u8; 3]>>);

/// Splits a text line into values: whitespace, commas and semicolons separate.
fn values(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|&b| text::is_space(b) || b == b',' || b == b';')
        .filter(|t| !t.is_empty())
}

/// Whether a text line is a comment.
fn is_comment(line: &[u8]) -> bool {
    let t = line.trim_ascii_start();
    t.starts_with(b"#") || t.starts_with(b"//")
}

fn read_text(bytes: &[u8], name: &str) -> Result<TextPoints, IoError> {
    let file = || name.to_owned();
    let bytes = text::strip_bom(bytes);
    let mut lines = Lines::new(bytes);
    let mut columns = None;
    let mut declared: Option<(usize, u64)> = None;
    let mut data: Vec<f64> = Vec::new();
    let mut first = true;
    for (no, line) in lines.by_ref() {
        if is_comment(line) {
            continue;
        }
        let toks: Vec<&[u8]> = values(line).collect();
        if toks.is_empty() {
            continue;
        }
        if first {
            first = false;
            if toks.len() == 1 {
                if let Some(n) = text::parse_u64(toks[0]) {
                    declared = Some((no, n));
                    if n > MAX_ELEMENTS as u64 {
                        return Err(IoError::AbsurdCount {
                            file: file(),
                            at: Location::line(no),
                            what: "points",
                            count: n,
                            max: MAX_ELEMENTS as u64,
                        });
                    }
                    continue;
                }
            }
        }
        let n = *columns.get_or_insert(toks.len());
        if !matches!(n, 3 | 4 | 6 | 7 | 9) {
            return Err(IoError::Malformed {
                file: file(),
                at: Location::line(no),
                detail: format!(
                    "{n} values on a line: expected 3 (x y z), 4 (x y z i), 6 (x y z nx ny nz or \
                     x y z r g b), 7 (x y z i r g b) or 9 (x y z nx ny nz r g b)"
                ),
            });
        }
        if toks.len() != n {
            return Err(IoError::CountMismatch {
                file: file(),
                at: Location::line(no),
                detail: format!("{} values, the first point has {n}", toks.len()),
            });
        }
        for tok in toks {
            let v = match text::parse_f64(tok) {
                Ok(v) => v,
                Err(NumError::NonFinite(value)) => {
                    return Err(IoError::NonFinite {
                        file: file(),
                        at: Location::line(no),
                        value,
                    })
                }
                Err(NumError::Bad) => {
                    return Err(IoError::BadNumber {
                        file: file(),
                        at: Location::line(no),
                        token: text::show(tok),
                        expected: "a number",
                    })
                }
            };
            data.push(v);
        }
        if data.len() / n > MAX_ELEMENTS {
            return Err(IoError::AbsurdCount {
                file: file(),
                at: Location::line(no),
                what: "points",
                count: (data.len() / n) as u64,
                max: MAX_ELEMENTS as u64,
            });
        }
    }
    let Some(n) = columns else {
        return Ok((Vec::new(), None, None));
    };
    let rows: Vec<&[f64]> = data.chunks_exact(n).collect();
    if let Some((line, count)) = declared {
        if count != rows.len() as u64 {
            return Err(IoError::CountMismatch {
                file: file(),
                at: Location::line(line),
                detail: format!(
                    "the first line declares {count} points, the file holds {}",
                    rows.len()
                ),
            });
        }
    }
    let positions = rows.iter().map(|r| [r[0], r[1], r[2]]).collect();
    let unit = |r: &[f64], at: usize| {
        let l = (r[at] * r[at] + r[at + 1] * r[at + 1] + r[at + 2] * r[at + 2]).sqrt();
        (l - 1.0).abs() <= 0.01
    };
    let byte_range = |r: &[f64], at: usize| r[at..at + 3].iter().all(|v| (0.0..=255.0).contains(v));
    let color = |r: &[f64], at: usize| {
        [r[at], r[at + 1], r[at + 2]].map(|v| v.round().clamp(0.0, 255.0) as u8)
    };
    let (normals, colors) = match n {
        6 if rows.iter().all(|r| unit(r, 3)) => (
            Some(rows.iter().map(|r| [r[3], r[4], r[5]]).collect()),
            None,
        ),
        6 if rows.iter().all(|r| byte_range(r, 3)) => {
            (None, Some(rows.iter().map(|r| color(r, 3)).collect()))
        }
        6 => {
            return Err(IoError::Malformed {
                file: file(),
                at: Location::default(),
                detail: "6 values per point, but the last three are neither unit normals nor \
                         colours in 0..=255"
                    .into(),
            })
        }
        7 => (None, Some(rows.iter().map(|r| color(r, 4)).collect())),
        9 => (
            Some(rows.iter().map(|r| [r[3], r[4], r[5]]).collect()),
            Some(rows.iter().map(|r| color(r, 6)).collect()),
        ),
        _ => (None, None),
    };
    Ok((positions, normals, colors))
}

/// Writes a labelled point cloud as binary little-endian PLY, atomically: `#P` positions,
/// optional `#P` unit normals, `#P` labels (`-1` for none: grey). See the module doc for the
/// properties.
///
/// # Errors
/// [`IoError::InvalidOutput`] when the arrays' lengths differ or a value is not finite
/// (nothing is written), [`IoError::Io`] when the file cannot be written.
pub fn write_points_ply(
    path: &Path,
    positions: &[Vec3],
    normals: Option<&[Vec3]>,
    labels: &[i64],
) -> Result<(), IoError> {
    let file = path.display().to_string();
    let invalid = |detail: String| IoError::InvalidOutput {
        file: file.clone(),
        detail,
    };
    if labels.len() != positions.len() || normals.is_some_and(|n| n.len() != positions.len()) {
        return Err(invalid(format!(
            "{} positions, {} labels, {} normals",
            positions.len(),
            labels.len(),
            normals.map_or(0, |n| n.len())
        )));
    }
    if let Some(i) = positions
        .iter()
        .chain(normals.unwrap_or_default())
        .position(|p| !p.iter().all(|v| v.is_finite()))
    {
        return Err(invalid(format!(
            "non-finite value in point {}",
            i % positions.len().max(1)
        )));
    }
    if let Some(l) = labels.iter().find(|&&l| l < -1 || l > i64::from(i32::MAX)) {
        return Err(invalid(format!("label {l} out of range -1..2^31")));
    }
    write::write_atomic(path, false, &mut |w| {
        encode_points_ply(w, positions, normals, labels)
    })
}

fn encode_points_ply(
    w: &mut dyn Write,
    positions: &[Vec3],
    normals: Option<&[Vec3]>,
    labels: &[i64],
) -> std::io::Result<()> {
    let mut header = format!(
        "ply\nformat binary_little_endian 1.0\ncomment written by vsamesh: a point cloud \
         partitioned into planar proxies\nelement vertex {}\nproperty double x\nproperty double \
         y\nproperty double z\n",
        positions.len()
    );
    if normals.is_some() {
        header.push_str("property float nx\nproperty float ny\nproperty float nz\n");
    }
    header.push_str(
        "property int proxy\nproperty uchar red\nproperty uchar green\nproperty uchar \
         blue\nend_header\n",
    );
    w.write_all(header.as_bytes())?;
    let mut rec = Vec::with_capacity(64);
    for (i, p) in positions.iter().enumerate() {
        rec.clear();
        for v in p {
            rec.extend_from_slice(&v.to_le_bytes());
        }
        if let Some(n) = normals {
            for v in n[i] {
                rec.extend_from_slice(&(v as f32).to_le_bytes());
            }
        }
        let l = labels[i];
        rec.extend_from_slice(&(l as i32).to_le_bytes());
        let c = if l < 0 {
            [128, 128, 128]
        } else {
            proxy_color(l as u32)
        };
        rec.extend_from_slice(&c);
        w.write_all(&rec)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str, format: PointFormat) -> Result<LoadedPoints, IoError> {
        read_points_bytes(text.as_bytes(), Some(format), "t")
    }

    #[test]
    fn xyz_columns_comments_and_separators() {
        let p = read(
            "# a comment\n// another\n\n0 0 0\n1,0,0\n0;1;0\n\t0 0 1 \n",
            PointFormat::Xyz,
        )
        .unwrap();
        assert_eq!(p.cloud.len(), 4);
        assert!(p.cloud.normals().is_none() && p.cloud.colors().is_none());
        let p = read("0 0 0 0 0 1\n1 0 0 0 1 0\n0 1 0 1 0 0\n", PointFormat::Xyz).unwrap();
        assert_eq!(p.cloud.normals().unwrap()[1], [0.0, 1.0, 0.0]);
        let p = read(
            "0 0 0 255 0 0\n1 0 0 0 12 0\n0 1 0 1 1 1\n",
            PointFormat::Xyz,
        )
        .unwrap();
        assert!(p.cloud.normals().is_none());
        assert_eq!(p.cloud.colors().unwrap()[1], [0, 12, 0]);
        let p = read(
            "3\n0 0 0 7 1 2 3\n1 0 0 7 1 2 3\n0 1 0 7 1 2 3\n",
            PointFormat::Pts,
        )
        .unwrap();
        assert_eq!(p.cloud.colors().unwrap()[0], [1, 2, 3]);
    }

    #[test]
    fn text_errors_name_the_problem_and_line() {
        let e = |t: &str| read(t, PointFormat::Xyz).unwrap_err().to_string();
        assert!(
            e("0 0 0\n1 nan 0\n").contains("line 2: non-finite"),
            "{}",
            e("0 0 0\n1 nan 0\n")
        );
        assert!(e("0 0 0\n1 x 0\n").contains("malformed number \"x\""));
        assert!(e("0 0 0\n1 0\n").contains("line 2: wrong count"));
        assert!(e("0 0\n").contains("2 values on a line"));
        assert!(e("# nothing\n\n").contains("empty"));
        assert!(e("0 0 0 5 5 5\n1 0 0 300 0 0\n").contains("neither unit normals"));
        let pts = read("4\n0 0 0\n1 0 0\n", PointFormat::Pts)
            .unwrap_err()
            .to_string();
        assert!(pts.contains("declares 4 points, the file holds 2"), "{pts}");
    }

    #[test]
    fn ply_points_with_normals_and_colours_ascii_and_binary_roundtrip() {
        let ascii = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                     property float z\nproperty float nx\nproperty float ny\nproperty float nz\n\
                     property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n\
                     0 0 0 0 0 1 10 20 30\n1 0 0 0 0 1 1 2 3\n0 1 0 0 0 -1 4 5 6\n";
        let p = read(ascii, PointFormat::Ply).unwrap();
        assert_eq!(p.cloud.len(), 3);
        assert_eq!(p.cloud.normals().unwrap()[2], [0.0, 0.0, -1.0]);
        assert_eq!(p.cloud.colors().unwrap()[0], [10, 20, 30]);
        // the writer's output reads back (labels are not read; positions bit-exact)
        let dir = std::env::temp_dir().join(format!("vsamesh-points-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.ply");
        let pos = p.cloud.positions();
        write_points_ply(&path, pos, p.cloud.normals(), &[0, 1, -1]).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert!(is_point_file(Path::new("x.bin"), &bytes));
        let q = read_points(&path).unwrap();
        assert_eq!(q.cloud.positions(), pos);
        assert_eq!(q.encoding, Encoding::BinaryLittleEndian);
        assert_eq!(q.cloud.colors().unwrap()[2], [128, 128, 128]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_ply_with_faces_is_not_a_point_file() {
        let mesh = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                    property float z\nelement face 1\nproperty list uchar int vertex_indices\n\
                    end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
        assert!(!is_point_file(Path::new("m.ply"), mesh.as_bytes()));
        let empty_faces = mesh
            .replace("element face 1", "element face 0")
            .replace("3 0 1 2\n", "");
        assert!(is_point_file(Path::new("m.ply"), empty_faces.as_bytes()));
        assert!(is_point_file(Path::new("m.XYZ"), b""));
    }

    #[test]
    fn truncated_binary_ply_is_an_error() {
        let dir = std::env::temp_dir().join(format!("vsamesh-points-t-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.ply");
        let pos = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        write_points_ply(&path, &pos, None, &[0, 0, 0]).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let cut = &bytes[..bytes.len() - 5];
        let e = read_points_bytes(cut, Some(PointFormat::Ply), "cut.ply").unwrap_err();
        assert!(matches!(e, IoError::Truncated { .. }), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
