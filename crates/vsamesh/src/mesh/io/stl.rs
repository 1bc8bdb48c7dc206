//! STL reader, ASCII and binary (3D Systems, "StereoLithography Interface Specification",
//! 1989), welded by exact position.
//!
//! Telling the two apart: many binary files start their free-form 80-byte header with
//! `solid`, so the keyword alone decides nothing. A file is binary when its size is exactly
//! `84 + 50 n` for the count `n` at byte 80; otherwise ASCII when it starts with `solid` and its
//! first kilobyte is text; otherwise binary (trailing bytes after the declared triangles are
//! ignored, a shortfall is [`IoError::Truncated`]).
//!
//! Each corner is welded to the first earlier corner at exactly the same position (`-0.0` and
//! `0.0` are one position); [`super::LoadedMesh::welded_vertices`] reports how many were merged.
//! ASCII corners are welded as they are read; binary ones once all are read (`weld_f32`: the
//! same numbering), by a cache of recent positions and a parallel sort of the rest.
//! Facet normals are ignored (they may even be NaN); vertex coordinates must be finite.

use super::text::{self, Lines, NumError, Tokens};
use super::{Encoding, IoError, Location, RawMesh, MAX_ELEMENTS};
use crate::geometry::Vec3;
use crate::mesh::weld::{weld_f32, PositionTable};

const HEADER: usize = 84;
const RECORD: usize = 50;

fn declared(bytes: &[u8]) -> Option<u64> {
    let b: [u8; 4] = bytes.get(80..84)?.try_into().ok()?;
    Some(u64::from(u32::from_le_bytes(b)))
}

/// Whether the size matches a binary STL exactly.
pub(crate) fn looks_binary(bytes: &[u8]) -> bool {
    declared(bytes).is_some_and(|n| HEADER as u64 + RECORD as u64 * n == bytes.len() as u64)
}

/// Whether the file starts with `solid` and reads as text.
pub(crate) fn looks_ascii(bytes: &[u8]) -> bool {
    let start = bytes.iter().position(|&b| !text::is_space(b)).unwrap_or(0);
    let b = &bytes[start..];
    let keyword = b.starts_with(b"solid") && b.get(5).is_none_or(|&c| text::is_space(c));
    let head = &b[..b.len().min(1024)];
    keyword && head.iter().all(|&c| c >= 0x20 || text::is_space(c))
}

pub(crate) fn read(bytes: &[u8], name: &str) -> Result<RawMesh, IoError> {
    if looks_binary(bytes) {
        return read_binary(bytes, name);
    }
    let text = text::strip_bom(bytes);
    if looks_ascii(text) {
        return read_ascii(text, name);
    }
    if bytes.iter().all(|&b| text::is_space(b)) {
        return Err(IoError::Empty {
            file: name.to_owned(),
            vertices: 0,
            faces: 0,
        });
    }
    read_binary(bytes, name)
}

/// Exact-position welding of triangle corners.
struct Welder {
    raw: RawMesh,
    map: PositionTable,
}

impl Welder {
    fn new(triangles: usize) -> Self {
        let mut raw = RawMesh::with_capacity(triangles / 2, triangles);
        raw.file_vertices = 0;
        Self {
            raw,
            map: PositionTable::with_capacity(triangles / 2),
        }
    }

    #[inline]
    fn corner(&mut self, p: Vec3) {
        // -0.0 and 0.0 are one position
        let next = self.raw.positions.len() as u32;
        let id = match self.map.get_or_insert(&self.raw.positions, p, next) {
            Some(id) => id,
            None => {
                self.raw.positions.push(p);
                next
            }
        };
        self.raw.indices.push(id);
        self.raw.file_vertices += 1;
    }

    fn end_triangle(&mut self) {
        // callers stop at MAX_ELEMENTS triangles, so 3 corners each always fit the u32 offsets
        let closed = self.raw.end_face();
        debug_assert!(closed.is_some());
    }

    fn finish(mut self, encoding: Encoding) -> RawMesh {
        self.raw.encoding = encoding;
        self.raw.welded_vertices = self.raw.file_vertices - self.raw.positions.len();
        self.raw
    }
}

