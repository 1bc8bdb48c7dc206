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
                if fast_face(&mut toks.clone(), &mut raw) {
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

/// A face line of plain 1-based indices of vertices already defined (`f 1 2 3`), read in one
/// pass into `raw`; `false` (and `raw` unchanged) for anything else — `v/vt/vn` corners,
/// negative or forward references, errors — which the general reader then handles.
#[inline]
fn fast_face(toks: &mut text::Tokens<'_>, raw: &mut RawMesh) -> bool {
    let nv = raw.positions.len() as u64;
    let start = raw.indices.len();
    while toks.skip_space() {
        match toks.next_u64() {
            Some(v) if (1..=nv).contains(&v) => raw.indices.push((v - 1) as u32),
            _ => {
                raw.indices.truncate(start);
                return false;
            }
        }
    }
    if raw.end_face().is_none() {
        raw.indices.truncate(start);
        return false;
    }
    true
}
