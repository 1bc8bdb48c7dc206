//! OBJ, OFF and PLY writers for [`PolyMesh`], and the proxy colour palette.
//!
//! Positions are written so that our readers get the same `f64` back: shortest round-trip
//! decimal (Rust's `{:?}` formatting) in text, `double` in binary PLY. Files are written to a
//! temporary file in the target's directory (flushed to disk first with
//! [`WriteOptions::sync`]), then renamed over the target, so a reader never sees a half-written
//! file and a failed write leaves the old file intact.

use super::{Encoding, Format, IoError};
use crate::mesh::PolyMesh;
use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Writer options.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WriteOptions {
    /// PLY encoding. Default [`Encoding::BinaryLittleEndian`]; [`Encoding::Ascii`] and
    /// [`Encoding::BinaryBigEndian`] are also written. OBJ and OFF are always text.
    pub ply_encoding: Encoding,
    /// OBJ: start a group `g proxy_<id>` wherever the proxy id changes from one face to the
    /// next (only when the mesh has proxies). Default `true`.
    pub obj_groups: bool,
    /// PLY and OFF: per-face colours from [`proxy_color`] (only when the mesh has proxies).
    /// Default `true`.
    pub colors: bool,
    /// [`write_mesh`]: flush the temporary file to disk (`fsync`) before renaming it over the
    /// target, so that the new file also survives a power loss or OS crash right after the
    /// write. Without it the write is still atomic for every reader and a failed write still
    /// leaves the old file intact; what it costs is a round trip to the disk (≈ 8 ms, a tenth
    /// of a whole 13K-face run, on the benchmark machine). Default `false`.
    pub sync: bool,
}

impl Default for WriteOptions {
    fn default() -> Self {
        Self {
            ply_encoding: Encoding::BinaryLittleEndian,
            obj_groups: true,
            colors: true,
            sync: false,
        }
    }
}

/// A colour for proxy `id`: deterministic, and well spread so that neighbouring ids (which
/// flooding tends to put side by side) differ clearly: hues step by the golden ratio of a turn,
/// and saturation/value cycle through three levels.
pub fn proxy_color(id: u32) -> [u8; 3] {
    let h = (f64::from(id) * 0.618_033_988_749_895).fract() * 6.0;
    let (s, v) = match id % 3 {
        0 => (0.70, 0.95),
        1 => (0.90, 0.75),
        _ => (0.45, 0.90),
    };
    let sector = (h as u32).min(5);
    let f = h - f64::from(sector);
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f)));
    let (r, g, b) = match sector {
        0 => (v, t, p),
        1 => (q, v, p),
        2 => (p, v, t),
        3 => (p, q, v),
        4 => (t, p, v),
        _ => (v, p, q),
    };
    [r, g, b].map(|c| (c * 255.0).round() as u8)
}

/// Writes `mesh` to `path` in the format of its extension (`.obj`, `.off`, `.ply`,
/// case-insensitive), atomically. Returns the format written.
///
/// # Errors
/// [`IoError::UnknownFormat`] for another extension (STL is read-only),
/// [`IoError::InvalidOutput`] for an inconsistent mesh (nothing is written), [`IoError::Io`]
/// when the file cannot be created, written or renamed (the temporary file is removed).
pub fn write_mesh(path: &Path, mesh: &PolyMesh, options: &WriteOptions) -> Result<Format, IoError> {
    let file = path.display().to_string();
    let format = match Format::from_path(path) {
        Some(f @ (Format::Obj | Format::Off | Format::Ply)) => f,
        _ => {
            return Err(IoError::UnknownFormat {
                file,
                detail: "can write .obj, .off and .ply".into(),
            })
        }
    };
    check(mesh, &file)?;
    let io_err = |source| IoError::Io {
        file: file.clone(),
        source,
    };
    let tmp = temp_path(path);
    let result = (|| {
        let f = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(io_err)?;
        let mut w = BufWriter::new(f);
        encode(&mut w, mesh, format, options).map_err(io_err)?;
        let f: File = w.into_inner().map_err(|e| io_err(e.into_error()))?;
        if options.sync {
            f.sync_all().map_err(io_err)?;
        }
        drop(f);
        fs::rename(&tmp, path).map_err(io_err)
    })();
    if result.is_err() {
        // best effort: the error being reported is the one that matters
        let _ = fs::remove_file(&tmp);
    }
    result.map(|()| format)
}