fn read_binary(bytes: &[u8], name: &str) -> Result<RawMesh, IoError> {
    let Some(n) = declared(bytes) else {
        return Err(IoError::Truncated {
            file: name.to_owned(),
            at: Location {
                byte: Some(bytes.len()),
                ..Location::default()
            },
            detail: format!(
                "a binary STL needs an {HEADER}-byte header, the file has {} bytes \
                 (and is not ASCII STL)",
                bytes.len()
            ),
        });
    };
    let at80 = Location {
        byte: Some(80),
        ..Location::default()
    };
    if n > MAX_ELEMENTS as u64 {
        return Err(IoError::AbsurdCount {
            file: name.to_owned(),
            at: at80,
            what: "triangles",
            count: n,
            max: MAX_ELEMENTS as u64,
        });
    }
    let n = n as usize;
    let available = (bytes.len() - HEADER) / RECORD;
    if n > available {
        return Err(IoError::Truncated {
            file: name.to_owned(),
            at: Location::binary("triangle", available, HEADER + RECORD * available),
            detail: format!(
                "the header declares {n} triangles ({} bytes), the file has {} bytes",
                HEADER + RECORD * n,
                bytes.len()
            ),
        });
    }
    if n == 0 {
        return Err(IoError::Empty {
            file: name.to_owned(),
            vertices: 0,
            faces: 0,
        });
    }
    let mut corners: Vec<[f32; 3]> = Vec::with_capacity(3 * n);
    for (t, rec) in bytes[HEADER..HEADER + RECORD * n]
        .chunks_exact(RECORD)
        .enumerate()
    {
        for k in 0..3 {
            let mut p = [0.0f32; 3];
            for (d, c) in p.iter_mut().enumerate() {
                let o = 12 + 12 * k + 4 * d;
                let v = f32::from_le_bytes([rec[o], rec[o + 1], rec[o + 2], rec[o + 3]]);
                if !v.is_finite() {
                    return Err(IoError::NonFinite {
                        file: name.to_owned(),
                        at: Location::binary("triangle", t, HEADER + RECORD * t + o),
                        value: f64::from(v),
                    });
                }
                *c = v;
            }
            corners.push(p);
        }
    }
    // (n ≤ MAX_ELEMENTS: the corners fit u32)
    let (ids, firsts) = weld_f32(corners.len(), |c| corners[c]);
    // (the weld's ids are the indices: nothing preallocated for them)
    let mut raw = RawMesh::default();
    raw.positions = firsts
        .iter()
        .map(|&c| corners[c as usize].map(f64::from))
        .collect();
    raw.indices = ids;
    raw.offsets = (0..=n).map(|t| (3 * t) as u32).collect();
    raw.file_vertices = 3 * n;
    raw.encoding = Encoding::BinaryLittleEndian;
    raw.welded_vertices = raw.file_vertices - raw.positions.len();
    Ok(raw)
}

/// Tokens across lines, with the line each came from.
struct Stream<'a> {
    lines: Lines<'a>,
    toks: Tokens<'a>,
    line: usize,
}

impl<'a> Stream<'a> {
    fn next(&mut self) -> Option<&'a [u8]> {
        loop {
            if let Some(t) = self.toks.next() {
                return Some(t);
            }
            let (no, line) = self.lines.next()?;
            self.line = no;
            self.toks = text::tokens(line);
        }
    }

    /// Three finite numbers on the current line read in one pass ([`text::fast_point`]), or
    /// `None` with nothing consumed (the caller then reads the tokens one by one, across
    /// lines, and reports what is wrong).
    #[inline]
    fn fast_point(&mut self) -> Option<[f64; 3]> {
        let mut toks = self.toks.clone();
        let p = text::fast_point(&mut toks)?;
        self.toks = toks;
        Some(p)
    }

    /// Drops the rest of the current line (a solid's name).
    fn skip_line(&mut self) {
        self.toks = text::tokens(b"");
    }
}

