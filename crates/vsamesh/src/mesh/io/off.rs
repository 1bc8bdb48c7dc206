//! OFF reader (Geomview's Object File Format, as documented in the Geomview manual, §"OFF").
//!
//! * Header keyword `[ST][C][N]OFF` (`OFF`, `COFF`, `NOFF`, `CNOFF`, `STOFF`, …): texture
//!   coordinates, colours and normals after a vertex's 3 coordinates are ignored. `4OFF`,
//!   `nOFF` and `OFF BINARY` are rejected as unsupported. A missing keyword is accepted when the
//!   first line holds the counts.
//! * Counts `#V #F [#E]` on the keyword line or the next one; the edge count is ignored.
//! * One vertex per line, then one face per line: `n i₁ … iₙ [colour]`, 0-based indices.
//! * `#` comments anywhere; blank lines anywhere. Data after the declared faces is an error.

use super::text::{self, Lines, NumError};
use super::{check_count, Encoding, IoError, Location, RawMesh};

/// Whether `tok` is an OFF header keyword (any prefix combination).
pub(crate) fn is_keyword(tok: &[u8]) -> bool {
    keyword(tok).is_some()
}

/// Splits a keyword into `(four_d, n_d)` flags, or `None` if it is not one.
fn keyword(tok: &[u8]) -> Option<(bool, bool)> {
    let mut t = tok;
    for prefix in [&b"ST"[..], b"C", b"N"] {
        t = t.strip_prefix(prefix).unwrap_or(t);
    }
    let four = t.first() == Some(&b'4');
    if four {
        t = &t[1..];
    }
    let n = t.first() == Some(&b'n');
    if n {
        t = &t[1..];
    }
    (t == b"OFF").then_some((four, n))
}

pub(crate) fn read(bytes: &[u8], name: &str) -> Result<RawMesh, IoError> {
    let bytes = text::strip_bom(bytes);
    let mut lines = Lines::new(bytes);
    let file = || name.to_owned();
    let Some((first_no, first)) = lines.next_content(true) else {
        return Err(IoError::Empty {
            file: file(),
            vertices: 0,
            faces: 0,
        });
    };
    // the counts: after the keyword on its line, or on the next content line
    let mut toks = text::tokens(first);
    let mut counts_line = first_no;
    let mut counts = toks.clone();
    if let Some(key) = toks.next() {
        if keyword(key).is_none() && text::parse_u64(key).is_none() {
            return Err(IoError::Malformed {
                file: file(),
                at: Location::line(first_no),
                detail: format!("expected the OFF keyword, found {:?}", text::show(key)),
            });
        }
        if let Some((four, n)) = keyword(key) {
            if four || n {
                return Err(IoError::UnsupportedProperty {
                    file: file(),
                    at: Location::line(first_no),
                    detail: format!("{} (only 3D OFF is read)", text::show(key)),
                });
            }
            if toks.clone().next() == Some(b"BINARY") {
                return Err(IoError::UnsupportedProperty {
                    file: file(),
                    at: Location::line(first_no),
                    detail: "binary OFF".to_owned(),
                });
            }
            counts = toks;
            if counts.clone().next().is_none() {
                let Some((no, line)) = lines.next_content(true) else {
                    return Err(IoError::Truncated {
                        file: file(),
                        at: Location::line(lines.line()),
                        detail: "no vertex and face counts after the OFF keyword".to_owned(),
                    });
                };
                counts_line = no;
                counts = text::tokens(line);
            }
        }
    }
    let at = Location::line(counts_line);
    let mut count = |what: &'static str| -> Result<u64, IoError> {
        let tok = counts.next().ok_or_else(|| IoError::Malformed {
            file: file(),
            at: at.clone(),
            detail: format!("missing the number of {what} in the OFF header"),
        })?;
        text::parse_u64(tok).ok_or_else(|| IoError::BadNumber {
            file: file(),
            at: at.clone(),
            token: text::show(tok),
            expected: "a count",
        })
    };
    let nv = count("vertices")?;
    let nf = count("faces")?;
    let remaining = bytes.len() - lines.offset();
    // the shortest vertex line is "0 0 0\n", the shortest face line "0\n"
    let (nv, cap_v) = check_count(name, &at, "vertices", nv, 6, remaining)?;
    let (nf, cap_f) = check_count(name, &at, "faces", nf, 2, remaining)?;
    let least = nv as u64 * 6 + nf as u64 * 2;
    if least > remaining as u64 + 1 {
        return Err(IoError::Truncated {
            file: file(),
            at,
            detail: format!(
                "the header declares {nv} vertices and {nf} faces, at least {least} bytes, \
                 but only {remaining} bytes follow"
            ),
        });
    }
    let mut raw = RawMesh::with_capacity(cap_v, cap_f);
    raw.encoding = Encoding::Ascii;
    if read_parallel(&bytes[lines.offset()..], nv, nf, &mut raw) {
        return Ok(raw);
    }

    for i in 0..nv {
        let Some((no, line)) = lines.next_content(true) else {
            return Err(truncated(name, lines.line(), "vertices", i, nv));
        };
        let mut toks = text::tokens(line);
        // the common case in one pass; anything else is read (and reported) below
        if let Some(p) = text::fast_point(&mut toks.clone()) {
            raw.positions.push(p);
            continue;
        }
        let mut p = [0.0; 3];
        for (d, c) in p.iter_mut().enumerate() {
            let tok = toks.next().ok_or_else(|| IoError::CountMismatch {
                file: file(),
                at: Location::text("vertex", i, no),
                detail: format!("a vertex needs 3 coordinates, found {d}"),
            })?;
            *c = match text::parse_f64(tok) {
                Ok(v) => v,
                Err(NumError::NonFinite(value)) => {
                    return Err(IoError::NonFinite {
                        file: file(),
                        at: Location::text("vertex", i, no),
                        value,
                    })
                }
                Err(NumError::Bad) => {
                    return Err(IoError::BadNumber {
                        file: file(),
                        at: Location::text("vertex", i, no),
                        token: text::show(tok),
                        expected: "a coordinate",
                    })
                }
            };
        }
        raw.positions.push(p);
    }

    for i in 0..nf {
        let Some((no, line)) = lines.next_content(true) else {
            return Err(truncated(name, lines.line(), "faces", i, nf));
        };
        let at = || Location::text("face", i, no);
        let mut toks = text::tokens(line);
        if fast_face(&mut toks.clone(), nv as u64, &mut raw) {
            continue;
        }
        let tok = toks.next().unwrap_or_default();
        let n = text::parse_u64(tok).ok_or_else(|| IoError::BadNumber {
            file: file(),
            at: at(),
            token: text::show(tok),
            expected: "a vertex count",
        })?;
        for j in 0..n {
            let tok = toks.next().ok_or_else(|| IoError::CountMismatch {
                file: file(),
                at: at(),
                detail: format!("the face declares {n} vertices, the line holds {j}"),
            })?;
            let index = text::parse_i64(tok).ok_or_else(|| IoError::BadNumber {
                file: file(),
                at: at(),
                token: text::show(tok),
                expected: "a vertex index",
            })?;
            if index < 0 || index >= nv as i64 {
                return Err(IoError::IndexOutOfRange {
                    file: file(),
                    at: at(),
                    index,
                    vertices: nv,
                });
            }
            raw.indices.push(index as u32);
        }
        raw.end_face().ok_or_else(|| IoError::AbsurdCount {
            file: file(),
            at: at(),
            what: "face corners",
            count: raw.indices.len() as u64,
            max: u32::MAX as u64,
        })?;
    }
    if let Some((no, _)) = lines.next_content(true) {
        return Err(IoError::CountMismatch {
            file: file(),
            at: Location::line(no),
            detail: format!("data after the {nv} vertices and {nf} faces the header declares"),
        });
    }
    Ok(raw)
}

