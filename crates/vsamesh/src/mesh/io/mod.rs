//! Mesh file formats: OBJ, OFF, PLY and STL readers; OBJ, OFF and PLY writers.
//!
//! * [`read_mesh`] / [`read_mesh_bytes`] → [`LoadedMesh`]: a validated [`TriMesh`] plus the
//!   map from each triangle back to the face (polygon) of the file it came from, the per-face
//!   `proxy` ids of a PLY file written by vsamesh, and what the reader welded or skipped.
//! * [`write_mesh`] / [`write_mesh_to`]: a [`PolyMesh`](super::PolyMesh) as OBJ (polygons kept, a `g proxy_N`
//!   group per proxy run), OFF (per-face colours), PLY (binary little-endian by default, per-face
//!   `int proxy` and `uchar red/green/blue` from [`proxy_color`]; polygons of mixed sizes are
//!   written as triangles with an `int polygon` property, see [`FaceOutput`]) or glTF 2.0 binary
//!   (`.glb`: triangles, `_PROXY` and `COLOR_0` vertex attributes). File writes are atomic.
//!
//! # Why the parsers are written by hand
//! The crates made for these formats were checked (sources read, the PLY one measured)
//! against what vsamesh needs: typed errors with a line or element, no
//! allocation sized by an untrusted header, PLY tristrips and any list types, non-convex
//! polygons, and loading the 33 MB ASCII PLY dragon (871 K faces) well under a second:
//! * `tobj` 4.0.5 — `LoadError` is a unit enum (`PositionParseError`, `FaceParseError`, …)
//!   with no line; triangulation is a fan only ("only polygons that are trivially convertible
//!   to triangle fans are supported"), wrong for non-convex polygons.
//! * `ply-rs-bw` 4.0.1 — caps its pre-allocation and reports a line in `ParseError`, but the
//!   error is an `io::ErrorKind` plus a message (no typed bad-number / count / range / NaN
//!   kinds, no byte offset in binary data), and its generic element maps are slow: the dragon
//!   takes 1.6 s and 537 MB peak RSS with `DefaultElement`, against 0.17–0.26 s and 73 MB here
//!   (release build, this machine). Tristrip decoding and index checks would be ours anyway.
//! * `stl_io` 0.11 — decides ASCII by `starts_with("solid ")`, so the many binary files whose
//!   80-byte header begins with "solid" are misread; errors are `io::Error` strings.
//!
//! So the readers are hand-written over an in-memory byte slice (`std::fs::read`, then one
//! pass): every count from a header is checked against what the remaining bytes could hold
//! before it sizes a buffer, every offset is checked arithmetic, every loop is bounded by the
//! input, and nothing recurses. Floats are parsed by the standard library (correctly rounded),
//! so text written by [`write_mesh`] reads back bit-exact.
//!
//! # Conventions shared by all readers
//! * Faces with repeated vertex indices are kept (repair drops and reports them); faces with
//!   fewer than 3 vertices are skipped and counted in [`LoadedMesh::skipped_faces`] (they have no
//!   area and no triangle to map to), but they still count in `file_faces`, so `source_face`
//!   indexes the file's face list as written.
//! * Polygons are triangulated in [`polygon`]: a fan when convex, ear clipping otherwise.
//! * Text formats are read line by line (one vertex or face per line, as every writer does);
//!   `\r\n` line ends and a UTF-8 byte-order mark are accepted.
//! * Data after the last element a header declares (OFF, PLY) is an error
//!   ([`IoError::CountMismatch`]): a wrong count must not silently drop faces. Binary STL is the
//!   exception (trailing bytes after the declared triangles are common and ignored).
//! * A file that ends before the data its header declares is [`IoError::Truncated`], found up
//!   front when the remaining bytes cannot hold it (so no buffer is sized by the lie); a count
//!   beyond what vsamesh can index ([`MAX_ELEMENTS`]) is [`IoError::AbsurdCount`].

mod obj;
mod off;
pub(crate) mod ply;
pub mod polygon;
mod stl;
pub(crate) mod text;
pub(crate) mod write;

