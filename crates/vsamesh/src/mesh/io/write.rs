//! OBJ, OFF, PLY and glTF 2.0 binary (`.glb`) writers for [`PolyMesh`], and the proxy colour
//! palette.
//!
//! Positions are written so that our readers get the same `f64` back: shortest round-trip
//! decimal (Rust's `{:?}` formatting) in text, `double` in binary PLY (glTF stores `float`).
//!
//! What other readers need decides two things. Binary PLY readers such as trimesh's assume one
//! list size for all faces, so by default ([`FaceOutput::Auto`]) a PLY whose faces are not all
//! of one size is written as triangles, each with an `int polygon` property naming the face it
//! comes from. glTF has triangles only, and attributes per vertex only: a `.glb` gets the faces
//! triangulated and, with proxies, its vertices duplicated per proxy, so that the `_PROXY`
//! (float) and `COLOR_0` attributes are constant on every face; it has no normals (viewers shade
//! it flat, as the glTF specification requires). Files are written to a
//! temporary file in the target's directory (flushed to disk first with
//! [`WriteOptions::sync`]), then renamed over the target, so a reader never sees a half-written
//! file and a failed write leaves the old file intact.

use super::polygon::Triangulator;
use super::{Encoding, Format, IoError};
use crate::mesh::PolyMesh;
use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Whether faces are written as they are or as triangles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum FaceOutput {
    /// Polygons in OBJ and OFF; in PLY too when all faces have the same size, triangles (with
    /// an `int polygon` face property) otherwise, since binary-PLY readers such as trimesh's
    /// assume one list size; triangles in glTF. The default.
    #[default]
    Auto,
    /// The faces as they are (glTF: triangulated anyway).
    Polygons,
    /// Every face triangulated (a fan when convex, ear clipping otherwise), PLY with the `int
    /// polygon` property.
    Triangles,
}

/// Writer options.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub struct WriteOptions {
    /// Polygons or triangles (see [`FaceOutput`]). Default [`FaceOutput::Auto`].
    pub faces: FaceOutput,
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
            faces: FaceOutput::Auto,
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

/// Writes `mesh` to `path` in the format of its extension (`.obj`, `.off`, `.ply`, `.glb`,
/// case-insensitive), atomically. Returns the format written.
///
/// # Errors
/// [`IoError::IsDirectory`] for a directory, [`IoError::UnknownFormat`] for another extension
/// (STL is read-only),
/// [`IoError::InvalidOutput`] for an inconsistent mesh (nothing is written), [`IoError::Io`]
/// when the file cannot be created, written or renamed (the temporary file is removed).
pub fn write_mesh(path: &Path, mesh: &PolyMesh, options: &WriteOptions) -> Result<Format, IoError> {
    let file = path.display().to_string();
    let format = writable_format(path)?;
    check(mesh, &file)?;
    write_atomic(path, options.sync, &mut |w| {
        encode(w, mesh, format, options)
    })?;
    Ok(format)
}

