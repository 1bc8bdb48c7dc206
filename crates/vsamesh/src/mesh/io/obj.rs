//! Wavefront OBJ reader: `v` and `f` records (P. Bourke's OBJ specification, appendix B1 of
//! the Advanced Visualizer manual).
//!
//! * `v x y z [w | r g b]`: the first three numbers; extra values are ignored.
//! * `f` (and the old `fo`) with `v`, `v/vt`, `v//vn` or `v/vt/vn` corners; 1-based indices,
//!   negative ones relative to the vertices defined so far. Only the position index is used.
//!   Forward references (a face naming a vertex defined later) are accepted and checked at the
//!   end.
//! * Everything else — `vt`, `vn`, `vp`, `g`, `o`, `s`, `usemtl`, `mtllib`, `l`, `p`, free-form
//!   records — is ignored. `#` starts a comment. Line continuation (`\`) is not supported.

use super::text::{self, Lines, NumError};
use super::{Encoding, IoError, Location, RawMesh};

pub(crate) fn read(bytes: &[u8], name: &str) -> Result<RawMesh, IoError> {
    let bytes = text::strip_bom(bytes);
    match read_parallel(bytes) {
        Some(raw) => Ok(raw),
        None => read_serial(bytes, name),
    }
}

/// A chunk of [`read_parallel`]: its vertices and faces, and the most a face index exceeds the
/// chunk's vertices before that face (every index must be within the vertices defined so far,
/// which a chunk learns only once the chunks before it are counted).
struct Part {
    raw: RawMesh,
    reach: i64,
}

impl Default for Part {
    fn default() -> Self {
        Self {
            raw: RawMesh::with_capacity(0, 0),
            reach: i64::MIN,
        }
    }
}

/// Reads the body in parallel chunks ([`text::read_lines_parallel`]) when every `v` line is
/// one [`text::fast_point`] takes and every face corner is a positive index of a vertex
/// already defined (`v`, `v/vt`, `v//vn` or `v/vt/vn`); other records are ignored, as by the
/// serial reader. `None` otherwise (a negative or forward reference, anything malformed):
/// [`read_serial`] then reads the whole body and reports the error, so results and errors are
/// those of the serial reader.
fn read_parallel(bytes: &[u8]) -> Option<RawMesh> {
    let parts = text::read_lines_parallel(bytes, None, |_| true, read_part_line)?;
    let mut defined = 0i64;
    for part in &parts {
        if part.reach > defined {
            return None;
        }
        defined += part.raw.positions.len() as i64;
    }
    // every offset must fit u32, as `end_face` checks
    let corners: usize = parts.iter().map(|p| p.raw.indices.len()).sum();
    u32::try_from(corners).ok()?;
    // joined onto the first chunk's arrays (one copy of the others)
    let mut parts = parts.into_iter();
    let mut raw = parts.next()?.raw;
    raw.encoding = Encoding::Ascii;
    for part in parts {
        raw.positions.extend_from_slice(&part.raw.positions);
        raw.append_faces(&part.raw, |i| i);
    }
    Some(raw)
}

/// Reads one line of a chunk of [`read_parallel`] into `part`; `false` when the serial
/// reader must read the file.
fn read_part_line(_: usize, line: &[u8], part: &mut Part) -> bool {
    let mut toks = text::tokens(text::strip_comment(line));
    match toks.next() {
        Some(b"v") => text::fast_point(&mut toks)
            .map(|p| part.raw.positions.push(p))
            .is_some(),
        Some(b"f" | b"fo") => {
            let local = part.raw.positions.len() as i64;
            // plain indices in one pass (the usual `f 1 2 3`), else token by token
            let any = u64::from(u32::MAX);
            if let Some(most) = fast_face(&mut toks.clone(), &mut part.raw, any) {
                part.reach = part.reach.max(most as i64 - local);
                return true;
            }
            let start = part.raw.indices.len();
            for tok in toks {
                let head = tok.split(|&b| b == b'/').next().unwrap_or_default();
                let v = if head.len() <= 10 && head.iter().all(u8::is_ascii_digit) {
                    text::parse_u64(head).unwrap_or(0)
                } else {
                    0
                };
                if v == 0 || v > u64::from(u32::MAX) {
                    part.raw.indices.truncate(start);
                    return false;
                }
                part.reach = part.reach.max(v as i64 - local);
                part.raw.indices.push((v - 1) as u32);
            }
            part.raw.end_face().is_some()
        }
        _ => true,
    }
}