pub use write::{
    proxy_color, writable_format, write_mesh, write_mesh_to, FaceOutput, WriteOptions,
};

use super::{MeshError, TriMesh, MAX_ELEMENTS};
use crate::geometry::Vec3;
use rayon::prelude::*;
use std::fmt;
use std::path::Path;
use thiserror::Error;

/// A mesh file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// Wavefront OBJ (`v`/`f` records; texture, normal, group and material records ignored).
    Obj,
    /// Geomview OFF, including the `COFF`, `NOFF`, `STOFF`, … header variants.
    Off,
    /// Stanford PLY, ASCII or binary of either byte order.
    Ply,
    /// STL, ASCII or binary (read only).
    Stl,
    /// glTF 2.0 binary (`.glb`; written only): triangles, per-vertex proxy ids and colours.
    Glb,
}

impl Format {
    /// The format named by a file extension (`"obj"`, `"OFF"`, …; case-insensitive, no dot).
    pub fn from_extension(ext: &str) -> Option<Self> {
        match ext.to_ascii_lowercase().as_str() {
            "obj" => Some(Self::Obj),
            "off" => Some(Self::Off),
            "ply" => Some(Self::Ply),
            "stl" => Some(Self::Stl),
            "glb" => Some(Self::Glb),
            _ => None,
        }
    }

    /// The format named by a path's extension, if any.
    pub fn from_path(path: &Path) -> Option<Self> {
        path.extension()
            .and_then(|e| e.to_str())
            .and_then(Self::from_extension)
    }

    /// Guesses the format from the content: `ply` magic, an `OFF` keyword, a binary STL whose
    /// size matches its triangle count or an ASCII one starting with `solid`, or OBJ records.
    pub fn sniff(bytes: &[u8]) -> Option<Self> {
        let bytes = text::strip_bom(bytes);
        if bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n") {
            return Some(Self::Ply);
        }
        if bytes.starts_with(b"glTF") {
            return Some(Self::Glb);
        }
        if stl::looks_binary(bytes) || stl::looks_ascii(bytes) {
            return Some(Self::Stl);
        }
        let mut first = None;
        for (_, line) in text::Lines::new(bytes) {
            let line = text::strip_comment(line);
            if let Some(tok) = text::tokens(line).next() {
                first = Some(tok);
                break;
            }
        }
        let tok = first?;
        if off::is_keyword(tok) {
            return Some(Self::Off);
        }
        match tok {
            b"v" | b"vt" | b"vn" | b"vp" | b"f" | b"o" | b"g" | b"s" | b"mtllib" | b"usemtl" => {
                Some(Self::Obj)
            }
            _ => None,
        }
    }

    /// Lower-case name (`"obj"`, `"off"`, `"ply"`, `"stl"`, `"glb"`), also the usual
    /// extension.
    pub fn name(self) -> &'static str {
        match self {
            Self::Obj => "obj",
            Self::Off => "off",
            Self::Ply => "ply",
            Self::Stl => "stl",
            Self::Glb => "glb",
        }
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// How the data of a file is encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Encoding {
    /// Text (OBJ and OFF always; PLY `format ascii`; ASCII STL).
    Ascii,
    /// Binary, little-endian (PLY `binary_little_endian`; binary STL). The default for writing.
    #[default]
    BinaryLittleEndian,
    /// Binary, big-endian (PLY `binary_big_endian`).
    BinaryBigEndian,
}

/// Where in a file an error was found: any of a 1-based text line, an element (PLY element
/// name, `"vertex"`, `"face"`, `"triangle"`, with its 0-based index) and a byte offset from the
/// start of the file. Binary data has no lines; text data gets no byte offsets.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Location {
    /// 1-based line number (text formats and PLY headers).
    pub line: Option<usize>,
    /// Element kind and 0-based index within it.
    pub element: Option<(Box<str>, usize)>,
    /// Byte offset from the start of the file (binary data).
    pub byte: Option<usize>,
}