/// Writes what `encode` produces to `path` atomically: into a temporary file beside it
/// (synced with `sync`), then renamed over it; the temporary file is removed on failure.
pub(crate) fn write_atomic(
    path: &Path,
    sync: bool,
    encode: &mut dyn FnMut(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), IoError> {
    let file = path.display().to_string();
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
        encode(&mut w).map_err(io_err)?;
        let f: File = w.into_inner().map_err(|e| io_err(e.into_error()))?;
        if sync {
            f.sync_all().map_err(io_err)?;
        }
        drop(f);
        fs::rename(&tmp, path).map_err(io_err)
    })();
    if result.is_err() {
        // best effort: the error being reported is the one that matters
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// The format `path` names, if it is one the writers support. Front ends call it before any
/// work is done.
///
/// # Errors
/// [`IoError::IsDirectory`] for a directory, [`IoError::UnknownFormat`] for another
/// extension.
pub fn writable_format(path: &Path) -> Result<Format, IoError> {
    let file = path.display().to_string();
    if path.is_dir() {
        return Err(IoError::IsDirectory { file });
    }
    match Format::from_path(path) {
        Some(f @ (Format::Obj | Format::Off | Format::Ply | Format::Glb)) => Ok(f),
        _ => Err(IoError::UnknownFormat {
            file,
            detail: "can write .obj, .off, .ply and .glb".into(),
        }),
    }
}

/// Writes `mesh` in `format` (OBJ, OFF, PLY or GLB) to any writer (no atomicity: that is the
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
            detail: "can write .obj, .off, .ply and .glb".into(),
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
    let triangulate = match (options.faces, format) {
        (_, Format::Glb) | (FaceOutput::Triangles, _) => !mesh.is_triangle_mesh(),
        (FaceOutput::Polygons, _) => false,
        (FaceOutput::Auto, Format::Ply) => {
            let first = mesh.faces().next().map_or(3, <[u32]>::len);
            mesh.faces().any(|f| f.len() != first)
        }
        (FaceOutput::Auto, _) => false,
    };
    // a PLY of triangles says which face each comes from, also when nothing was split
    let tagged = format == Format::Ply && options.faces == FaceOutput::Triangles;
    let (triangulated, polygon);
    let (mesh, polygon) = if triangulate {
        (triangulated, polygon) = triangles(mesh);
        (&triangulated, Some(&polygon[..]))
    } else if tagged {
        polygon = (0..mesh.num_faces() as u32).collect::<Vec<_>>();
        (mesh, Some(&polygon[..]))
    } else {
        (mesh, None)
    };
    match format {
        Format::Obj => write_obj(w, mesh, options),
        Format::Off => write_off(w, mesh, options),
        Format::Glb => write_glb(w, mesh, options),
        Format::Ply | Format::Stl => write_ply(w, mesh, polygon, options),
    }
}

