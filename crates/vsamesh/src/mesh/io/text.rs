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
        let (line, consumed) = match memchr::memchr(b'\n', self.rest) {
            Some(i) => (&self.rest[..i], i + 1),
            None => (self.rest, self.rest.len()),
        };
        self.rest = &self.rest[consumed..];
        self.offset += consumed;
        self.line += 1;
        Some((self.line, line.strip_suffix(b"\r").unwrap_or(line)))
    }
}

/// Smallest text body read in parallel chunks ([`read_lines_parallel`]): below it the chunks
/// cost more than they save.
pub const PARALLEL_BODY: usize = 1 << 20;

/// Reads the `lines` lines of `body` (any number with `None`) in chunks on the rayon threads:
/// the body is cut into one chunk per thread at the start of a line `starts` accepts (the
/// first such line past each even share of the bytes; any line with `|_| true`), the newlines of each chunk are
/// counted to give the number (0-based) of its first line, and each chunk's lines go to
/// `read(number, line, part)` (the line without its `\n` or `\r\n`) into the chunk's own `P`.
/// The parts come back in chunk order, so a caller that joins them in that order gets the same
/// arrays whatever the number of chunks. `None` when it does not apply — one thread, a body
/// under [`PARALLEL_BODY`], a line count that is not `lines` (blank lines, data after the last
/// one, a truncated file) — or when `read` refuses a line: the caller then reads the body
/// serially, and reports the error.
pub fn read_lines_parallel<P: Default + Send>(
    body: &[u8],
    lines: Option<usize>,
    starts: impl Fn(&[u8]) -> bool,
    read: impl Fn(usize, &[u8], &mut P) -> bool + Sync,
) -> Option<Vec<P>> {
    use rayon::prelude::*;
    let threads = rayon::current_num_threads();
    if threads < 2 || body.len() < PARALLEL_BODY {
        return None;
    }
    let mut cuts = vec![0];
    for k in 1..threads {
        let mut at = (body.len() * k / threads).max(*cuts.last().unwrap_or(&0));
        // the start of the next line `starts` takes
        let cut = loop {
            let Some(i) = memchr::memchr(b'\n', &body[at..]) else {
                break None;
            };
            at += i + 1;
            let line = &body[at..];
            if starts(&line[..memchr::memchr(b'\n', line).unwrap_or(line.len())]) {
                break Some(at);
            }
        };
        match cut {
            Some(at) => cuts.push(at),
            None => break,
        }
    }
    cuts.push(body.len());
    cuts.dedup();
    let chunks: Vec<&[u8]> = cuts.windows(2).map(|w| &body[w[0]..w[1]]).collect();
    let counts: Vec<usize> = chunks
        .par_iter()
        .map(|c| memchr::memchr_iter(b'\n', c).count())
        .collect();
    let mut first = Vec::with_capacity(chunks.len());
    let mut total = 0;
    for &n in &counts {
        first.push(total);
        total += n;
    }
    // a last line without a newline counts too
    let open = body.last().is_some_and(|&b| b != b'\n');
    if lines.is_some_and(|n| total + usize::from(open) != n) {
        return None;
    }
    chunks
        .par_iter()
        .zip(first)
        .map(|(chunk, first)| {
            let mut part = P::default();
            for (i, (_, line)) in Lines::new(chunk).enumerate() {
                if !read(first + i, line, &mut part) {
                    return None;
                }
            }
            Some(part)
        })
        .collect()
}

/// ASCII whitespace as the text formats mean it (space, tab, CR, vertical tab, form feed).
#[inline]
pub fn is_space(b: u8) -> bool {
    SPACE[usize::from(b)]
}

/// [`is_space`] as a table: one load per byte in the tokenizer's loops.
static SPACE: [bool; 256] = {
    let mut t = [false; 256];
    t[b' ' as usize] = true;
    let mut b = b'\t';
    while b <= b'\r' {
        t[b as usize] = true;
        b += 1;
    }
    t
};

