//! `metarender convert IN.pbrt|IN.gltf|IN.glb -o OUT.toml`: the TOML scene an import
//! translates to (`docs/scene-format.md`, "pbrt-v4 scenes", "glTF 2.0 scenes"), written so
//! that it stands on its own: the meshes and images the importer wrote into its temporary
//! directory are copied beside OUT and named relative to it; files the input itself names keep
//! their absolute paths.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::scene::import;
use crate::scene::translated::string;

/// A checked `convert` command line.
#[derive(Debug, Clone)]
pub struct ConvertConfig {
    /// The pbrt-v4 or glTF file.
    pub input: PathBuf,
    /// The TOML file to write.
    pub output: PathBuf,
}

/// Translates `cfg.input` and writes the TOML to `cfg.output` (through a temporary file
/// renamed into place, so a failure leaves no half-written scene), with the files the
/// importer wrote copied beside it; prints the import's warnings.
///
/// # Errors
/// What the import fails with (located in the input); an output that is not `.toml` or cannot
/// be written.
pub fn convert(cfg: &ConvertConfig) -> Result<()> {
    if !cfg
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"))
    {
        bail!("{}: the output must be a .toml file", cfg.output.display());
    }
    let t = import::translate(&cfg.input)?;
    for w in &t.warnings {
        crate::util::stdio::note(&format!("warning: {}", crate::util::msg::one_line(w)));
    }
    let dir = match cfg.output.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let mut toml = t.toml;
    for file in written_files(&toml) {
        let Some(name) = file.file_name() else {
            continue;
        };
        let copy = dir.join(name);
        if !copy.is_file() || std::fs::metadata(&copy)?.len() != std::fs::metadata(&file)?.len() {
            std::fs::copy(&file, &copy)
                .with_context(|| format!("copying {} to {}", file.display(), copy.display()))?;
        }
        toml = toml.replace(
            &string(&file.to_string_lossy()),
            &string(&name.to_string_lossy()),
        );
    }
    let mut tmp =
        tempfile::NamedTempFile::new_in(&dir).with_context(|| format!("{}", dir.display()))?;
    tmp.write_all(toml.as_bytes())?;
    tmp.persist(&cfg.output)
        .with_context(|| format!("{}", cfg.output.display()))?;
    crate::util::stdio::note(&format!(
        "{}: written from {}",
        cfg.output.display(),
        cfg.input.display()
    ));
    Ok(())
}

/// The files under the system's temporary directory (where the importers write) that `toml`
/// names as a `file`, in order, each once.
fn written_files(toml: &str) -> Vec<PathBuf> {
    let temp = std::env::temp_dir();
    let temp = std::path::absolute(&temp).unwrap_or(temp);
    let mut out: Vec<PathBuf> = Vec::new();
    let Ok(doc) = toml.parse::<toml::Table>() else {
        return out;
    };
    fn walk(v: &toml::Value, out: &mut Vec<PathBuf>, temp: &Path) {
        match v {
            toml::Value::Table(t) => {
                for (k, v) in t {
                    match v.as_str() {
                        Some(s) if k == "file" && Path::new(s).starts_with(temp) => {
                            let p = PathBuf::from(s);
                            if !out.contains(&p) {
                                out.push(p);
                            }
                        }
                        _ => walk(v, out, temp),
                    }
                }
            }
            toml::Value::Array(a) => a.iter().for_each(|v| walk(v, out, temp)),
            _ => {}
        }
    }
    walk(&toml::Value::Table(doc), &mut out, &temp);
    out
}
