//! Chunks without a `\`, which are nearly all chunks of a large file. With no line
//! continuation, every physical line is one statement. The statements that make up almost all
//! of such a file are read straight from the bytes, with no line or token iterator:
//! `v x y z`, `vt u v`, `vn x y z` and `f a b c …`.
//!
//! A fast path accepts a line only when its meaning is plain. That rules out anything after
//! the statement (a comment, a fourth coordinate), an exponent or another number that
//! [`lex::float_prefix`] leaves to the standard library, a separator other than spaces and
//! tabs, and any error. Every other line goes to the general statement reader, so each line
//! means what it means in any other chunk.

use super::{Census, Chunk, MISSING, zero_based};
use crate::error::MeshError;
use crate::lex;

impl Census {
    /// Counts the statements of `text`, which has no `\`.
    pub(super) fn count_plain(&mut self, text: &[u8]) {
        let mut rest = text;
        while !rest.is_empty() {
            let advance = match rest {
                [b'f', b' ', tokens @ ..] => {
                    let (count, advance) = lex::count_line_tokens(tokens);
                    self.counts.tris += (count as u64).saturating_sub(2);
                    2 + advance
                }
                _ => {
                    let (line, advance) = lex::first_line(rest);
                    let n = &mut self.counts;
                    match line {
                        [b'v', b' ', ..] => n.v += 1,
                        [b'v', b't', b' ', ..] => n.vt += 1,
                        [b'v', b'n', b' ', ..] => n.vn += 1,
                        _ => self.statement(line),
                    }
                    advance
                }
            };
            self.counts.lines += 1;
            rest = &rest[advance..];
        }
    }
}

impl Chunk<'_, '_> {
    /// Parses `text`, which has no `\` and whose first line is line `first_line`, or stops
    /// early once `moot()` says that an earlier chunk failed.
    pub(super) fn parse_plain(
        &mut self,
        text: &[u8],
        first_line: u64,
        moot: impl Fn() -> bool,
    ) -> Result<(), MeshError> {
        let mut rest = text;
        let mut number = first_line;
        while !rest.is_empty() {
            if number.is_multiple_of(4096) && moot() {
                return Ok(());
            }
            let fast = match rest {
                [b'v', b' ', ..] => plain_numbers(rest, 2).map(|(p, len)| {
                    self.push_vertex(p);
                    len
                }),
                [b'v', b't', b' ', ..] => plain_numbers(rest, 3).map(|(uv, len)| {
                    self.push_texcoord(uv);
                    len
                }),
                [b'v', b'n', b' ', ..] => plain_numbers(rest, 3).map(|(n, len)| {
                    self.push_normal(n);
                    len
                }),
                [b'f', b' ', ..] => self.plain_face(rest),
                _ => None,
            };
            let advance = match fast {
                Some(advance) => advance,
                None => {
                    let (line, advance) = lex::first_line(rest);
                    self.statement(line)
                        .map_err(|problem| self.plan.located(number, problem))?;
                    advance
                }
            };
            rest = &rest[advance..];
            number += 1;
        }
        Ok(())
    }

    /// The face at the start of `text` (its `f` included), triangulated, if it is plain; the
    /// length of its line, break included.
    fn plain_face(&mut self, text: &[u8]) -> Option<usize> {
        self.corners.clear();
        let mut i = 2;
        let end = loop {
            i = skip_blanks(text, i);
            if let Some(end) = line_end(text, i) {
                break end;
            }
            let (corner, len) = match lex::index_prefix(&text[i..]) {
                Some((v, len)) if separates(text.get(i + len)) => {
                    let v = zero_based(v, self.at.v, self.plan.totals.v)?;
                    ([v, MISSING, MISSING], len)
                }
                _ => {
                    let (written, len) = lex::slashed_prefix(&text[i..])?;
                    (self.plain_corner(written)?, len)
                }
            };
            i += len;
            if !separates(text.get(i)) {
                return None;
            }
            self.corners.push(corner);
        };
        self.fan().ok()?;
        Some(end)
    }

    /// [`Chunk::corner`] without its error, which the general reader reports.
    fn plain_corner(&self, written: [Option<i64>; 3]) -> Option<[u32; 3]> {
        self.resolve_corner(written, |_, index, before, total| {
            zero_based(index, before, total).ok_or(())
        })
        .ok()
    }
}

/// `N` numbers from byte `i` of `text` to the end of its first line, if they are plain; the
/// length of the line, break included.
fn plain_numbers<const N: usize>(text: &[u8], mut i: usize) -> Option<([f32; N], usize)> {
    let mut values = [0.0; N];
    for value in &mut values {
        i = skip_blanks(text, i);
        let (x, len) = lex::float_prefix(&text[i..])?;
        i += len;
        if !separates(text.get(i)) {
            return None;
        }
        *value = x;
    }
    line_end(text, skip_blanks(text, i)).map(|end| (values, end))
}

/// The first byte from `i` on that is not a space or a tab.
fn skip_blanks(text: &[u8], mut i: usize) -> usize {
    while matches!(text.get(i), Some(b' ' | b'\t')) {
        i += 1;
    }
    i
}

/// Whether `next` may follow a token on a plain line.
fn separates(next: Option<&u8>) -> bool {
    matches!(next, None | Some(b' ' | b'\t' | b'\r' | b'\n'))
}