/// The serial reader, line by line (`bytes` without its byte-order mark).
fn read_serial(bytes: &[u8], name: &str) -> Result<RawMesh, IoError> {
    let err_at = |line: usize| Location::line(line);
    // an OBJ line is at least "v 0 0 0" or "f 1 2 3"
    let mut raw = RawMesh::with_capacity(bytes.len() / 24, bytes.len() / 24);
    raw.encoding = Encoding::Ascii;
    // the largest positive index seen that was not yet defined, and where: checked at the end
    let mut forward: Option<(usize, i64)> = None;
    for (line_no, line) in Lines::new(bytes) {
        let line = text::strip_comment(line);
        let mut toks = text::tokens(line);
        let Some(key) = toks.next() else { continue };
        match key {
            b"v" => {
                // the common case in one pass; anything else is read (and reported) below
                if let Some(p) = text::fast_point(&mut toks.clone()) {
                    raw.positions.push(p);
                    continue;
                }
                let mut p = [0.0; 3];
                for (d, c) in p.iter_mut().enumerate() {
                    let Some(tok) = toks.next() else {
                        return Err(IoError::CountMismatch {
                            file: name.to_owned(),
                            at: err_at(line_no),
                            detail: format!("a vertex needs 3 coordinates, found {d}"),
                        });
                    };
                    *c = match text::parse_f64(tok) {
                        Ok(v) => v,
                        Err(NumError::NonFinite(value)) => {
                            return Err(IoError::NonFinite {
                                file: name.to_owned(),
                                at: err_at(line_no),
                                value,
                            })
                        }
                        Err(NumError::Bad) => {
                            return Err(IoError::BadNumber {
                                file: name.to_owned(),
                                at: err_at(line_no),
                                token: text::show(tok),
                                expected: "a coordinate",
                            })
                        }
                    };
                }
                raw.positions.push(p);
            }
            b"f" | b"fo" => {
                let defined = raw.positions.len() as u64;
                if fast_face(&mut toks.clone(), &mut raw, defined).is_some() {
                    continue;
                }
                let nv = raw.positions.len() as i64;
                for tok in toks {
                    let head = match tok.iter().position(|&b| b == b'/') {
                        Some(i) => &tok[..i],
                        None => tok,
                    };
                    let Some(index) = text::parse_i64(head) else {
                        return Err(IoError::BadNumber {
                            file: name.to_owned(),
                            at: err_at(line_no),
                            token: text::show(tok),
                            expected: "a vertex index",
                        });
                    };
                    let resolved = if index < 0 { nv + index } else { index - 1 };
                    if index == 0 || resolved < 0 || resolved > u32::MAX as i64 {
                        return Err(IoError::IndexOutOfRange {
                            file: name.to_owned(),
                            at: err_at(line_no),
                            index,
                            vertices: raw.positions.len(),
                        });
                    }
                    if resolved >= nv && forward.is_none_or(|(_, i)| index > i) {
                        forward = Some((line_no, index));
                    }
                    raw.indices.push(resolved as u32);
                }
                raw.end_face().ok_or_else(|| IoError::AbsurdCount {
                    file: name.to_owned(),
                    at: err_at(line_no),
                    what: "face corners",
                    count: raw.indices.len() as u64,
                    max: u32::MAX as u64,
                })?;
            }
            _ => {}
        }
    }
    if let Some((line, index)) = forward {
        if index > raw.positions.len() as i64 {
            return Err(IoError::IndexOutOfRange {
                file: name.to_owned(),
                at: err_at(line),
                index,
                vertices: raw.positions.len(),
            });
        }
    }
    Ok(raw)
}

