//! The lexical layer shared by the OBJ and MTL readers: byte-order marks, logical lines (with `\` continuations
//! and CRLF), whitespace-separated tokens (a token starting with `#` ends the statement), and
//! numbers parsed straight from bytes.
//!
//! Numbers parse to exactly what `str::parse::<f32>` gives (the reference `tobj` uses it): the
//! common short decimals take an exact fast path (at most 2^24 as an integer mantissa and a power
//! of ten up to 10^10, both exact in `f32`, so one correctly rounded division or product is the
//! correctly rounded result), everything else goes to the standard library.

use std::borrow::Cow;

/// The text of a file as UTF-8 (or ASCII) bytes: a UTF-8 byte-order mark is skipped, and text
/// that starts with a UTF-16 byte-order mark (either byte order) is decoded into a UTF-8 copy
/// (unpaired surrogates become U+FFFD); anything else is passed on as it is.
pub fn utf8(bytes: &[u8]) -> Cow<'_, [u8]> {
    if let Some(rest) = bytes.strip_prefix(b"\xef\xbb\xbf") {
        return Cow::Borrowed(rest);
    }
    let big_endian = match bytes {
        [0xfe, 0xff, ..] => true,
        [0xff, 0xfe, ..] => false,
        _ => return Cow::Borrowed(bytes),
    };
    let units = bytes[2..].chunks_exact(2).map(|p| {
        let p = [p[0], p[1]];
        if big_endian {
            u16::from_be_bytes(p)
        } else {
            u16::from_le_bytes(p)
        }
    });
    let text: String = char::decode_utf16(units)
        .map(|c| c.unwrap_or(char::REPLACEMENT_CHARACTER))
        .collect();
    Cow::Owned(text.into_bytes())
}

/// One logical line: the 1-based number of its first physical line and its text without the
/// line break. Continued lines are joined with a space in place of `\` and the break.
pub struct Line<'a> {
    /// The 1-based number of the first physical line.
    pub number: u64,
    /// The text, without `\r\n` or `\n`.
    pub text: Cow<'a, [u8]>,
}

/// The logical lines of `bytes`, numbered from `first_line`.
pub struct Lines<'a> {
    rest: &'a [u8],
    next_number: u64,
}

impl<'a> Lines<'a> {
    /// Iterates over `bytes`, whose first line is line `first_line`.
    pub fn new(bytes: &'a [u8], first_line: u64) -> Self {
        Lines {
            rest: bytes,
            next_number: first_line,
        }
    }

    /// The number the next physical line would have (after the end: `first_line` plus the
    /// number of line breaks).
    pub fn next_number(&self) -> u64 {
        self.next_number
    }
}

/// Splits one physical line off `rest`: (the line without its break, whether it ends in `\`).
fn physical(rest: &mut &[u8]) -> (usize, bool) {
    let (line_len, advance) = match memchr::memchr(b'\n', rest) {
        Some(i) => (i, i + 1),
        None => (rest.len(), rest.len()),
    };
    let mut line = &rest[..line_len];
    if let [head @ .., b'\r'] = line {
        line = head;
    }
    let continued = line.last() == Some(&b'\\');
    let len = line.len() - usize::from(continued);
    *rest = &rest[advance..];
    (len, continued)
}

impl<'a> Iterator for Lines<'a> {
    type Item = Line<'a>;

    fn next(&mut self) -> Option<Line<'a>> {
        if self.rest.is_empty() {
            return None;
        }
        let number = self.next_number;
        let start = self.rest;
        let (len, mut continued) = physical(&mut self.rest);
        self.next_number += 1;
        if !continued {
            return Some(Line {
                number,
                text: Cow::Borrowed(&start[..len]),
            });
        }
        let mut joined = start[..len].to_vec();
        while continued && !self.rest.is_empty() {
            let part = self.rest;
            let (len, more) = physical(&mut self.rest);
            self.next_number += 1;
            joined.push(b' ');
            joined.extend_from_slice(&part[..len]);
            continued = more;
        }
        Some(Line {
            number,
            text: Cow::Owned(joined),
        })
    }
}

/// The end of the first chunk of `bytes` that is at least `at` long and ends after a line break
/// that is not continued (or the whole of `bytes`).
pub fn line_boundary_after(bytes: &[u8], at: usize) -> usize {
    let mut pos = at.min(bytes.len());
    while let Some(i) = memchr::memchr(b'\n', &bytes[pos..]) {
        let nl = pos + i;
        let mut before = &bytes[..nl];
        if let [head @ .., b'\r'] = before {
            before = head;
        }
        if before.last() != Some(&b'\\') {
            return nl + 1;
        }
        pos = nl + 1;
    }
    bytes.len()
}

/// Whitespace-separated tokens of a statement; a token beginning with `#` ends it.
pub fn tokens(text: &[u8]) -> Tokens<'_> {
    Tokens { rest: text }
}

