//! The URIs a glTF file names its buffers and images by: `data:` URIs (base64, RFC 2397) and
//! relative file references, percent-encoded (RFC 3986).

use std::path::{Path, PathBuf};

/// What a URI refers to.
#[derive(Debug, PartialEq, Eq)]
pub enum Uri {
    /// The bytes of a `data:` URI, and its media type.
    Data(Vec<u8>, String),
    /// A file, relative to the glTF file's folder (or absolute).
    File(PathBuf),
}

/// Reads `uri`, resolving files against `dir`.
///
/// # Errors
/// A message for a `data:` URI that is not base64, or a scheme other than `data:` and files.
pub fn parse(uri: &str, dir: &Path) -> Result<Uri, String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (head, payload) = rest
            .split_once(',')
            .ok_or_else(|| "a data: URI without a `,`".to_string())?;
        let Some(media) = head.strip_suffix(";base64") else {
            return Err(format!("a data: URI that is not base64 ({head:?})"));
        };
        return Ok(Uri::Data(base64(payload)?, media.to_owned()));
    }
    let scheme = uri.split_once(':').map(|(s, _)| s);
    if let Some(s) = scheme.filter(|s| s.len() > 1 && !s.contains(['/', '\\'])) {
        return Err(format!(
            "URI scheme {s:?} is not supported (only data: and relative files)"
        ));
    }
    let file = uri.strip_prefix("file://").unwrap_or(uri);
    Ok(Uri::File(dir.join(percent_decode(file)?)))
}

/// The bytes of base64 text (RFC 4648 §4, `=` padding optional, whitespace skipped).
///
/// # Errors
/// A character outside the alphabet.
pub fn base64(text: &str) -> Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(text.len() * 3 / 4);
    let (mut acc, mut bits) = (0u32, 0);
    for c in text.bytes().filter(|c| !c.is_ascii_whitespace()) {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' => break,
            _ => return Err(format!("base64: unexpected character {:?}", c as char)),
        };
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
        }
    }
    Ok(out)
}

/// `%XX` escapes decoded (as UTF-8).
///
/// # Errors
/// A malformed escape, or bytes that are not UTF-8.
pub fn percent_decode(text: &str) -> Result<String, String> {
    let b = text.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = text
                .get(i + 1..i + 3)
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("a malformed %-escape in {text:?}"))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| format!("{text:?} is not UTF-8 once decoded"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_and_percent_escapes_decode() {
        assert_eq!(base64("TWFu").unwrap(), b"Man");
        assert_eq!(base64("TWE=").unwrap(), b"Ma");
        assert_eq!(base64("TQ==").unwrap(), b"M");
        assert!(base64("T*E=").is_err());
        assert_eq!(percent_decode("a%20b%2Fc.png").unwrap(), "a b/c.png");
        assert!(percent_decode("a%2").is_err());
        let d = Path::new("/x");
        assert_eq!(
            parse("data:application/octet-stream;base64,TWFu", d).unwrap(),
            Uri::Data(b"Man".to_vec(), "application/octet-stream".into())
        );
        assert_eq!(
            parse("tex/a%20b.png", d).unwrap(),
            Uri::File("/x/tex/a b.png".into())
        );
        assert!(parse("https://example.com/a.bin", d).is_err());
    }
}