/// Reads the `nv` vertex lines and `nf` face lines of `body` in parallel chunks
/// ([`text::read_lines_parallel`]) by the one-pass readers, joined in chunk order into `raw`.
/// `false`, with `raw` untouched, when it does not apply or any line is not one they take whole
/// (a comment, a blank or malformed line, an index out of range, data after the faces): the
/// serial reader then reads the body and reports the error, so errors are unchanged.
fn read_parallel(body: &[u8], nv: usize, nf: usize, raw: &mut RawMesh) -> bool {
    let parts = text::read_lines_parallel(
        body,
        Some(nv + nf),
        |_| true,
        |n, line, part: &mut RawMesh| {
            if part.offsets.is_empty() {
                part.offsets.push(0);
            }
            // comments are cut by the serial reader only
            if memchr::memchr(b'#', line).is_some() {
                return false;
            }
            let mut toks = text::tokens(line);
            if n < nv {
                let Some(p) = text::fast_point(&mut toks) else {
                    return false;
                };
                part.positions.push(p);
                true
            } else {
                fast_face(&mut toks, nv as u64, part)
            }
        },
    );
    let Some(parts) = parts else {
        return false;
    };
    // every offset must fit u32, as `end_face` checks
    let corners: usize = parts.iter().map(|p| p.indices.len()).sum();
    if u32::try_from(corners).is_err() {
        return false;
    }
    for part in parts {
        raw.positions.extend_from_slice(&part.positions);
        raw.append_faces(&part, |i| i);
    }
    true
}

fn truncated(name: &str, line: usize, what: &str, found: usize, declared: usize) -> IoError {
    IoError::Truncated {
        file: name.to_owned(),
        at: Location::line(line),
        detail: format!("the file ends after {found} of the {declared} {what} the header declares"),
    }
}

/// A face line `n i₁ … iₙ [colour…]` with every index in `0..nv`, read in one pass into `raw`;
/// `false` (and `raw` unchanged) for anything else, which the general reader then reports.
#[inline]
fn fast_face(toks: &mut text::Tokens<'_>, nv: u64, raw: &mut RawMesh) -> bool {
    let Some(n) = toks.next_u64() else {
        return false;
    };
    let start = raw.indices.len();
    for _ in 0..n {
        match toks.next_u64() {
            Some(v) if v < nv => raw.indices.push(v as u32),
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