/// The part of a line before a `#` comment.
#[inline]
pub fn strip_comment(line: &[u8]) -> &[u8] {
    match line.iter().position(|&b| b == b'#') {
        Some(i) => &line[..i],
        None => line,
    }
}

/// Reads three coordinates with [`Tokens::next_f64`], for the fast paths of the readers
/// (`None` when any is missing or not a short finite number: the slow path then reports why).
#[inline]
pub fn fast_point(toks: &mut Tokens<'_>) -> Option<[f64; 3]> {
    Some([toks.next_f64()?, toks.next_f64()?, toks.next_f64()?])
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
        let r = self.rest;
        let mut i = 0;
        while i < r.len() && is_space(r[i]) {
            i += 1;
        }
        if i == r.len() {
            self.rest = &[];
            return None;
        }
        let start = i;
        while i < r.len() && !is_space(r[i]) {
            i += 1;
        }
        self.rest = &r[i..];
        Some(&r[start..i])
    }
}

impl Tokens<'_> {
    /// Skips leading whitespace; whether anything is left.
    #[inline]
    pub fn skip_space(&mut self) -> bool {
        let r = self.rest;
        let mut i = 0;
        while i < r.len() && is_space(r[i]) {
            i += 1;
        }
        self.rest = &r[i..];
        !self.rest.is_empty()
    }

    /// The next token as a finite `f64` (as [`parse_f64`]), read in one pass when it is a short
    /// decimal; `None` when there is no token or it is not such a number (the token is then
    /// consumed: callers fall back to a slower reader that reports why).
    #[inline]
    pub fn next_f64(&mut self) -> Option<f64> {
        if !self.skip_space() {
            return None;
        }
        let r = self.rest;
        let (neg, mut i) = match r[0] {
            b'-' => (true, 1),
            b'+' => (false, 1),
            _ => (false, 0),
        };
        let first = i;
        let mut m: u64 = 0;
        // wraps only past 19 significant digits, which are refused below
        while let Some(d) = r.get(i).map(|b| b.wrapping_sub(b'0')).filter(|&d| d <= 9) {
            m = m.wrapping_mul(10).wrapping_add(u64::from(d));
            i += 1;
        }
        let mut digits = i - first;
        let mut frac = 0;
        if r.get(i) == Some(&b'.') {
            i += 1;
            let start = i;
            while let Some(d) = r.get(i).map(|b| b.wrapping_sub(b'0')).filter(|&d| d <= 9) {
                m = m.wrapping_mul(10).wrapping_add(u64::from(d));
                i += 1;
            }
            frac = i - start;
            digits += frac;
        }
        // significant digits: leading zeros do not count (looked at only for long tokens)
        let significant = if digits <= 19 {
            digits
        } else {
            let zeros = r[first..i]
                .iter()
                .take_while(|&&b| b == b'0' || b == b'.')
                .filter(|&&b| b == b'0')
                .count();
            digits - zeros
        };
        // Clinger's exact case (see parse_f64_exact), ended by whitespace or the line's end
        if digits > 0
            && significant <= 19
            && m <= 1 << 53
            && frac <= 22
            && r.get(i).is_none_or(|&b| is_space(b))
        {
            self.rest = &r[i..];
            let v = m as f64 / EXACT_POW10[frac];
            return Some(if neg { -v } else { v });
        }
        // longer numbers: the general reader, on the token in place
        match fast_float2::parse_partial::<f64, _>(r) {
            Ok((v, n)) if v.is_finite() && r.get(n).is_none_or(|&b| is_space(b)) => {
                self.rest = &r[n..];
                Some(v)
            }
            _ => {
                self.next();
                None
            }
        }
    }

    /// The next token as a non-negative decimal integer (as [`parse_u64`]) in one pass; `None`
    /// when there is none or it is something else (the token is then consumed).
    #[inline]
    pub fn next_u64(&mut self) -> Option<u64> {
        if !self.skip_space() {
            return None;
        }
        let r = self.rest;
        let mut i = 0;
        let mut v: u64 = 0;
        while let Some(d) = r.get(i).map(|b| b.wrapping_sub(b'0')).filter(|&d| d <= 9) {
            // wraps only past 19 digits, which are refused below
            v = v.wrapping_mul(10).wrapping_add(u64::from(d));
            i += 1;
        }
        if i > 0 && i <= 18 && r.get(i).is_none_or(|&b| is_space(b)) {
            self.rest = &r[i..];
            return Some(v);
        }
        parse_u64(self.next()?)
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

/// Parses a finite `f64` (decimal or exponent notation, optional sign), correctly rounded:
/// the same bits as `str::parse`. Short decimals (the common case of mesh files) take Clinger's
/// exact path inline; the others go to the `fast-float2` crate (Eisel–Lemire, then big-decimal
/// arithmetic), which needs no UTF-8 check.
#[inline]
pub fn parse_f64(tok: &[u8]) -> Result<f64, NumError> {
    if let Some(v) = parse_f64_exact(tok) {
        return Ok(v);
    }
    match fast_float2::parse::<f64, _>(tok) {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(NumError::NonFinite(v)),
        Err(_) => not_a_number(tok),
    }
}

/// Powers of ten that are exact in `f64`.
const EXACT_POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Clinger's fast path (W. D. Clinger, "How to read floating point numbers accurately",
/// PLDI 1990), the one the standard library and fast_float try first: a token
/// `[+-]digits[.digits]` whose digits make an integer `m ≤ 2⁵³` with at most 22 of them after
/// the point is `m / 10^frac`, both operands exact, so the one IEEE division gives the
/// correctly rounded value. Leading zeros do not count against `m` (`-0.050337500870227814`
/// is `50337500870227814 / 10^18`); at most 19 significant digits are read, so `m` cannot
/// overflow. `None` for anything else (exponents, more digits, malformed).
#[inline]
fn parse_f64_exact(tok: &[u8]) -> Option<f64> {
    let (neg, digits) = match tok.first()? {
        b'-' => (true, &tok[1..]),
        b'+' => (false, &tok[1..]),
        _ => (false, tok),
    };
    let mut m: u64 = 0;
    let (mut count, mut sig, mut started) = (0usize, 0usize, false);
    let (mut point, mut frac) = (false, 0usize);
    for &b in digits {
        let d = b.wrapping_sub(b'0');
        if d <= 9 {
            // wraps only past 19 significant digits, which are refused below
            m = m.wrapping_mul(10).wrapping_add(u64::from(d));
            started |= d != 0;
            sig += usize::from(started);
            count += 1;
            frac += usize::from(point);
        } else if b == b'.' && !point {
            point = true;
        } else {
            return None;
        }
    }
    // m ≤ 2⁵³ is exact, and so is 10^frac for frac ≤ 22
    if count == 0 || sig > 19 || m > 1 << 53 || frac > 22 {
        return None;
    }
    let v = m as f64 / EXACT_POW10[frac];
    Some(if neg { -v } else { v })
}

/// Why a token that does not parse is no number: a spelling of NaN or infinity (`-nan(ind)`,
/// `1.#IND`, `1.#INF`) or anything else.
#[cold]
fn not_a_number(tok: &[u8]) -> Result<f64, NumError> {
    let lower = tok.to_ascii_lowercase();
    let has = |pat: &[u8]| lower.windows(pat.len()).any(|w| w == pat);
    if has(b"nan") || has(b"inf") || has(b"#ind") {
        Err(NumError::NonFinite(f64::NAN))
    } else {
        Err(NumError::Bad)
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

/// For the tests of the parallel readers: `clean` (a file over [`PARALLEL_BODY`]) with a text
/// put in at the first `mark` past its middle, and a pool of two threads to read on.
#[cfg(test)]
pub(crate) fn parallel_test_setup<'a>(
    clean: &'a str,
    mark: &str,
) -> (impl Fn(&str) -> String + 'a, rayon::ThreadPool) {
    assert!(clean.len() > PARALLEL_BODY);
    let half = clean.len() / 2;
    let mid = half + clean[half..].find(mark).unwrap();
    let at_mid = move |text: &str| format!("{}{text}{}", &clean[..mid], &clean[mid..]);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    (at_mid, pool)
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

    /// The same values as the standard library, and the same tokens refused.
    #[test]
    fn floats_match_the_standard_library() {
        let fixed = [
            "0",
            "-0",
            "+0",
            "-0.0",
            "1",
            "1.",
            ".5",
            "-.5",
            "1.e5",
            "1e5",
            "1E+5",
            "1e-5",
            "0.032027",
            "-0.0503644",
            "9007199254740992",
            "9007199254740993",
            "1e22",
            "1e23",
            "1e-22",
            "1e-23",
            "123456789012345678",
            "1234567890123456789",
            "12345678901234567890",
            "0.1",
            "0.3",
            "3.141592653589793",
            "-0.35444599999999998",
            "2.718281828459045e-3",
            "1e",
            "1e+",
            "e5",
            ".",
            "-",
            "+",
            "",
            "1.5x",
            "1..5",
            "1e5.0",
            "--1",
            "+-1",
            "0x10",
            "1_0",
            "00000000000000000001",
            "1e0004",
            "1e00004",
            "4.9406564584124654e-324",
            "2.4703282292062327e-324",
            "1.7976931348623157e308",
            "1e-400",
            "1e400",
            "1.00000000000000011102230246251565404236316680908203125",
            // leading zeros beyond 19 digits in all: still the exact path
            "-0.050337500870227814",
            "0.032026998698711395",
            "0000000000000000000000000001.5",
            "0.0000000000000000000001",
            "0.00000000000000000000001",
            "-000.0000000000000000000009007199254740992",
            "0.00000000000000000009007199254740993",
            "00000000000000000000.",
            "0.0000000000000000000000",
            "1.2.3",
            "0.1.",
        ];
        let check = |t: &str| {
            let std = t
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .map(f64::to_bits);
            assert_eq!(parse_f64(t.as_bytes()).ok().map(f64::to_bits), std, "{t:?}");
        };
        fixed.into_iter().for_each(check);
        // a deterministic sweep of mantissas, exponents and spellings
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for i in 0..100_000u64 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let m = x >> (x % 50);
            let e = (x >> 56) as i32 % 40 - 20;
            let t = match i % 6 {
                0 => format!("{m}e{e}"),
                1 => format!("-{}", m as f64 * 10f64.powi(e)),
                2 => format!("{:.*}", (i % 18) as usize, m as f64 / 1e6),
                3 => format!("{:.17}", f64::from_bits(x) % 1e3),
                // leading zeros before up to 20 significant digits (the exact path's limits)
                4 => format!(
                    "-{}0.{}{}",
                    "0".repeat((x >> 60) as usize),
                    "0".repeat((i / 6 % 24) as usize),
                    m >> (x >> 58 & 15)
                ),
                _ => format!("{}.{:07}", m % 1000, x % 10_000_000),
            };
            check(&t);
        }
    }

    /// The one-pass readers give what the token readers give, or decline.
    #[test]
    fn one_pass_readers_agree_with_the_token_readers() {
        let lines = [
            "0.032027 0.056575 -0.0503644 ",
            "-0.35444599999999998 0.351858 0.21984200000000001",
            "1e5 +2 .5",
            "1. -0 00012",
            "3 17 4 99999",
            "1.5x 2 3",
            "nan 1 2",
            "inf",
            "12345678901234567890 1",
            "+7 -1 2",
            "1e999 4",
            "-0.050337500870227814 0.0000000000000000000001 0000000000000000000000000001.5",
            "0.00000000000000000000001 -000.0000000000000000000009007199254740992",
            "0x10 5",
            "  \t 9\r",
        ];
        for line in lines {
            let mut a = tokens(line.as_bytes());
            for tok in tokens(line.as_bytes()) {
                assert_eq!(
                    a.clone().next_f64(),
                    parse_f64(tok).ok(),
                    "{line:?} {tok:?}"
                );
                assert_eq!(a.next_u64(), parse_u64(tok), "{line:?} {tok:?}");
            }
            assert!(!a.skip_space(), "{line:?}");
        }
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
