//! pbrt-v4's lexical syntax: quoted strings, brackets, `#` comments to the end of the line, and
//! bare words (directive names, numbers, `true`/`false`), each token located in its file.
//!
//! As pbrt-v4's `Tokenizer` (src/pbrt/parser.cpp): whitespace separates tokens, `[` and `]` are
//! tokens of their own, a string runs from `"` to the next unescaped `"` on the same line and
//! may hold the escapes `\b \f \n \r \t \\ \' \"`. Unlike pbrt, a string left open at the end
//! of its line is an error here at once, not a confusing one later.

use std::path::Path;
use std::sync::Arc;

use super::Loc;

/// What a token is.
#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    /// A quoted string, its escapes resolved.
    Str(String),
    /// `[`.
    Open,
    /// `]`.
    Close,
    /// Anything else: a directive name, a number, `true`, `false`.
    Word(String),
}

/// A token and where it starts.
#[derive(Debug, Clone, PartialEq)]
pub struct Token {
    /// What it is.
    pub kind: Kind,
    /// Where it starts.
    pub loc: Loc,
}

/// Splits `text` (the contents of `file`) into tokens.
///
/// # Errors
/// The location and cause of a string left open at the end of its line, or of an unknown
/// escape in one.
pub fn tokenize(file: &Arc<Path>, text: &str) -> Result<Vec<Token>, (Loc, String)> {
    let mut tokens = Vec::new();
    let mut chars = text.char_indices().peekable();
    let (mut line, mut line_start) = (1usize, 0usize);
    let loc_at = |line: usize, line_start: usize, at: usize| Loc {
        file: file.clone(),
        line,
        col: text[line_start..at].chars().count() + 1,
    };
    while let Some((at, c)) = chars.next() {
        match c {
            '\n' => {
                line += 1;
                line_start = at + 1;
            }
            c if c.is_whitespace() => {}
            '#' => while chars.next_if(|&(_, c)| c != '\n').is_some() {},
            '[' | ']' => tokens.push(Token {
                kind: if c == '[' { Kind::Open } else { Kind::Close },
                loc: loc_at(line, line_start, at),
            }),
            '"' => {
                let loc = loc_at(line, line_start, at);
                let mut s = String::new();
                loop {
                    match chars.next() {
                        None | Some((_, '\n')) => {
                            return Err((
                                loc,
                                "string not closed on its line (missing `\"`)".into(),
                            ));
                        }
                        Some((_, '"')) => break,
                        Some((e, '\\')) => {
                            let escaped = match chars.next() {
                                Some((_, 'b')) => '\u{8}',
                                Some((_, 'f')) => '\u{c}',
                                Some((_, 'n')) => '\n',
                                Some((_, 'r')) => '\r',
                                Some((_, 't')) => '\t',
                                Some((_, c @ ('\\' | '\'' | '"'))) => c,
                                _ => {
                                    let loc = loc_at(line, line_start, e);
                                    return Err((loc, "unknown escape in a string".into()));
                                }
                            };
                            s.push(escaped);
                        }
                        Some((_, c)) => s.push(c),
                    }
                }
                tokens.push(Token {
                    kind: Kind::Str(s),
                    loc,
                });
            }
            _ => {
                let mut end = at + c.len_utf8();
                while let Some((i, c)) = chars
                    .next_if(|&(_, c)| !(c.is_whitespace() || matches!(c, '"' | '[' | ']' | '#')))
                {
                    end = i + c.len_utf8();
                }
                tokens.push(Token {
                    kind: Kind::Word(text[at..end].to_owned()),
                    loc: loc_at(line, line_start, at),
                });
            }
        }
    }
    Ok(tokens)
}