impl Location {
    /// A text line.
    pub fn line(line: usize) -> Self {
        Self {
            line: Some(line),
            ..Self::default()
        }
    }

    /// An element of binary data at a byte offset.
    pub fn binary(element: &str, index: usize, byte: usize) -> Self {
        Self {
            element: Some((element.into(), index)),
            byte: Some(byte),
            ..Self::default()
        }
    }

    /// An element on a text line.
    pub fn text(element: &str, index: usize, line: usize) -> Self {
        Self {
            line: Some(line),
            element: Some((element.into(), index)),
            ..Self::default()
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut sep = "";
        if let Some(line) = self.line {
            write!(f, "line {line}")?;
            sep = ", ";
        }
        if let Some((name, index)) = &self.element {
            write!(f, "{sep}{name} {index}")?;
            sep = ", ";
        }
        if let Some(byte) = self.byte {
            write!(f, "{sep}byte {byte}")?;
            sep = ", ";
        }
        if sep.is_empty() {
            f.write_str("start of file")?;
        }
        Ok(())
    }
}

/// Why a mesh file could not be read or written. Every variant names the file (the path, or the
/// name given to [`read_mesh_bytes`]) and, where it applies, the [`Location`].
#[derive(Debug, Error)]
pub enum IoError {
    /// The operating system refused to open, read, write or rename the file.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// An output path names a directory.
    #[error("{file} is a directory: give a file name ending in .obj, .off, .ply or .glb")]
    IsDirectory {
        /// The path.
        file: String,
    },
    /// Neither the extension nor the content names a supported format.
    #[error("{file}: unknown mesh format ({detail})")]
    UnknownFormat {
        /// The file.
        file: String,
        /// What was tried.
        detail: String,
    },
    /// The file ends before the data it declares (or, for binary data, its header declares more
    /// than the remaining bytes can hold).
    #[error("{file}, {at}: truncated file: {detail}")]
    Truncated {
        /// The file.
        file: String,
        /// Where the data ran out (or the header line that declared it).
        at: Location,
        /// What was expected.
        detail: String,
    },
    /// A token that should be a number is not one.
    #[error("{file}, {at}: malformed number {token:?} (expected {expected})")]
    BadNumber {
        /// The file.
        file: String,
        /// Where.
        at: Location,
        /// The offending text (at most 40 characters).
        token: String,
        /// What kind of number was expected.
        expected: &'static str,
    },
    /// The text or structure does not follow the format (unknown keyword where one is
    /// required, missing header line, missing property, …).
    #[error("{file}, {at}: {detail}")]
    Malformed {
        /// The file.
        file: String,
        /// Where.
        at: Location,
        /// What is wrong.
        detail: String,
    },
    /// A record has more or fewer values than declared (a face line shorter than its vertex
    /// count, data after the last declared element, an STL facet without 3 vertices, …).
    #[error("{file}, {at}: wrong count: {detail}")]
    CountMismatch {
        /// The file.
        file: String,
        /// Where.
        at: Location,
        /// What was declared and what was found.
        detail: String,
    },
    /// A face refers to a vertex that does not exist (for OBJ: index 0, or a relative index
    /// before the first vertex; `index` is the value as written in the file).
    #[error("{file}, {at}: vertex index {index} out of range ({vertices} vertices)")]
    IndexOutOfRange {
        /// The file.
        file: String,
        /// Where.
        at: Location,
        /// The index as written (1-based for OBJ, 0-based otherwise).
        index: i64,
        /// Number of vertices it had to address.
        vertices: usize,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error("{file}, {at}: non-finite coordinate {value}")]
    NonFinite {
        /// The file.
        file: String,
        /// Where.
        at: Location,
        /// The value read.
        value: f64,
    },
    /// A PLY property type vsamesh cannot read (unknown scalar type, a list where a scalar
    /// is needed, float vertex indices, …) or an OFF variant it does not support (4D, binary).
    #[error("{file}, {at}: unsupported: {detail}")]
    UnsupportedProperty {
        /// The file.
        file: String,
        /// Where.
        at: Location,
        /// What is unsupported.
        detail: String,
    },
    /// A header count beyond what vsamesh can index (more than [`MAX_ELEMENTS`]).
    #[error("{file}, {at}: absurd count: {count} {what} (at most {max} supported)")]
    AbsurdCount {
        /// The file.
        file: String,
        /// Where the count was declared.
        at: Location,
        /// What was counted (`"vertices"`, `"faces"`, …).
        what: &'static str,
        /// The declared count.
        count: u64,
        /// The largest count accepted.
        max: u64,
    },
    /// The file holds no vertex or no face with at least 3 vertices.
    #[error("{file}: empty mesh ({vertices} vertices, {faces} faces with 3 or more vertices)")]
    Empty {
        /// The file.
        file: String,
        /// Number of vertices read.
        vertices: usize,
        /// Number of faces read with at least 3 vertices.
        faces: usize,
    },
    /// The arrays read do not make a valid mesh (only [`MeshError::TooLarge`] can reach here:
    /// the readers check everything else with a location first).
    #[error("{file}: {source}")]
    Mesh {
        /// The file.
        file: String,
        /// The validation error.
        #[source]
        source: MeshError,
    },
    /// A mesh given to a writer is inconsistent (index out of range, non-finite coordinate,
    /// broken offsets, proxy array of the wrong length); nothing was written.
    #[error("{file}: cannot write this mesh: {detail}")]
    InvalidOutput {
        /// The file.
        file: String,
        /// What is inconsistent.
        detail: String,
    },
}

impl IoError {
    /// The file the error is about.
    pub fn file(&self) -> &str {
        match self {
            Self::Io { file, .. }
            | Self::UnknownFormat { file, .. }
            | Self::Truncated { file, .. }
            | Self::BadNumber { file, .. }
            | Self::Malformed { file, .. }
            | Self::CountMismatch { file, .. }
            | Self::IndexOutOfRange { file, .. }
            | Self::NonFinite { file, .. }
            | Self::UnsupportedProperty { file, .. }
            | Self::AbsurdCount { file, .. }
            | Self::Empty { file, .. }
            | Self::Mesh { file, .. }
            | Self::InvalidOutput { file, .. }
            | Self::IsDirectory { file } => file,
        }
    }