/// Writes `mesh` in `format` (OBJ, OFF or PLY) to any writer (no atomicity: that is the
/// caller's business).
///
/// # Errors
/// As [`write_mesh`], with `"<writer>"` as the file name.
pub fn write_mesh_to(
    writer: &mut dyn Write,
    mesh: &PolyMesh,
    format: Format,
    options: &WriteOptions,
) -> Result<(), IoError> {
    let file = "<writer>";
    if format == Format::Stl {
        return Err(IoError::UnknownFormat {
            file: file.into(),
            detail: "can write .obj, .off and .ply".into(),
        });
    }
    check(mesh, file)?;
    encode(writer, mesh, format, options).map_err(|source| IoError::Io {
        file: file.into(),
        source,
    })
}

/// `.<name>.<pid>.<n>.tmp` beside `path`.
fn temp_path(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.{n}.tmp", std::process::id()))
}

/// Consistency of a mesh about to be written, so that the encoders can index freely.
fn check(mesh: &PolyMesh, file: &str) -> Result<(), IoError> {
    let bad = |detail: String| {
        Err(IoError::InvalidOutput {
            file: file.into(),
            detail,
        })
    };
    let nv = mesh.positions.len();
    if nv > i32::MAX as usize {
        return bad(format!(
            "{nv} vertices exceed the 32-bit signed indices of PLY"
        ));
    }
    if mesh.offsets.first() != Some(&0)
        || mesh.offsets.last().map(|&o| o as usize) != Some(mesh.indices.len())
        || mesh.offsets.windows(2).any(|w| w[0] > w[1])
    {
        return bad("face offsets must rise from 0 to the number of indices".into());
    }
    if let Some(&i) = mesh.indices.iter().find(|&&i| i as usize >= nv) {
        return bad(format!("vertex index {i} out of range ({nv} vertices)"));
    }
    if let Some(v) = mesh
        .positions
        .iter()
        .position(|p| p.iter().any(|c| !c.is_finite()))
    {
        return bad(format!("vertex {v} has a non-finite coordinate"));
    }
    if let Some(proxy) = &mesh.face_proxy {
        if proxy.len() != mesh.num_faces() {
            return bad(format!(
                "{} proxy ids for {} faces",
                proxy.len(),
                mesh.num_faces()
            ));
        }
        if let Some(&p) = proxy.iter().find(|&&p| p > i32::MAX as u32) {
            return bad(format!("proxy id {p} exceeds the PLY `int` range"));
        }
    }
    Ok(())
}

fn encode(
    w: &mut dyn Write,
    mesh: &PolyMesh,
    format: Format,
    options: &WriteOptions,
) -> std::io::Result<()> {
    match format {
        Format::Obj => write_obj(w, mesh, options),
        Format::Off => write_off(w, mesh, options),
        Format::Ply | Format::Stl => write_ply(w, mesh, options),
    }
}

fn write_obj(w: &mut dyn Write, mesh: &PolyMesh, options: &WriteOptions) -> std::io::Result<()> {
    writeln!(
        w,
        "# vsamesh: {} vertices, {} faces",
        mesh.positions.len(),
        mesh.num_faces()
    )?;
    for p in &mesh.positions {
        writeln!(w, "v {:?} {:?} {:?}", p[0], p[1], p[2])?;
    }
    let groups = mesh.face_proxy.as_deref().filter(|_| options.obj_groups);
    let mut current = None;
    for (i, face) in mesh.faces().enumerate() {
        if let Some(proxy) = groups {
            if current != Some(proxy[i]) {
                current = Some(proxy[i]);
                writeln!(w, "g proxy_{}", proxy[i])?;
            }
        }
        w.write_all(b"f")?;
        for &v in face {
            write!(w, " {}", u64::from(v) + 1)?;
        }
        w.write_all(b"\n")?;
    }
    Ok(())
}

