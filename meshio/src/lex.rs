//! The lexical layer shared by the OBJ and MTL readers: byte-order marks, logical lines (with `\` continuations
//! and CRLF), whitespace-separated tokens (a token starting with `#` ends the statement), and
//! numbers parsed straight from bytes.
//!
//! Numbers parse to exactly what `str::parse::<f32>` gives (the reference `tobj` uses it): the
//! common decimals take an exact fast path (an integer mantissa of at most 2^53 over a power of
//! ten up to 10^22, one correctly rounded division; [`float_prefix`]), everything else goes to
//! the standard library. Digit runs and token counts are read eight bytes at a time
//! ([`crate::swar`]).

use std::borrow::Cow;

use crate::swar;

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

/// The first physical line of `rest`: its text without `\n` or `\r\n`, and the number of bytes
/// it takes up, break included.
pub fn first_line(rest: &[u8]) -> (&[u8], usize) {
    let (line_len, advance) = match memchr::memchr(b'\n', rest) {
        Some(i) => (i, i + 1),
        None => (rest.len(), rest.len()),
    };
    let line = &rest[..line_len];
    (line.strip_suffix(b"\r").unwrap_or(line), advance)
}

/// Splits one physical line off `rest`: (the line without its break, whether it ends in `\`).
fn physical(rest: &mut &[u8]) -> (usize, bool) {
    let (line, advance) = first_line(rest);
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

/// The number of [`tokens`] on the first physical line of `text`, which must not be continued,
/// and the line's length with its break; counted eight bytes at a time.
///
/// Tokens are separated by spaces (and a carriage return, which ends a line before its line
/// feed, is a blank as in [`tokens`]). A line with a `#`, a tab or another control character is
/// counted by [`tokens`].
pub fn count_line_tokens(text: &[u8]) -> (usize, usize) {
    let mut count = 0;
    // The high bit of the byte before the word (the start counts as a blank), as bit 7.
    let mut blank_before = 0x80;
    let mut at = 0;
    while at < text.len() {
        // Past the end, a line break ends the line.
        let x = swar::word(&text[at..], b'\n');
        let breaks = swar::equal(x, b'\n');
        // The high bits of the bytes before the first line break.
        let line = match breaks {
            0 => swar::HIGH,
            _ => (((breaks & breaks.wrapping_neg()) >> 7) - 1) & swar::HIGH,
        };
        let odd = swar::below(x, b' ') ^ (breaks | swar::equal(x, b'\r')) | swar::equal(x, b'#');
        if odd & line != 0 {
            let (line, advance) = first_line(text);
            return (tokens(line).count(), advance);
        }
        // Here the blanks are spaces and carriage returns, and a line break ends the line.
        let blanks = swar::below(x, b' ' + 1);
        let starts = !blanks & line & (blanks << 8 | blank_before);
        // One bit per byte, summed into the top byte by the multiplication.
        count += ((starts >> 7).wrapping_mul(0x0101_0101_0101_0101) >> 56) as usize;
        if breaks != 0 {
            return (count, (at + swar::leading(breaks) + 1).min(text.len()));
        }
        blank_before = blanks >> 56;
        at += 8;
    }
    (count, text.len())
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

/// [`float_prefix`] of a whole token.
fn fast_f32(token: &[u8]) -> Option<f32> {
    float_prefix(token)
        .filter(|&(_, len)| len == token.len())
        .map(|(value, _)| value)
}

/// The number that `bytes` start with, read by the exact fast path, and its length: the
/// longest prefix of the form `[+-]digits[.digits]`. `None` where the fast path does not
/// apply (no digit, more than 2^53 as a mantissa, more than 22 digits after the point, a
/// halfway or non-normal result); the caller checks what follows the number.
///
/// The digits are an integer mantissa m and the point a power of ten 10^k. With m ≤ 2^24 and
/// k ≤ 10 both are exact in `f32`, so one division rounds correctly. Otherwise, with m ≤ 2^53
/// and k ≤ 22 both are exact in `f64`: the quotient rounded to `f64` then rounds to the right
/// `f32`, unless it is itself halfway between two `f32`s. (No halfway point can lie strictly
/// between the exact quotient and its `f64`, since a halfway point of `f32` is an `f64`
/// itself.) That case, and results outside the normal `f32` range, go to the standard library.
pub fn float_prefix(bytes: &[u8]) -> Option<(f32, usize)> {
    const POW10: [f64; 23] = [
        1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
        1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
    ];
    let (negative, mut len) = match bytes.first() {
        Some(b'-') => (true, 1),
        Some(b'+') => (false, 1),
        _ => (false, 0),
    };
    let (whole, whole_digits) = digit_run(&bytes[len..])?;
    len += whole_digits;
    let (fraction, k) = if bytes.get(len) == Some(&b'.') {
        let (fraction, k) = digit_run(&bytes[len + 1..])?;
        len += 1 + k;
        (fraction, k)
    } else {
        (0, 0)
    };
    if whole_digits + k == 0 {
        return None;
    }
    // The digits as one integer; past 2^53 (a whole part times 10^16 or more is) it is left to
    // the standard library.
    let mantissa = match whole {
        0 => fraction,
        _ => whole
            .checked_mul(10u64.checked_pow(u32::try_from(k).ok()?)?)?
            .checked_add(fraction)?,
    };
    if mantissa > 1 << 53 {
        return None;
    }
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
    Some((if negative { -magnitude } else { magnitude }, len))
}

/// Parses a face vertex `v`, `v/vt`, `v//vn` or `v/vt/vn` (integers, possibly negative) in one
/// scan; `None` if malformed.
pub fn parse_slashed(token: &[u8]) -> Option<[Option<i64>; 3]> {
    slashed_prefix(token)
        .filter(|&(_, len)| len == token.len())
        .map(|(corner, _)| corner)
}

/// The face vertex that `bytes` start with, and its length: the longest prefix made of digits,
/// signs and slashes, which must be a well-formed face vertex. The caller checks what follows.
pub fn slashed_prefix(bytes: &[u8]) -> Option<([Option<i64>; 3], usize)> {
    let mut out = [None; 3];
    let mut part = 0;
    let mut value: i64 = 0;
    let mut negative = false;
    let mut digits = 0usize;
    let mut sign_allowed = true;
    let mut len = 0;
    for &b in bytes {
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
            _ => break,
        }
        len += 1;
    }
    out[part] = finish(value, negative, digits, part)?;
    Some((out, len))
}

/// The unsigned integer of at most 18 digits that `bytes` start with, and its length: the
/// common face vertex, a plain position index. `None` without a digit or with more than 18.
pub fn index_prefix(bytes: &[u8]) -> Option<(i64, usize)> {
    let (value, len) = digit_run(bytes)?;
    // At most 2^53, so the value fits.
    (1..=18).contains(&len).then_some((value as i64, len))
}

/// The value of the run of ASCII digits that `bytes` start with (none: 0), and its length,
/// read eight digits at a time; `None` once the value passes 2^53.
fn digit_run(bytes: &[u8]) -> Option<(u64, usize)> {
    const POW10: [u64; 9] = [
        1,
        10,
        100,
        1_000,
        10_000,
        100_000,
        1_000_000,
        10_000_000,
        100_000_000,
    ];
    let (mut value, mut len) = (0u64, 0);
    loop {
        let (digits, n) = swar::digits(swar::word(&bytes[len..], 0));
        // A value of 1 or more times 10^8 that overflows is past 2^53 as well.
        value = value.checked_mul(POW10[n])?.checked_add(digits)?;
        if value > 1 << 53 {
            return None;
        }
        len += n;
        if n < 8 {
            return Some((value, len));
        }
    }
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
    fn line_tokens_are_counted_as_they_are_iterated() {
        let alphabet = b"  \t#a1\r\x0b\x0c\xc3/\n";
        let mut state = 0x1234_5678_9abc_def1u64;
        let (mut counted, mut lines) = (0, 0);
        for _ in 0..20_000 {
            xorshift(&mut state);
            let len = (state % 40) as usize;
            let mut r = state;
            let text: Vec<u8> = (0..len)
                .map(|_| {
                    xorshift(&mut r);
                    // Mostly digits and spaces, as faces are.
                    if r.is_multiple_of(4) {
                        alphabet[(r >> 2) as usize % alphabet.len()]
                    } else {
                        b"1 "[(r >> 3) as usize % 2]
                    }
                })
                .collect();
            let (line, advance) = first_line(&text);
            let want = (tokens(line).count(), advance);
            assert_eq!(count_line_tokens(&text), want, "{text:?}");
            counted += want.0;
            lines += usize::from(advance < text.len());
        }
        assert!(
            counted > 50_000 && lines > 5_000,
            "{counted} tokens, {lines} lines"
        );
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