    /// Where in the file, for the variants that have a location.
    pub fn location(&self) -> Option<&Location> {
        match self {
            Self::Truncated { at, .. }
            | Self::BadNumber { at, .. }
            | Self::Malformed { at, .. }
            | Self::CountMismatch { at, .. }
            | Self::IndexOutOfRange { at, .. }
            | Self::NonFinite { at, .. }
            | Self::UnsupportedProperty { at, .. }
            | Self::AbsurdCount { at, .. } => Some(at),
            _ => None,
        }
    }
}

/// A mesh read from a file, with what the reader learned on the way.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedMesh {
    /// The triangle mesh: every vertex of the file (unreferenced ones included; for STL the
    /// welded positions, in order of first use), polygons triangulated.
    pub mesh: TriMesh,
    /// `#T` entries: the 0-based index, in the file's face order, of the face each triangle
    /// comes from (for PLY, `face` elements then `tristrips` triangles, in element order).
    pub source_face: Vec<u32>,
    /// The format read.
    pub format: Format,
    /// The encoding read.
    pub encoding: Encoding,
    /// Number of vertices in the file (for STL: `3 ×` triangles, before welding).
    pub file_vertices: usize,
    /// Number of faces in the file, skipped ones included (each tristrip triangle counts as one
    /// face).
    pub file_faces: usize,
    /// Faces with fewer than 3 vertices, skipped (no triangle maps to them).
    pub skipped_faces: usize,
    /// STL only: corners merged into an earlier corner at exactly the same position
    /// (`file_vertices − mesh.num_vertices()`; `-0.0` and `0.0` are the same position).
    pub welded_vertices: usize,
    /// PLY only: the per-face `proxy` property, if the file has one (`file_faces` entries, in
    /// file face order, `0` for tristrip triangles). See [`LoadedMesh::triangle_proxies`].
    pub face_proxy: Option<Vec<u32>>,
}

