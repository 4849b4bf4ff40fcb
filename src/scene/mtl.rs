//! MTL material libraries, read like OBJ files: only regular files, values checked, every
//! error at the MTL file's line.
//!
//! `tobj` parses the text; before it does, [`check`] refuses what it would accept silently or
//! panic on: a colour (`Ka`, `Kd`, `Ks`, `Ke`) that is not three finite numbers, a reflectance
//! (`Ka`, `Kd`, `Ks`) outside [0, 1], and a scalar (`Ns`, `Ni`, `d`, `Tr`) that is not finite.

use std::path::Path;

use super::obj::ObjError;

/// Reads and checks the MTL file `path`, then parses it with `tobj`.
///
/// # Errors
/// [`ObjError`] naming the MTL file (and the line) for a file that is not a regular readable
/// UTF-8 file, a bad value, or a statement `tobj` cannot parse.
pub fn load(path: &Path) -> Result<Vec<tobj::Material>, ObjError> {
    let err = |line, message: String| ObjError {
        path: path.to_owned(),
        line,
        message,
        missing_file: false,
    };
    let text = crate::input::read_text(path).map_err(|e| ObjError {
        missing_file: e.missing,
        ..err(e.position.map(|(l, _)| l), e.message)
    })?;
    check(&text).map_err(|(line, m)| err(Some(line), m))?;
    match tobj::load_mtl_buf(&mut text.as_bytes()) {
        Ok((materials, _)) => Ok(materials),
        Err(e) => Err(err(
            first_failing_line(&text),
            format!("malformed statement ({e})"),
        )),
    }
}

/// The first problem in the MTL text `text`: its 1-based line and what is wrong.
fn check(text: &str) -> Result<(), (usize, String)> {
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let Some(keyword) = words.next() else {
            continue;
        };
        let args: Vec<&str> = words.collect();
        let numbers = || {
            args.iter()
                .map(|a| a.parse::<f32>())
                .collect::<Result<Vec<_>, _>>()
        };
        let shown = format!("\"{}\"", crate::msg::clip(&args.join(" ")));
        let problem = match keyword {
            "Ka" | "Kd" | "Ks" | "Ke" => {
                let reflectance = keyword != "Ke";
                match numbers() {
                    Ok(v) if v.len() == 3 && v.iter().all(|x| x.is_finite()) => (reflectance
                        && v.iter().any(|x| !(0.0..=1.0).contains(x)))
                    .then(|| format!("{keyword} must be three numbers in [0, 1], not {shown}")),
                    _ => Some(format!(
                        "{keyword} must be three finite numbers{}, not {shown}",
                        if reflectance { " in [0, 1]" } else { "" }
                    )),
                }
            }
            "Ns" | "Ni" | "d" | "Tr" => match numbers() {
                Ok(v) if v.len() == 1 && v[0].is_finite() => None,
                _ => Some(format!("{keyword} must be one finite number, not {shown}")),
            },
            _ => None,
        };
        if let Some(p) = problem {
            return Err((i + 1, p));
        }
    }
    Ok(())
}

/// The first line at which `tobj` fails: the shortest failing prefix, found by bisection
/// (it parses line by line, so a prefix fails exactly when it holds the bad line).
fn first_failing_line(text: &str) -> Option<usize> {
    let lines: Vec<&str> = text.lines().collect();
    let fails = |n: usize| tobj::load_mtl_buf(&mut lines[..n].join("\n").as_bytes()).is_err();
    if !fails(lines.len()) {
        return None;
    }
    // Invariant: the first `lo` lines parse, the first `hi` do not.
    let (mut lo, mut hi) = (0, lines.len());
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if fails(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_values_name_the_line() {
        let cases = [
            (
                "newmtl a\nKd nan 2 -1\n",
                2,
                "Kd must be three finite numbers in [0, 1]",
            ),
            ("newmtl a\nKd 0.5 0.5 2\n", 2, "not \"0.5 0.5 2\""),
            ("newmtl a\n\nKs 0.5\n", 3, "Ks must be three"),
            (
                "newmtl a\nKe 1e39 0 0\n",
                2,
                "Ke must be three finite numbers, not",
            ),
            ("newmtl a\nNs inf\n", 2, "Ns must be one finite number"),
        ];
        for (text, line, want) in cases {
            let (l, m) = check(text).unwrap_err();
            assert_eq!(l, line, "{m}");
            assert!(m.contains(want), "{m}");
        }
        assert!(check("newmtl a\nKd 0.1 0.8 0.2\nKe 5 5 5\nillum 2\n").is_ok());
    }

    #[test]
    fn tobj_errors_are_located() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.mtl");
        std::fs::write(&p, "newmtl a\nKd 0.1 0.2 0.3\nillum x\nnewmtl b\n").unwrap();
        let e = load(&p).unwrap_err();
        assert_eq!(e.line, Some(3), "{e}");
        let e = load(Path::new("/dev/zero")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "/dev/zero: is a character device, not a regular file"
        );
    }
}