fn read_ascii(bytes: &[u8], name: &str) -> Result<RawMesh, IoError> {
    let mut s = Stream {
        lines: Lines::new(bytes),
        toks: text::tokens(b""),
        line: 0,
    };
    let file = || name.to_owned();
    let malformed = |line: usize, detail: String| IoError::Malformed {
        file: file(),
        at: Location::line(line),
        detail,
    };
    // `solid` checked by the caller; its name runs to the end of the line
    s.next();
    s.skip_line();
    // "facet normal 0 0 0 outer loop vertex 0 0 0 …" is at least ~ 70 bytes
    let mut weld = Welder::new(bytes.len() / 70);
    let mut triangles = 0usize;
    loop {
        let Some(tok) = s.next() else {
            return Err(IoError::Truncated {
                file: file(),
                at: Location::line(s.line),
                detail: "the file ends before `endsolid`".into(),
            });
        };
        match tok {
            b"facet" => {}
            b"endsolid" => {
                s.skip_line();
                match s.next() {
                    None => break,
                    Some(b"solid") => {
                        s.skip_line();
                        continue;
                    }
                    Some(t) => {
                        return Err(malformed(
                            s.line,
                            format!("{:?} after `endsolid`", text::show(t)),
                        ))
                    }
                }
            }
            t => {
                return Err(malformed(
                    s.line,
                    format!("expected `facet` or `endsolid`, found {:?}", text::show(t)),
                ))
            }
        }
        let facet_line = s.line;
        if triangles >= MAX_ELEMENTS {
            return Err(IoError::AbsurdCount {
                file: file(),
                at: Location::line(facet_line),
                what: "triangles",
                count: triangles as u64 + 1,
                max: MAX_ELEMENTS as u64,
            });
        }
        let mut tok = s.next();
        if tok == Some(b"normal") && s.fast_point().is_none() {
            for _ in 0..3 {
                let t = s.next().unwrap_or_default();
                if text::parse_f64(t) == Err(NumError::Bad) {
                    return Err(IoError::BadNumber {
                        file: file(),
                        at: Location::text("facet", triangles, s.line),
                        token: text::show(t),
                        expected: "a normal component",
                    });
                }
            }
        }
        if tok == Some(b"normal") {
            tok = s.next();
        }
        if tok != Some(b"outer") || s.next() != Some(b"loop") {
            return Err(eof_or(
                &s,
                name,
                tok,
                "expected `outer loop` after `facet normal`",
            ));
        }
        let mut corners = 0;
        loop {
            match s.next() {
                Some(b"vertex") => {
                    // the common case in one pass; anything else is read (and reported) below
                    if let Some(p) = s.fast_point() {
                        corners += 1;
                        if corners <= 3 {
                            weld.corner(p);
                        }
                        continue;
                    }
                    let mut p = [0.0; 3];
                    for c in &mut p {
                        let t = s.next().unwrap_or_default();
                        let at = Location::text("facet", triangles, s.line);
                        *c = match text::parse_f64(t) {
                            Ok(v) => v,
                            Err(NumError::NonFinite(value)) => {
                                return Err(IoError::NonFinite {
                                    file: file(),
                                    at,
                                    value,
                                })
                            }
                            Err(NumError::Bad) => {
                                return Err(IoError::BadNumber {
                                    file: file(),
                                    at,
                                    token: text::show(t),
                                    expected: "a coordinate",
                                })
                            }
                        };
                    }
                    corners += 1;
                    if corners <= 3 {
                        weld.corner(p);
                    }
                }
                Some(b"endloop") => break,
                other => return Err(eof_or(&s, name, other, "expected `vertex` or `endloop`")),
            }
        }
        if corners != 3 {
            return Err(IoError::CountMismatch {
                file: file(),
                at: Location::text("facet", triangles, facet_line),
                detail: format!("a facet has 3 vertices, this one {corners}"),
            });
        }
        let end = s.next();
        if end != Some(b"endfacet") {
            return Err(eof_or(&s, name, end, "expected `endfacet`"));
        }
        weld.end_triangle();
        triangles += 1;
    }
    if triangles == 0 {
        return Err(IoError::Empty {
            file: file(),
            vertices: 0,
            faces: 0,
        });
    }
    Ok(weld.finish(Encoding::Ascii))
}

/// `Truncated` at the end of the file, `Malformed` otherwise.
fn eof_or(s: &Stream<'_>, name: &str, tok: Option<&[u8]>, what: &str) -> IoError {
    match tok {
        None => IoError::Truncated {
            file: name.to_owned(),
            at: Location::line(s.line),
            detail: format!("the file ends inside a facet ({what})"),
        },
        Some(t) => IoError::Malformed {
            file: name.to_owned(),
            at: Location::line(s.line),
            detail: format!("{what}, found {:?}", text::show(t)),
        },
    }
}