/// A face line of plain 1-based indices up to `bound` (`f 1 2 3`), read in one pass into
/// `raw`: the largest index (0 for none), or `None` (and `raw` unchanged) for anything else —
/// `v/vt/vn` corners, negative indices, indices past `bound`, errors — which the general
/// reader then handles.
#[inline]
fn fast_face(toks: &mut text::Tokens<'_>, raw: &mut RawMesh, bound: u64) -> Option<u64> {
    let start = raw.indices.len();
    let mut most = 0;
    while toks.skip_space() {
        match toks.next_u64() {
            Some(v) if (1..=bound).contains(&v) => {
                most = most.max(v);
                raw.indices.push((v - 1) as u32);
            }
            _ => {
                raw.indices.truncate(start);
                return None;
            }
        }
    }
    if raw.end_face().is_none() {
        raw.indices.truncate(start);
        return None;
    }
    Some(most)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outcome(r: Result<RawMesh, IoError>) -> String {
        match r {
            Ok(m) => format!("{:?} {:?} {:?}", m.positions, m.indices, m.offsets),
            Err(e) => format!("{e} / {e:?}"),
        }
    }

    /// A grid OBJ over the parallel threshold: vertex lines between the faces, faces in all
    /// four corner forms, comments, blank lines, ignored records and CRLF ends.
    fn grid() -> String {
        let n = 200;
        let mut s = String::from("# grid\r\nmtllib x.mtl\r\n");
        for y in 0..n {
            for x in 0..n {
                s += &format!("v {x}.25 {y}.5 {}\r\n", (x * y) % 7);
            }
            s += "vt 0 0\r\nvn 0 0 1\r\n\r\n";
            if y == 0 {
                continue;
            }
            for x in 1..n {
                let (a, b) = ((y - 1) * n + x, y * n + x);
                match x % 4 {
                    0 => s += &format!("f {a} {} {b}\r\n", a + 1),
                    1 => s += &format!("f {a}/1 {}/1 {b}/1 # c\r\n", a + 1),
                    2 => s += &format!("g part\r\nf {a}//1 {}//1 {}//1 {b}//1\r\n", a + 1, b + 1),
                    _ => s += &format!("fo {a}/1/1 {}/1/1 {b}/1/1\r\n", a + 1),
                }
            }
        }
        s
    }

    /// The parallel reader gives the serial reader's arrays on the files it takes (a `+1`
    /// index and extra vertex values are read alike by both), and on every file it refuses,
    /// the serial reader's result or error: a negative index, a forward reference (valid), an
    /// index past the end, index 0, a bad coordinate.
    #[test]
    fn the_parallel_reader_reads_as_the_serial_one() {
        let clean = grid();
        let (put, pool) = text::parallel_test_setup(&clean, "f ");
        let at_mid = |line: &str| put(&format!("{line}\r\n"));
        let variants = [
            clean.clone(),
            at_mid("f -1 -2 -3"),
            at_mid("f 1 2 60000"),
            at_mid("f 1 2 99999999"),
            at_mid("f 0 1 2"),
            at_mid("v 1 2 x"),
            at_mid("f +1 2 3"),
            at_mid("v 1 2 3 1.0"),
        ];
        pool.install(|| {
            assert!(read_parallel(clean.as_bytes()).is_some());
            for (i, v) in variants.iter().enumerate() {
                let parallel = outcome(read(v.as_bytes(), "t.obj"));
                let serial = outcome(read_serial(v.as_bytes(), "t.obj"));
                assert_eq!(parallel, serial, "variant {i}");
                let taken = i == 0 || i + 2 >= variants.len();
                assert_eq!(read_parallel(v.as_bytes()).is_some(), taken, "variant {i}");
            }
        });
    }
}
