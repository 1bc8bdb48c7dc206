//! Byte-level text scanning shared by the text readers: numbered lines, whitespace tokens,
//! numbers. Works on `&[u8]` so that non-UTF-8 bytes are an ordinary parse error, never a
//! panic, and no line is copied.

/// Removes a UTF-8 byte-order mark.
pub fn strip_bom(bytes: &[u8]) -> &[u8] {
    bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes)
}

/// Lines of a byte slice with their 1-based numbers, without the `\n` or `\r\n` ending.
pub struct Lines<'a> {
    rest: &'a [u8],
    line: usize,
    /// Offset of `rest` from the start of the slice given to [`Lines::new`].
    offset: usize,
}

impl<'a> Lines<'a> {
    /// Lines of `bytes`, numbered from 1.
    pub fn new(bytes: &'a [u8]) -> Self {
        Self::starting_at(bytes, 1)
    }

    /// Lines of `bytes`, the first one numbered `line`.
    pub fn starting_at(bytes: &'a [u8], line: usize) -> Self {
        Self {
            rest: bytes,
            line: line.saturating_sub(1),
            offset: 0,
        }
    }

    /// Number of the last line returned (0 before the first).
    pub fn line(&self) -> usize {
        self.line
    }

    /// Byte offset, from the start of the slice, of what has not been returned yet.
    pub fn offset(&self) -> usize {
        self.offset
    }

    /// The next line holding a token once `#` comments are cut (when `comments`), or `None`
    /// at the end.
    pub fn next_content(&mut self, comments: bool) -> Option<(usize, &'a [u8])> {
        for (n, line) in self.by_ref() {
            let line = if comments { strip_comment(line) } else { line };
            if line.iter().any(|b| !is_space(*b)) {
                return Some((n, line));
            }
        }
        None
    }
}

impl<'a> Iterator for Lines<'a> {
    type Item = (usize, &'a [u8]);

    #[inline]
    fn next(&mut self) -> Option<Self::Item> {
        if self.rest.is_empty() {
            return None;
        }
        let (line, consumed) = match self.rest.iter().position(|&b| b == b'\n') {
            Some(i) => (&self.rest[..i], i + 1),
            None => (self.rest, self.rest.len()),
        };
        self.rest = &self.rest[consumed..];
        self.offset += consumed;
        self.line += 1;
        Some((self.line, line.strip_suffix(b"\r").unwrap_or(line)))
    }
}

/// ASCII whitespace as the text formats mean it (space, tab, CR, vertical tab, form feed).
#[inline]
pub fn is_space(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\r' | b'\n' | 0x0b | 0x0c)
}

/// The part of a line before a `#` comment.
#[inline]
pub fn strip_comment(line: &[u8]) -> &[u8] {
    match line.iter().position(|&b| b == b'#') {
        Some(i) => &line[..i],
        None => line,
    }
}

/// Whitespace-separated tokens of a line.
#[inline]
pub fn tokens(line: &[u8]) -> Tokens<'_> {
    Tokens { rest: line }
}

/// Iterator of [`tokens`].
#[derive(Clone)]
pub struct Tokens<'a> {
    rest: &'a [u8],
}

impl<'a> Iterator for Tokens<'a> {
    type Item = &'a [u8];

    #[inline]
    fn next(&mut self) -> Option<&'a [u8]> {
        let start = self.rest.iter().position(|&b| !is_space(b))?;
        let rest = &self.rest[start..];
        let end = rest.iter().position(|&b| is_space(b)).unwrap_or(rest.len());
        self.rest = &rest[end..];
        Some(&rest[..end])
    }
}

/// Why a token is not the number wanted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NumError {
    /// Not a number at all.
    Bad,
    /// A number, but NaN or infinite (including spellings like `-nan`, `1.#IND`).
    NonFinite(f64),
}

/// Parses a finite `f64` (decimal or exponent notation, optional sign).
#[inline]
pub fn parse_f64(tok: &[u8]) -> Result<f64, NumError> {
    let parsed = std::str::from_utf8(tok)
        .ok()
        .and_then(|s| s.parse::<f64>().ok());
    match parsed {
        Some(v) if v.is_finite() => Ok(v),
        Some(v) => Err(NumError::NonFinite(v)),
        None => {
            let lower = tok.to_ascii_lowercase();
            let has = |pat: &[u8]| lower.windows(pat.len()).any(|w| w == pat);
            if has(b"nan") || has(b"inf") || has(b"#ind") {
                Err(NumError::NonFinite(f64::NAN))
            } else {
                Err(NumError::Bad)
            }
        }
    }
}

/// Parses a decimal integer with optional sign; `None` on anything else or on overflow.
#[inline]
pub fn parse_i64(tok: &[u8]) -> Option<i64> {
    let (neg, digits) = match tok.first()? {
        b'-' => (true, &tok[1..]),
        b'+' => (false, &tok[1..]),
        _ => (false, tok),
    };
    if digits.is_empty() {
        return None;
    }
    let mut v: i64 = 0;
    for &b in digits {
        let d = b.wrapping_sub(b'0');
        if d > 9 {
            return None;
        }
        v = v.checked_mul(10)?.checked_add(i64::from(d))?;
    }
    Some(if neg { -v } else { v })
}

/// Parses a non-negative decimal integer.
#[inline]
pub fn parse_u64(tok: &[u8]) -> Option<u64> {
    parse_i64(tok).and_then(|v| u64::try_from(v).ok())
}

/// A token as text for an error message, cut to 40 characters.
pub fn show(tok: &[u8]) -> String {
    let s = String::from_utf8_lossy(tok);
    if s.chars().count() > 40 {
        let mut cut: String = s.chars().take(40).collect();
        cut.push('…');
        cut
    } else {
        s.into_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_handle_crlf_and_missing_final_newline() {
        let v: Vec<_> = Lines::new(b"a\r\nb\n\nc").collect();
        assert_eq!(
            v,
            vec![
                (1, &b"a"[..]),
                (2, &b"b"[..]),
                (3, &b""[..]),
                (4, &b"c"[..])
            ]
        );
    }

    #[test]
    fn numbers() {
        assert_eq!(parse_i64(b"-12"), Some(-12));
        assert_eq!(parse_i64(b"+7"), Some(7));
        assert_eq!(parse_i64(b"-"), None);
        assert_eq!(parse_i64(b"99999999999999999999"), None);
        assert_eq!(parse_u64(b"-1"), None);
        assert_eq!(parse_f64(b"1e-3"), Ok(1e-3));
        assert_eq!(parse_f64(b"1.5x"), Err(NumError::Bad));
        assert!(matches!(parse_f64(b"-nan"), Err(NumError::NonFinite(_))));
        assert!(matches!(parse_f64(b"inf"), Err(NumError::NonFinite(_))));
        assert!(matches!(parse_f64(b"1e999"), Err(NumError::NonFinite(_))));
        assert_eq!(
            tokens(b"  a\tbb  c ").collect::<Vec<_>>(),
            vec![b"a" as &[u8], b"bb", b"c"]
        );
    }
}