/// `mesh` with every face triangulated (proxies carried over), and the face each triangle comes
/// from.
fn triangles(mesh: &PolyMesh) -> (PolyMesh, Vec<u32>) {
    let mut t = Triangulator::new();
    let mut tris = Vec::with_capacity(mesh.indices.len());
    let mut source = Vec::with_capacity(mesh.indices.len());
    for (i, face) in mesh.faces().enumerate() {
        t.triangulate(&mesh.positions, face, &mut tris);
        source.resize(tris.len(), i as u32);
    }
    let proxy = mesh
        .face_proxy
        .as_ref()
        .map(|p| source.iter().map(|&f| p[f as usize]).collect());
    (
        PolyMesh::from_triangles(mesh.positions.clone(), &tris, proxy),
        source,
    )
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

fn write_ply(
    w: &mut dyn Write,
    mesh: &PolyMesh,
    polygon: Option<&[u32]>,
    options: &WriteOptions,
) -> std::io::Result<()> {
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
    if polygon.is_some() {
        w.write_all(b"property int polygon\n")?;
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
        // source faces are counted in u32 offsets, below 2³¹ faces in practice; saturate
        let src = polygon.map(|p| i32::try_from(p[i]).unwrap_or(i32::MAX));
        let rgb = colors.map(|p| proxy_color(p[i]));
        if enc == Encoding::Ascii {
            write!(w, "{}", face.len())?;
            for &v in face {
                write!(w, " {v}")?;
            }
            if let Some(pid) = pid {
                write!(w, " {pid}")?;
            }
            if let Some(src) = src {
                write!(w, " {src}")?;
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
            if let Some(src) = src {
                w.write_all(&i32b(src))?;
            }
            if let Some(rgb) = rgb {
                w.write_all(&rgb)?;
            }
        }
    }
    Ok(())
}

/// glTF 2.0 binary container: a 12-byte header, a JSON chunk and a BIN chunk (glTF 2.0
/// specification, §4.4 "GLB File Format Specification"). `mesh` is all triangles here.
fn write_glb(w: &mut dyn Write, mesh: &PolyMesh, options: &WriteOptions) -> std::io::Result<()> {
    // vertices: one per (proxy, vertex) pair in order of first use, so that the per-vertex
    // attributes are constant on each face; without proxies the vertices as they are
    let proxy = mesh.face_proxy.as_deref();
    let mut first_use = std::collections::HashMap::new();
    let mut corners: Vec<(u32, u32)> = Vec::new();
    let indices: Vec<u32> = match proxy {
        Some(p) => (mesh.faces().enumerate())
            .flat_map(|(i, f)| f.iter().map(move |&v| (p[i], v)))
            .map(|key| {
                *first_use.entry(key).or_insert_with(|| {
                    corners.push(key);
                    (corners.len() - 1) as u32
                })
            })
            .collect(),
        None => {
            corners = (0..mesh.positions.len() as u32).map(|v| (0, v)).collect();
            mesh.indices.clone()
        }
    };
    let n = corners.len();
    let mut bin: Vec<u8> = Vec::with_capacity(n * 20 + indices.len() * 4);
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for &(_, v) in &corners {
        for (c, &x) in mesh.positions[v as usize].iter().enumerate() {
            let x = x as f32;
            if !x.is_finite() {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::InvalidInput,
                    format!("vertex {v} does not fit the 32-bit floats of glTF"),
                ));
            }
            lo[c] = lo[c].min(x);
            hi[c] = hi[c].max(x);
            bin.extend_from_slice(&x.to_le_bytes());
        }
    }
    if n == 0 {
        (lo, hi) = ([0.0; 3], [0.0; 3]);
    }
    // (byte offset, byte length) of each buffer view, in order
    let mut views = vec![(0, bin.len())];
    let mut attributes = vec![r#""POSITION":0"#.to_string()];
    let mut accessors = vec![format!(
        r#"{{"bufferView":0,"componentType":5126,"count":{n},"type":"VEC3","min":[{},{},{}],"max":[{},{},{}]}}"#,
        lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]
    )];
    if proxy.is_some() {
        let start = bin.len();
        for &(p, _) in &corners {
            // exact for ids below 2²⁴
            bin.extend_from_slice(&(p as f32).to_le_bytes());
        }
        views.push((start, bin.len() - start));
        attributes.push(format!(r#""_PROXY":{}"#, accessors.len()));
        accessors.push(format!(
            r#"{{"bufferView":{},"componentType":5126,"count":{n},"type":"SCALAR"}}"#,
            views.len() - 1
        ));
        if options.colors {
            let start = bin.len();
            for &(p, _) in &corners {
                let [r, g, b] = proxy_color(p);
                bin.extend_from_slice(&[r, g, b, 255]);
            }
            views.push((start, bin.len() - start));
            attributes.push(format!(r#""COLOR_0":{}"#, accessors.len()));
            accessors.push(format!(
                r#"{{"bufferView":{},"componentType":5121,"normalized":true,"count":{n},"type":"VEC4"}}"#,
                views.len() - 1
            ));
        }
    }
    let vertex_views = views.len();
    let start = bin.len();
    for i in &indices {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    views.push((start, bin.len() - start));
    let index_accessor = accessors.len();
    accessors.push(format!(
        r#"{{"bufferView":{},"componentType":5125,"count":{},"type":"SCALAR"}}"#,
        views.len() - 1,
        indices.len()
    ));
    let views_json: Vec<String> = (views.iter().enumerate())
        .map(|(i, &(offset, length))| {
            let target = if i < vertex_views { 34962 } else { 34963 };
            format!(
                r#"{{"buffer":0,"byteOffset":{offset},"byteLength":{length},"target":{target}}}"#
            )
        })
        .collect();
    let proxies = proxy.map_or(0, |p| p.iter().max().map_or(0, |&m| m as usize + 1));
    let mut json = format!(
        concat!(
            r#"{{"asset":{{"version":"2.0","generator":"vsamesh {}"}},"scene":0,"#,
            r#""scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0,"name":"vsamesh"}}],"#,
            r#""meshes":[{{"name":"vsamesh","primitives":[{{"attributes":{{{}}},"indices":{},"mode":4}}],"#,
            r#""extras":{{"proxies":{},"proxy_attribute":"_PROXY"}}}}],"#,
            r#""accessors":[{}],"bufferViews":[{}],"buffers":[{{"byteLength":{}}}]}}"#
        ),
        env!("CARGO_PKG_VERSION"),
        attributes.join(","),
        index_accessor,
        proxies,
        accessors.join(","),
        views_json.join(","),
        bin.len()
    );
    while json.len() % 4 != 0 {
        json.push(' ');
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let total = u32::try_from(total).map_err(|_| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "the mesh exceeds the 4 GiB limit of a .glb file",
        )
    })?;
    w.write_all(b"glTF")?;
    w.write_all(&2u32.to_le_bytes())?;
    w.write_all(&total.to_le_bytes())?;
    w.write_all(&(json.len() as u32).to_le_bytes())?;
    w.write_all(b"JSON")?;
    w.write_all(json.as_bytes())?;
    w.write_all(&(bin.len() as u32).to_le_bytes())?;
    w.write_all(b"BIN\0")?;
    w.write_all(&bin)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad_and_triangle() -> PolyMesh {
        PolyMesh {
            positions: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
                [2.0, 0.0, 0.0],
            ],
            indices: vec![0, 1, 2, 3, 1, 4, 2],
            offsets: vec![0, 4, 7],
            face_proxy: Some(vec![0, 1]),
        }
    }

    fn encoded(mesh: &PolyMesh, format: Format, options: &WriteOptions) -> Vec<u8> {
        let mut out = Vec::new();
        write_mesh_to(&mut out, mesh, format, options).unwrap();
        out
    }

    fn header(bytes: &[u8]) -> String {
        let end = bytes
            .windows(11)
            .position(|w| w == b"end_header\n")
            .unwrap();
        String::from_utf8(bytes[..end].to_vec()).unwrap()
    }

    #[test]
    fn ply_of_mixed_face_sizes_is_written_as_tagged_triangles_by_default() {
        let mesh = quad_and_triangle();
        let bytes = encoded(&mesh, Format::Ply, &WriteOptions::default());
        let h = header(&bytes);
        assert!(h.contains("element face 3\n"), "{h}");
        assert!(h.contains("property int polygon\n"), "{h}");
        let back = super::super::read_mesh_bytes(&bytes, Some(Format::Ply), "x").unwrap();
        assert_eq!(back.mesh.num_faces(), 3);
        assert_eq!(back.triangle_proxies().unwrap(), vec![0, 0, 1]);
        // asked for polygons, they are kept
        let polygons = WriteOptions {
            faces: FaceOutput::Polygons,
            ..WriteOptions::default()
        };
        let h = header(&encoded(&mesh, Format::Ply, &polygons));
        assert!(
            h.contains("element face 2\n") && !h.contains("polygon"),
            "{h}"
        );
        // all of one size: polygons by default
        let quads = PolyMesh {
            indices: vec![0, 1, 2, 3],
            offsets: vec![0, 4],
            face_proxy: None,
            ..mesh
        };
        let h = header(&encoded(&quads, Format::Ply, &WriteOptions::default()));
        assert!(
            h.contains("element face 1\n") && !h.contains("polygon"),
            "{h}"
        );
    }

    #[test]
    fn glb_has_a_valid_container_and_per_proxy_vertices() {
        let bytes = encoded(&quad_and_triangle(), Format::Glb, &WriteOptions::default());
        assert_eq!(&bytes[..4], b"glTF");
        let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap()) as usize;
        assert_eq!(u32_at(4), 2);
        assert_eq!(u32_at(8), bytes.len());
        let json_len = u32_at(12);
        assert_eq!(&bytes[16..20], b"JSON");
        assert_eq!(json_len % 4, 0);
        let json = std::str::from_utf8(&bytes[20..20 + json_len]).unwrap();
        let bin_at = 20 + json_len;
        assert_eq!(&bytes[bin_at + 4..bin_at + 8], b"BIN\0");
        assert_eq!(bin_at + 8 + u32_at(bin_at), bytes.len());
        // vertex 1 and 2 are shared by the two proxies: 4 + 3 vertices, 3 triangles
        assert!(json.contains(r#""count":7,"type":"VEC3""#), "{json}");
        assert!(json.contains(r#""count":9,"type":"SCALAR""#), "{json}");
        assert!(
            json.contains(r#""_PROXY":1"#) && json.contains(r#""COLOR_0":2"#),
            "{json}"
        );
        assert!(json.contains(r#""min":[0,0,0],"max":[2,1,0]"#), "{json}");
    }

    #[test]
    fn directories_and_unknown_extensions_are_refused_by_name() {
        let dir = std::env::temp_dir();
        let e = writable_format(&dir).unwrap_err().to_string();
        assert!(e.contains("is a directory"), "{e}");
        let e = writable_format(Path::new("x.stl")).unwrap_err().to_string();
        assert!(e.contains(".glb"), "{e}");
    }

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