impl LoadedMesh {
    /// The proxy id of every triangle of [`LoadedMesh::mesh`] (`#T` entries), if the file has
    /// per-face proxies.
    pub fn triangle_proxies(&self) -> Option<Vec<u32>> {
        let proxy = self.face_proxy.as_ref()?;
        Some(
            self.source_face
                .iter()
                .map(|&f| proxy.get(f as usize).copied().unwrap_or(0))
                .collect(),
        )
    }
}

/// Reads a mesh file. The format comes from the extension (case-insensitive), or from the
/// content when the extension is missing or unknown. Cost: one read of the file plus O(size).
///
/// # Errors
/// Any [`IoError`] variant but [`IoError::InvalidOutput`], naming `path`.
pub fn read_mesh(path: &Path) -> Result<LoadedMesh, IoError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| IoError::Io {
        file: file.clone(),
        source,
    })?;
    read_mesh_bytes(&bytes, Format::from_path(path), &file)
}

/// Reads a mesh from memory, in `format` or (with `None`) the format sniffed from the content;
/// `name` is the file name used in errors. The entry point for tests and fuzzing.
///
/// # Errors
/// As [`read_mesh`].
pub fn read_mesh_bytes(
    bytes: &[u8],
    format: Option<Format>,
    name: &str,
) -> Result<LoadedMesh, IoError> {
    if bytes.iter().all(|&b| text::is_space(b)) {
        return Err(IoError::Empty {
            file: name.to_owned(),
            vertices: 0,
            faces: 0,
        });
    }
    let format = match format {
        Some(f) => f,
        None => Format::sniff(bytes).ok_or_else(|| IoError::UnknownFormat {
            file: name.to_owned(),
            detail: "no .obj/.off/.ply/.stl extension and the content matches none of them"
                .to_owned(),
        })?,
    };
    let raw = match format {
        Format::Obj => obj::read(bytes, name)?,
        Format::Off => off::read(bytes, name)?,
        Format::Ply => ply::read(bytes, name)?,
        Format::Stl => stl::read(bytes, name)?,
        Format::Glb => {
            return Err(IoError::UnknownFormat {
                file: name.to_owned(),
                detail: "glTF (.glb) is written, not read: read .obj, .off, .ply or .stl".into(),
            })
        }
    };
    raw.finish(format, name)
}

/// What a reader hands over: vertices and polygons as read, before triangulation.
#[derive(Debug, Default)]
pub(crate) struct RawMesh {
    pub positions: Vec<Vec3>,
    /// Concatenated polygon vertex indices, already checked to be `< positions.len()`.
    pub indices: Vec<u32>,
    /// Polygon `i` is `indices[offsets[i]..offsets[i + 1]]`; starts with 0.
    pub offsets: Vec<u32>,
    pub face_proxy: Option<Vec<u32>>,
    /// PLY read for a point cloud: the per-vertex `nx ny nz`, when the file has them.
    pub normals: Option<Vec<Vec3>>,
    /// PLY read for a point cloud: the per-vertex colours, when the file has them.
    pub colors: Option<Vec<[u8; 3]>>,
    pub encoding: Encoding,
    pub file_vertices: usize,
    pub welded_vertices: usize,
}

impl RawMesh {
    /// An empty mesh with room for what `vertices` and `faces` (already capped by the bytes
    /// left) say.
    pub fn with_capacity(vertices: usize, faces: usize) -> Self {
        let mut offsets = Vec::with_capacity(faces.saturating_add(1));
        offsets.push(0);
        Self {
            positions: Vec::with_capacity(vertices),
            indices: Vec::with_capacity(faces.saturating_mul(3)),
            offsets,
            ..Self::default()
        }
    }