/// Where the line ends if byte `i` is its break (`\n`, `\r\n`) or the end of `text`: the
/// offset after the break.
fn line_end(text: &[u8], i: usize) -> Option<usize> {
    match &text[i..] {
        [] => Some(i),
        [b'\n', ..] => Some(i + 1),
        [b'\r', b'\n', ..] => Some(i + 2),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use crate::parse_obj;

    /// One step of Marsaglia's xorshift64.
    fn next(state: &mut u64) -> u64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        *state
    }

    /// A random statement: mostly plain ones, and forms that the fast paths must leave to the
    /// general reader (exponents, tabs, comments, a fourth coordinate). A `bad` statement has
    /// one error: a malformed number or index (two of them run together among them), an index
    /// that is 0 or out of range, or too few vertices.
    fn statement(s: &mut u64, vertices: u64, bad: bool) -> String {
        let pick =
            |s: &mut u64, options: &[&str]| options[next(s) as usize % options.len()].to_owned();
        let number = |s: &mut u64| {
            let r = next(s);
            match r % 10 {
                0 => format!("{}e-{}", r % 1000, r % 3),
                1 => format!("-{}.", r % 100),
                2 => format!(".{}", r % 1000),
                3 => format!("+{}", r % 50),
                4 => format!("0.{:018}", r % 1_000_000_000_000),
                _ => format!(
                    "{}{}.{}",
                    ["", "-"][(r >> 8) as usize % 2],
                    r % 100,
                    r % 1_000_000
                ),
            }
        };
        let blank = |s: &mut u64| pick(s, &[" ", " ", " ", "  ", "\t"]);
        let end = |s: &mut u64| pick(s, &["", "", "", " ", "\r", " # note", "\t"]);
        let index = |s: &mut u64| {
            let r = next(s);
            let i = 1 + r % vertices;
            match r % 8 {
                0 => format!("-{}", 1 + (r >> 8) % vertices),
                1 => format!("{i}/{i}"),
                2 => format!("{i}//{i}"),
                3 => format!("{i}/{i}/{i}"),
                _ => i.to_string(),
            }
        };
        let r = next(s) % 20;
        let (key, mut values): (&str, Vec<String>) = match r {
            0..=5 => ("v", (0..3).map(|_| number(s)).collect()),
            6 => (
                "v",
                (0..[4, 6][next(s) as usize % 2])
                    .map(|_| number(s))
                    .collect(),
            ),
            7 => ("vt", (0..2 + next(s) % 2).map(|_| number(s)).collect()),
            8 => ("vn", (0..3).map(|_| number(s)).collect()),
            9..=17 => (
                "f",
                (0..3 + next(s) % 3 * (next(s) % 2))
                    .map(|_| index(s))
                    .collect(),
            ),
            18 => ("usemtl", vec![pick(s, &["a", "b"])]),
            _ => return pick(s, &["", "# comment", "g part", "  v 1 2 3", "vp 1"]),
        };
        if bad && key != "usemtl" {
            let at = next(s) as usize % values.len();
            match (key, next(s) % 4) {
                // Two values with no blank between them: one malformed token.
                (_, 0) if values.len() > 1 => {
                    let i = at.min(values.len() - 2);
                    let first = values.remove(i);
                    let second = &mut values[i];
                    *second = format!("{first}-{}", second.trim_start_matches(['-', '+']));
                }
                ("f", 1) => values[at] = "0".to_owned(),
                ("f", 2) => values[at] = (vertices + 1).to_string(),
                ("f", _) => values.truncate(2),
                _ => values[at] = pick(s, &["2.5.1", "-+1", "1x"]),
            }
        }
        let mut line = key.to_owned();
        for v in values {
            line += &blank(s);
            line += &v;
        }
        line + &end(s)
    }

    #[test]
    fn plain_chunks_read_as_the_general_reader_reads_them() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let (mut same_meshes, mut same_errors) = (0, 0);
        for _ in 0..400 {
            let vertices = 3 + next(&mut state) % 40;
            let mut text = String::new();
            for _ in 0..vertices {
                text += &format!(
                    "v {} {} {}\nvt 0.5 0.25\nvn 0 0 1\n",
                    next(&mut state) % 9,
                    1,
                    2
                );
            }
            for _ in 0..next(&mut state) % 60 {
                let bad = next(&mut state).is_multiple_of(40);
                text += &statement(&mut state, vertices, bad);
                text += ["\n", "\r\n"][next(&mut state) as usize % 2];
            }
            // A `\` in the last line sends the whole (single) chunk to the general reader,
            // without moving a line number.
            let general = format!("{text}# \\ general");
            let path = Path::new("t.obj");
            match (
                parse_obj(path, text.as_bytes()),
                parse_obj(path, general.as_bytes()),
            ) {
                (Ok(plain), Ok(general)) => {
                    assert_eq!(plain, general, "{text}");
                    same_meshes += 1;
                }
                (Err(plain), Err(general)) => {
                    assert_eq!(plain.to_string(), general.to_string(), "{text}");
                    same_errors += 1;
                }
                (plain, general) => panic!("{text}\nplain {plain:?}\ngeneral {general:?}"),
            }
        }
        // Both outcomes are exercised.
        assert!(
            same_meshes > 50 && same_errors > 50,
            "{same_meshes} meshes, {same_errors} errors"
        );
    }
}