fn write_off(w: &mut dyn Write, mesh: &PolyMesh, options: &WriteOptions) -> std::io::Result<()> {
    writeln!(w, "OFF\n{} {} 0", mesh.positions.len(), mesh.num_faces())?;
    for p in &mesh.positions {
        writeln!(w, "{:?} {:?} {:?}", p[0], p[1], p[2])?;
    }
    let colors = mesh.face_proxy.as_deref().filter(|_| options.colors);
    for (i, face) in mesh.faces().enumerate() {
        write!(w, "{}", face.len())?;
        for &v in face {
            write!(w, " {v}")?;
        }
        if let Some(proxy) = colors {
            let [r, g, b] = proxy_color(proxy[i]);
            write!(w, " {r} {g} {b}")?;
        }
        w.write_all(b"\n")?;
    }
    Ok(())
}

fn write_ply(w: &mut dyn Write, mesh: &PolyMesh, options: &WriteOptions) -> std::io::Result<()> {
    let enc = options.ply_encoding;
    let wide = mesh.faces().any(|f| f.len() > 255);
    let proxy = mesh.face_proxy.as_deref();
    let colors = proxy.filter(|_| options.colors);
    let format = match enc {
        Encoding::Ascii => "ascii",
        Encoding::BinaryLittleEndian => "binary_little_endian",
        Encoding::BinaryBigEndian => "binary_big_endian",
    };
    write!(
        w,
        "ply\nformat {format} 1.0\ncomment written by vsamesh\n\
         element vertex {}\nproperty double x\nproperty double y\nproperty double z\n\
         element face {}\nproperty list {} int vertex_indices\n",
        mesh.positions.len(),
        mesh.num_faces(),
        if wide { "uint" } else { "uchar" }
    )?;
    if proxy.is_some() {
        w.write_all(b"property int proxy\n")?;
    }
    if colors.is_some() {
        w.write_all(b"property uchar red\nproperty uchar green\nproperty uchar blue\n")?;
    }
    w.write_all(b"end_header\n")?;
    let big = enc == Encoding::BinaryBigEndian;
    let f64b = |v: f64| {
        if big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    };
    let i32b = |v: i32| {
        if big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    };
    for p in &mesh.positions {
        if enc == Encoding::Ascii {
            writeln!(w, "{:?} {:?} {:?}", p[0], p[1], p[2])?;
        } else {
            for c in p {
                w.write_all(&f64b(*c))?;
            }
        }
    }
    for (i, face) in mesh.faces().enumerate() {
        // `check` bounds indices by i32::MAX vertices and proxies by i32::MAX
        let pid = proxy.map(|p| p[i] as i32);
        let rgb = colors.map(|p| proxy_color(p[i]));
        if enc == Encoding::Ascii {
            write!(w, "{}", face.len())?;
            for &v in face {
                write!(w, " {v}")?;
            }
            if let Some(pid) = pid {
                write!(w, " {pid}")?;
            }
            if let Some([r, g, b]) = rgb {
                write!(w, " {r} {g} {b}")?;
            }
            w.write_all(b"\n")?;
        } else {
            if wide {
                let n = face.len() as u32;
                w.write_all(&if big {
                    n.to_be_bytes()
                } else {
                    n.to_le_bytes()
                })?;
            } else {
                w.write_all(&[face.len() as u8])?;
            }
            for &v in face {
                w.write_all(&i32b(v as i32))?;
            }
            if let Some(pid) = pid {
                w.write_all(&i32b(pid))?;
            }
            if let Some(rgb) = rgb {
                w.write_all(&rgb)?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proxy_colors_are_deterministic_and_distinct() {
        assert_eq!(proxy_color(7), proxy_color(7));
        let colors: Vec<_> = (0..64).map(proxy_color).collect();
        for i in 0..colors.len() {
            for j in 0..i {
                let d: i32 = (0..3)
                    .map(|c| (i32::from(colors[i][c]) - i32::from(colors[j][c])).abs())
                    .sum();
                assert!(
                    d > 12,
                    "colours {j} and {i} too close: {:?} {:?}",
                    colors[j],
                    colors[i]
                );
            }
        }
    }
}