/// The iterator of [`tokens`].
pub struct Tokens<'a> {
    rest: &'a [u8],
}

impl<'a> Iterator for Tokens<'a> {
    type Item = &'a [u8];

    fn next(&mut self) -> Option<&'a [u8]> {
        let rest = self.rest;
        let start = rest.iter().position(|b| !b.is_ascii_whitespace())?;
        if rest[start] == b'#' {
            self.rest = &[];
            return None;
        }
        let len = rest[start..]
            .iter()
            .position(u8::is_ascii_whitespace)
            .unwrap_or(rest.len() - start);
        self.rest = &rest[start + len..];
        Some(&rest[start..start + len])
    }
}

/// The statement's keyword and the text after it (trimmed), or `None` for a blank or comment line.
pub fn keyword(text: &[u8]) -> Option<(&[u8], &[u8])> {
    let text = text.trim_ascii_start();
    if text.is_empty() || text[0] == b'#' {
        return None;
    }
    let end = text
        .iter()
        .position(|b| b.is_ascii_whitespace())
        .unwrap_or(text.len());
    Some((&text[..end], text[end..].trim_ascii()))
}

/// A token as text, for error messages.
pub fn show(token: &[u8]) -> String {
    String::from_utf8_lossy(token).into_owned()
}

/// Parses a decimal floating-point token exactly as `str::parse::<f32>` does.
pub fn parse_f32(token: &[u8]) -> Option<f32> {
    fast_f32(token).or_else(|| std::str::from_utf8(token).ok()?.parse().ok())
}

/// The exact fast path for `[+-]digits[.digits]` with at most 19 digits and 22 after the point.
///
/// The digits are an integer mantissa m and the point a power of ten 10^k. With m ≤ 2^24 and
/// k ≤ 10 both are exact in `f32`, so one division rounds correctly. Otherwise, with m ≤ 2^53
/// and k ≤ 22 both are exact in `f64`: the quotient rounded to `f64` then rounds to the right
/// `f32`, unless it is itself halfway between two `f32`s. (No halfway point can lie strictly
/// between the exact quotient and its `f64`, since a halfway point of `f32` is an `f64`
/// itself.) That case, and results outside the normal `f32` range, go to the standard library.
fn fast_f32(token: &[u8]) -> Option<f32> {
    const POW10: [f64; 23] = [
        1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
        1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
    ];
    let (negative, digits) = match token {
        [b'-', rest @ ..] => (true, rest),
        [b'+', rest @ ..] => (false, rest),
        _ => (false, token),
    };
    let mut mantissa: u64 = 0;
    let mut fraction_digits: Option<usize> = None;
    let mut any_digit = false;
    for &b in digits {
        match b {
            b'0'..=b'9' => {
                mantissa = mantissa * 10 + u64::from(b - b'0');
                if mantissa > 1 << 53 {
                    return None;
                }
                any_digit = true;
                if let Some(n) = fraction_digits.as_mut() {
                    *n += 1;
                }
            }
            b'.' if fraction_digits.is_none() => fraction_digits = Some(0),
            _ => return None,
        }
    }
    if !any_digit {
        return None;
    }
    let k = fraction_digits.unwrap_or(0);
    let scale = *POW10.get(k)?;
    #[allow(clippy::cast_precision_loss)] // the mantissas are exact in the type used
    let magnitude = if mantissa <= 1 << 24 && k <= 10 {
        // Both operands are exact in f32, so the one division rounds correctly.
        mantissa as f32 / scale as f32
    } else {
        let q = mantissa as f64 / scale;
        // An f32 halfway point has 25 significant bits: the f64's lowest 28 bits are zero and
        // the 29th is one.
        let halfway = q.to_bits() & ((1 << 29) - 1) == 1 << 28;
        let normal = q == 0.0 || (f64::from(f32::MIN_POSITIVE)..=f64::from(f32::MAX)).contains(&q);
        if halfway || !normal {
            return None;
        }
        q as f32
    };
    Some(if negative { -magnitude } else { magnitude })
}

/// Parses a face vertex `v`, `v/vt`, `v//vn` or `v/vt/vn` (integers, possibly negative) in one
/// scan; `None` if malformed.
pub fn parse_slashed(token: &[u8]) -> Option<[Option<i64>; 3]> {
    let mut out = [None; 3];
    let mut part = 0;
    let mut value: i64 = 0;
    let mut negative = false;
    let mut digits = 0usize;
    let mut sign_allowed = true;
    for &b in token {
        match b {
            b'0'..=b'9' => {
                // At most 18 digits: no overflow of i64.
                digits += 1;
                if digits > 18 {
                    return None;
                }
                value = value * 10 + i64::from(b - b'0');
                sign_allowed = false;
            }
            b'-' | b'+' if sign_allowed => {
                negative = b == b'-';
                sign_allowed = false;
            }
            b'/' if part < 2 => {
                out[part] = finish(value, negative, digits, part)?;
                (part, value, negative, digits, sign_allowed) = (part + 1, 0, false, 0, true);
            }
            _ => return None,
        }
    }
    out[part] = finish(value, negative, digits, part)?;
    Some(out)
}