    /// Closes the polygon whose indices were pushed since the last call. Fails (as `None`)
    /// only when the index count no longer fits `u32`.
    #[inline]
    pub fn end_face(&mut self) -> Option<()> {
        self.offsets.push(u32::try_from(self.indices.len()).ok()?);
        Some(())
    }

    /// Appends the faces of `part`, a mesh read after this one (by a chunk of a parallel
    /// reader), each index mapped by `index`; the caller has checked that the corners fit the
    /// `u32` offsets.
    #[inline]
    pub fn append_faces(&mut self, part: &RawMesh, index: impl Fn(u32) -> u32) {
        let base = self.indices.len() as u32;
        self.indices.extend(part.indices.iter().map(|&i| index(i)));
        self.offsets
            .extend(part.offsets.iter().skip(1).map(|&o| base + o));
    }

    /// Number of faces closed so far.
    pub fn num_faces(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Triangulates the polygons and validates the result.
    fn finish(self, format: Format, name: &str) -> Result<LoadedMesh, IoError> {
        let faces = self.num_faces();
        if faces > MAX_ELEMENTS {
            return Err(IoError::AbsurdCount {
                file: name.to_owned(),
                at: Location::default(),
                what: "faces",
                count: faces as u64,
                max: MAX_ELEMENTS as u64,
            });
        }
        let (triangles, source_face, skipped) = if self.indices.len() == 3 * faces
            && self
                .offsets
                .iter()
                .enumerate()
                .all(|(f, &o)| o as usize == 3 * f)
        {
            // triangles only (the usual case): each is its own source face
            let triangles: Vec<[u32; 3]> = self
                .indices
                .par_chunks_exact(3)
                .map(|t| [t[0], t[1], t[2]])
                .collect();
            (triangles, (0..faces as u32).collect(), 0)
        } else {
            let mut triangles = Vec::with_capacity(self.indices.len().saturating_sub(2 * faces));
            let mut source_face = Vec::with_capacity(triangles.capacity());
            let mut triangulator = polygon::Triangulator::new();
            let mut skipped = 0;
            for f in 0..faces {
                let (a, b) = (self.offsets[f] as usize, self.offsets[f + 1] as usize);
                let poly = &self.indices[a..b];
                if poly.len() < 3 {
                    skipped += 1;
                    continue;
                }
                triangulator.triangulate(&self.positions, poly, &mut triangles);
                source_face.resize(triangles.len(), f as u32);
            }
            (triangles, source_face, skipped)
        };
        if self.positions.is_empty() || triangles.is_empty() {
            return Err(IoError::Empty {
                file: name.to_owned(),
                vertices: self.positions.len(),
                faces: faces - skipped,
            });
        }
        let file_vertices = if format == Format::Stl {
            self.file_vertices
        } else {
            self.positions.len()
        };
        let mesh = TriMesh::new(self.positions, triangles).map_err(|source| IoError::Mesh {
            file: name.to_owned(),
            source,
        })?;
        Ok(LoadedMesh {
            mesh,
            source_face,
            format,
            encoding: self.encoding,
            file_vertices,
            file_faces: faces,
            skipped_faces: skipped,
            welded_vertices: self.welded_vertices,
            face_proxy: self.face_proxy,
        })
    }
}

/// Checks a header count against [`MAX_ELEMENTS`] and against the bytes left: `min_bytes` is
/// the least each element can take. Returns the count as `usize` and a safe capacity (at most
/// what the remaining bytes could hold), so that no buffer is sized by a lying header.
pub(crate) fn check_count(
    name: &str,
    at: &Location,
    what: &'static str,
    count: u64,
    min_bytes: u64,
    remaining: usize,
) -> Result<(usize, usize), IoError> {
    if count > MAX_ELEMENTS as u64 {
        return Err(IoError::AbsurdCount {
            file: name.to_owned(),
            at: at.clone(),
            what,
            count,
            max: MAX_ELEMENTS as u64,
        });
    }
    let count = count as usize;
    let fits = remaining / (min_bytes.max(1) as usize);
    Ok((count, count.min(fits)))
}
