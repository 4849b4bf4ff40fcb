//! Wording of messages: one line, short quotes, numbers a person can read.
//!
//! The binary passes every error through [`one_line`] before printing it, so no input echoed
//! into a message (a 50 MB string, a line break) can make the message long or split it.
//!
//! ```
//! use metarender::util::msg::{num, one_line};
//! assert_eq!(num(1e-300), "1e-300");
//! assert_eq!(one_line("a\nb"), "a; b");
//! assert_eq!(one_line("key \"\x1b[31mred\r\0\""), r#"key "\u{1b}[31mred\r\0""#);
//! ```

/// Longest quoted text kept in a message, in characters.
pub const MAX_QUOTE: usize = 60;

/// Longest message, in characters (a path and a sentence fit easily).
pub const MAX_MESSAGE: usize = 1000;

/// `message` on one line: line breaks become "; ", other control characters (a carriage
/// return, an escape, a NUL) are written as escapes such as `\u{1b}`, each quoted part (between
/// `"`) longer than [`MAX_QUOTE`] characters is cut with "…", and the whole is cut at
/// [`MAX_MESSAGE`].
pub fn one_line(message: &str) -> String {
    let mut out = String::with_capacity(message.len().min(MAX_MESSAGE + 8));
    let mut quoted = false;
    let mut run = 0;
    let mut chars = 0;
    let mut lines = message.trim_end().lines().peekable();
    while let Some(line) = lines.next() {
        for c in line.chars() {
            if c == '"' {
                quoted = !quoted;
                run = 0;
            } else if quoted {
                run += 1;
                if run > MAX_QUOTE {
                    if run == MAX_QUOTE + 1 {
                        out.push('…');
                    }
                    continue;
                }
            }
            if chars == MAX_MESSAGE {
                out.push('…');
                return out;
            }
            if c.is_control() {
                // An echoed carriage return, escape or NUL would act on the terminal.
                out.extend(c.escape_debug());
            } else {
                out.push(c);
            }
            chars += 1;
        }
        if lines.peek().is_some() && !line.trim().is_empty() {
            out.push_str("; ");
        }
    }
    out
}

/// `text` cut to [`MAX_QUOTE`] characters (with "…"), for echoing input into a message.
pub fn clip(text: &str) -> String {
    match text.char_indices().nth(MAX_QUOTE) {
        Some((i, _)) => format!("{}…", &text[..i]),
        None => text.to_string(),
    }
}

/// A number for a message: plain when it reads well in six significant digits, else in
/// scientific notation (never hundreds of digits).
pub fn num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() || (1e-4..1e7).contains(&a) {
        let s = format!("{x:.6}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.')
        } else {
            &s
        };
        s.to_string()
    } else {
        let s = format!("{x:.5e}");
        // Drop trailing zeros of the mantissa: 1.00000e-300 → 1e-300.
        match s.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_quotes_are_cut() {
        let long = "x".repeat(50_000_000);
        let m = one_line(&format!(
            "s.toml:3:14: unknown integrator \"{long}\" (known: path)"
        ));
        assert_eq!(
            m,
            format!(
                "s.toml:3:14: unknown integrator \"{}…\" (known: path)",
                "x".repeat(MAX_QUOTE)
            )
        );
    }

    #[test]
    fn echoed_input_is_clipped() {
        assert_eq!(clip("1e39"), "1e39");
        assert_eq!(
            clip(&"é".repeat(100)),
            format!("{}…", "é".repeat(MAX_QUOTE))
        );
    }

    #[test]
    fn messages_are_one_line_and_bounded() {
        assert_eq!(one_line("a\n\nb\n"), "a; b");
        assert_eq!(one_line(&"y".repeat(5000)).chars().count(), MAX_MESSAGE + 1);
    }

    #[test]
    fn numbers_read_well() {
        assert_eq!(num(0.0), "0");
        assert_eq!(num(1.5), "1.5");
        assert_eq!(num(-2.0), "-2");
        assert_eq!(num(1e-300), "1e-300");
        assert_eq!(num(3e38), "3e38");
        assert_eq!(num(1.234567e-12), "1.23457e-12");
        assert_eq!(num(f64::INFINITY), "inf");
    }
}
