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
//! ASCII corners are welded as they are read (a file of one solid in the usual layout, over
//! 1 MiB: in parallel chunks that weld their own corners, joined in order with the same
//! numbering); binary ones once all are read (`weld_f32`: the same numbering), by a cache of
//! recent positions and a parallel sort of the rest.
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
        return match read_ascii_parallel(text) {
            Some(raw) => Ok(raw),
            None => read_ascii(text, name),
        };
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

    /// The id of the position `p` (-0.0 and 0.0 are one position), a new one when it is new.
    #[inline]
    fn vertex(&mut self, p: Vec3) -> u32 {
        let next = self.raw.positions.len() as u32;
        self.map
            .get_or_insert(&self.raw.positions, p, next)
            .unwrap_or_else(|| {
                self.raw.positions.push(p);
                next
            })
    }

    #[inline]
    fn corner(&mut self, p: Vec3) {
        let id = self.vertex(p);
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

impl Default for Welder {
    fn default() -> Self {
        Self::new(0)
    }
}

/// A chunk of [`read_ascii_parallel`]: its corners, welded with ids of its own, and the line
/// it expects next (0 `facet normal`, 1 `outer loop`, 2 to 4 `vertex`, 5 `endloop`,
/// 6 `endfacet`).
#[derive(Default)]
struct Part {
    weld: Welder,
    expect: u8,
}

/// Reads one line of a chunk of facets in the usual layout, one keyword per line (blank lines
/// anywhere); `false` at anything else, for the serial reader to read.
#[inline]
fn read_facet_line(line: &[u8], part: &mut Part) -> bool {
    let mut toks = text::tokens(line);
    let Some(first) = toks.next() else {
        return true;
    };
    let read = match (part.expect, first) {
        (0, b"facet") => toks.next() == Some(b"normal") && normal(&mut toks),
        (1, b"outer") => toks.next() == Some(b"loop"),
        (2..=4, b"vertex") => text::fast_point(&mut toks)
            .map(|p| part.weld.corner(p))
            .is_some(),
        (5, b"endloop") => true,
        (6, b"endfacet") => part.weld.raw.end_face().is_some(),
        _ => false,
    };
    part.expect = (part.expect + 1) % 7;
    read && toks.next().is_none()
}

/// Skips a facet normal's three numbers, as the serial reader does (NaN and infinite ones
/// are allowed; normals are ignored); whether there were three.
#[inline]
fn normal(toks: &mut Tokens<'_>) -> bool {
    let mut fast = toks.clone();
    if text::fast_point(&mut fast).is_some() {
        *toks = fast;
        return true;
    }
    (0..3).all(|_| {
        toks.next()
            .is_some_and(|t| text::parse_f64(t) != Err(NumError::Bad))
    })
}

/// Reads the facets in parallel chunks ([`text::read_lines_parallel`], cut at `facet` lines)
/// when the file is one solid in the usual layout: the `solid` line, facets of one keyword
/// per line with finite coordinates (read by [`read_facet_line`]), and `endsolid` on the last
/// line. Each chunk welds its own corners; the chunks' positions are then welded onto the
/// first chunk's in order, which numbers them by first occurrence over the file, as
/// [`read_ascii`] does. `None` otherwise (several solids, another layout, anything malformed):
/// [`read_ascii`] then reads the file and reports the error, so results and errors are the
/// serial reader's.
fn read_ascii_parallel(bytes: &[u8]) -> Option<RawMesh> {
    // the body: after the `solid` line (checked by the caller), before the last line with a
    // token, which must start with `endsolid`
    let start = bytes.iter().position(|&b| !text::is_space(b))?;
    let body_start = start + memchr::memchr(b'\n', &bytes[start..])? + 1;
    let end = bytes.iter().rposition(|&b| !text::is_space(b))?;
    let last = memchr::memrchr(b'\n', &bytes[..end]).map_or(0, |i| i + 1);
    if last < body_start || text::tokens(&bytes[last..]).next() != Some(b"endsolid") {
        return None;
    }
    let facet = |line: &[u8]| text::tokens(line).next() == Some(b"facet");
    let parts = text::read_lines_parallel(&bytes[body_start..last], None, facet, |_, l, p| {
        read_facet_line(l, p)
    })?;
    // every chunk ends after a whole facet; the serial reader reports too many triangles
    let triangles: usize = parts.iter().map(|p| p.weld.raw.num_faces()).sum();
    if parts.iter().any(|p| p.expect != 0) || triangles == 0 || triangles > MAX_ELEMENTS {
        return None;
    }
    let mut parts = parts.into_iter();
    let mut weld = parts.next()?.weld;
    for part in parts {
        let raw = part.weld.raw;
        let ids: Vec<u32> = raw.positions.iter().map(|&p| weld.vertex(p)).collect();
        weld.raw.append_faces(&raw, |i| ids[i as usize]);
        weld.raw.file_vertices += raw.file_vertices;
    }
    Some(weld.finish(Encoding::Ascii))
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

#[cfg(test)]
mod tests {
    use super::*;

    fn outcome(r: Result<RawMesh, IoError>) -> String {
        match r {
            Ok(m) => format!(
                "{:?} {:?} {:?} {} {}",
                m.positions, m.indices, m.offsets, m.file_vertices, m.welded_vertices
            ),
            Err(e) => format!("{e} / {e:?}"),
        }
    }

    /// An ASCII STL grid over the parallel threshold, indented, with blank lines, numbers in
    /// exponent notation, and `-0` and `0` at one position in both halves.
    fn grid() -> String {
        let n = 90;
        let mut s = String::from("solid grid made by hand\n");
        let p = |x: usize, y: usize| {
            let z = if (x + y) % 5 == 0 {
                "-0".to_owned()
            } else {
                format!("{}", (x * y) % 7)
            };
            format!("{}e-1 {y}.5 {z}", x * 10 + 3)
        };
        for y in 0..n {
            for x in 0..n {
                for t in [
                    [p(x, y), p(x + 1, y), p(x, y + 1)],
                    [p(x + 1, y), p(x + 1, y + 1), p(x, y + 1)],
                ] {
                    s += "  facet normal 0 0 1\n    outer loop\n";
                    for v in t {
                        s += &format!("      vertex {v}\n");
                    }
                    s += "    endloop\n  endfacet\n";
                }
            }
            s += "\n";
        }
        s + "endsolid grid\n"
    }

    /// The parallel reader gives the serial reader's arrays on the files it takes (CRLF ends,
    /// NaN normals), and on every file it refuses, the serial reader's result or error: a
    /// facet without a normal, a keyword split over lines, several solids (all valid), a bad
    /// or NaN coordinate, four vertices, a missing `endsolid`, text after it.
    #[test]
    fn the_parallel_reader_reads_as_the_serial_one() {
        let clean = grid();
        let (at_mid, pool) = text::parallel_test_setup(&clean, "  facet");
        let facet = |normal: &str, corners: &[&str]| {
            let v: String = corners.iter().map(|c| format!("vertex {c}\n")).collect();
            format!("facet {normal}\nouter loop\n{v}endloop\nendfacet\n")
        };
        let variants = [
            clean.clone(),
            clean.replace('\n', "\r\n"),
            at_mid(&facet("normal nan -nan inf", &["0 0 0", "1 0 0", "0 1 0"])),
            at_mid(&facet("", &["0 0 0", "1 0 0", "0 1 0"])),
            at_mid(&facet("normal 0 0 1", &["0 0", "0\n1 0 0", "0 1 0"])),
            at_mid("endsolid grid\nsolid again\n"),
            at_mid(&facet("normal 0 0 1", &["0 0 0", "1 x 0", "0 1 0"])),
            at_mid(&facet("normal 0 0 1", &["0 0 0", "1 nan 0", "0 1 0"])),
            at_mid(&facet(
                "normal 0 0 1",
                &["0 0 0", "1 0 0", "0 1 0", "1 1 0"],
            )),
            clean.replace("endsolid grid\n", ""),
            clean.clone() + "solid\n",
        ];
        pool.install(|| {
            for (i, v) in variants.iter().enumerate() {
                let parallel = outcome(read(v.as_bytes(), "t.stl"));
                let serial = outcome(read_ascii(v.as_bytes(), "t.stl"));
                assert_eq!(parallel, serial, "variant {i}");
                assert_eq!(
                    read_ascii_parallel(v.as_bytes()).is_some(),
                    i < 3,
                    "variant {i}"
                );
            }
        });
    }
}