/// One part of a face vertex: required for the position, optional (empty) for the others.
fn finish(value: i64, negative: bool, digits: usize, part: usize) -> Option<Option<i64>> {
    match (digits, part) {
        (0, 0) => None,
        (0, _) if negative => None,
        (0, _) => Some(None),
        _ => Some(Some(if negative { -value } else { value })),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One step of Marsaglia's xorshift64: the tests' seeded random numbers.
    fn xorshift(state: &mut u64) {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
    }

    #[test]
    fn fast_floats_equal_the_standard_library() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut checked = 0;
        for _ in 0..200_000 {
            xorshift(&mut state);
            let digits = (state % 9) as usize;
            let value = (state >> 8) % 10u64.pow(digits as u32 + 1);
            let s = format!(
                "{}{:.*}",
                if state & 1 == 0 { "-" } else { "" },
                digits,
                value as f64 / 10f64.powi(digits as i32)
            );
            let want: f32 = s.parse().unwrap();
            assert_eq!(
                parse_f32(s.as_bytes()).map(f32::to_bits),
                Some(want.to_bits()),
                "{s}"
            );
            checked += usize::from(fast_f32(s.as_bytes()).is_some());
        }
        assert!(checked > 100_000, "fast path taken {checked} times");
        // Small values written with many digits after the point (as exporters print 5.7e-6),
        // long mantissas, and the f64 route's edges.
        let mut long = 0;
        for _ in 0..200_000 {
            xorshift(&mut state);
            let zeros = (state % 12) as usize;
            let digits = 1 + (state >> 4) as usize % 17;
            let value = (state >> 9) % 10u64.pow(digits as u32);
            let s = format!(
                "{}0.{}{value:0digits$}",
                if state & 2 == 0 { "-" } else { "" },
                "0".repeat(zeros)
            );
            let want: f32 = s.parse().unwrap();
            assert_eq!(
                parse_f32(s.as_bytes()).map(f32::to_bits),
                Some(want.to_bits()),
                "{s}"
            );
            long += usize::from(fast_f32(s.as_bytes()).is_some() && s.len() > 14);
        }
        assert!(long > 50_000, "the f64 route taken {long} times");
        for s in [
            "16777217",
            "16777217.0",
            "9007199254740993",
            "0.000000000000000000001",
            "340282356779733661637539395458142568448",
            "0.00000000000000000000000000000000000001",
        ] {
            assert_eq!(
                parse_f32(s.as_bytes()).map(f32::to_bits),
                s.parse::<f32>().ok().map(f32::to_bits),
                "{s}"
            );
        }
        for s in [
            "1e3", "-0", ".5", "5.", "+2.25", "nan", "inf", "1.5x", "", "-", ".", "1..2",
        ] {
            assert_eq!(
                parse_f32(s.as_bytes()).map(f32::to_bits),
                s.parse::<f32>().ok().map(f32::to_bits),
                "{s}"
            );
        }
    }

    #[test]
    fn face_vertices_parse_in_one_scan() {
        assert_eq!(parse_slashed(b"12"), Some([Some(12), None, None]));
        assert_eq!(parse_slashed(b"-3/4"), Some([Some(-3), Some(4), None]));
        assert_eq!(parse_slashed(b"1//-2"), Some([Some(1), None, Some(-2)]));
        assert_eq!(parse_slashed(b"1/2/3"), Some([Some(1), Some(2), Some(3)]));
        for bad in [
            "",
            "/1",
            "1/2/3/4",
            "1-",
            "x",
            "1/-",
            "--1",
            "99999999999999999999",
        ] {
            assert_eq!(parse_slashed(bad.as_bytes()), None, "{bad}");
        }
    }

    #[test]
    fn byte_order_marks_are_read() {
        assert_eq!(&*utf8(b"\xef\xbb\xbfv 1"), b"v 1");
        assert_eq!(&*utf8(b"\xfe\xff\0v\0 \x00\xe9"), "v é".as_bytes());
        assert_eq!(&*utf8(b"\xff\xfev\0 \0"), b"v ");
        assert_eq!(&*utf8(b"v 1\xff"), b"v 1\xff");
    }

    #[test]
    fn continued_lines_join_and_keep_their_first_number() {
        let text = b"v 1 \\\r\n 2 3\r\n# c\\\nf 1 2 3";
        let lines: Vec<(u64, Vec<u8>)> = Lines::new(text, 1)
            .map(|l| (l.number, l.text.into_owned()))
            .collect();
        assert_eq!(
            lines,
            vec![(1, b"v 1   2 3".to_vec()), (3, b"# c f 1 2 3".to_vec())]
        );
        assert_eq!(line_boundary_after(text, 0), 13);
        assert_eq!(line_boundary_after(text, 14), text.len());
    }
}
