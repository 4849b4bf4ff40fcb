//! The outputs of a render: an EXR and its PNG preview, committed as one pair (with, for
//! `render --denoise`, a third file: the denoised PNG, `NAME.denoised.png`).
//!
//! The main type is [`OutputPair`]. Its rules:
//! - `-o NAME.exr` writes `NAME.exr` and `NAME.png`; any other extension, a directory, or a
//!   path where either file would replace an input (by canonical path or by inode) is refused
//!   before anything is rendered, as is a directory that does not exist or cannot be written
//!   (checked by creating and removing a temporary file there).
//! - [`OutputPair::with_denoised`] adds `NAME.denoised.png` to the pair, checked likewise;
//!   [`OutputPair::commit_with`] then commits the three files as one.
//! - Both (or all three) files are written in full to temporary files beside the outputs
//!   (`.metarender-PID-N.tmp`), flushed to disk, and only then renamed into place, one after
//!   the other, while holding an exclusive `flock` on the directory (so two renders to the same
//!   name commit one after the other and never end with a mixed pair) and with SIGINT and
//!   SIGTERM deferred (see [`install_signal_cleanup`]). A failed or interrupted run removes its
//!   temporary files and leaves the previous pair as it was.
//! - Temporary files of our naming left by a process that no longer exists (or older than
//!   [`STALE_AGE`]) are swept from the output directory when a render starts.
//!
//! ```no_run
//! use metarender::util::output::OutputPair;
//! let pair = OutputPair::new(std::path::Path::new("out.exr"))?;
//! pair.commit(|exr| Ok(()), |png| Ok(()))?;
//! # Ok::<(), metarender::util::output::OutputError>(())
//! ```

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard, OnceLock};
use std::time::Duration;

/// Prefix of our temporary files.
const PREFIX: &str = ".metarender-";
/// Suffix of our temporary files.
const SUFFIX: &str = ".tmp";
/// Temporary files of our naming older than this are stale whoever made them: a temporary
/// file lives only while one image is being encoded.
pub const STALE_AGE: Duration = Duration::from_secs(3600);

/// An output that cannot be planned or written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct OutputError {
    /// The file (or directory) concerned.
    pub path: PathBuf,
    /// What is wrong.
    pub message: String,
}

fn error(path: &Path, message: impl Into<String>) -> OutputError {
    OutputError {
        path: path.to_owned(),
        message: message.into(),
    }
}

/// The EXR and PNG a render writes (and the denoised PNG, when planned), checked and ready to
/// be committed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputPair {
    exr: PathBuf,
    png: PathBuf,
    denoised: Option<PathBuf>,
    dir: PathBuf,
}

/// What encodes one output file into the writer it is given.
type Encode = fn(&mut BufWriter<&File>) -> Result<(), String>;

/// The longest file name (in bytes) of Linux file systems (`NAME_MAX`).
const MAX_NAME_BYTES: usize = 255;

impl OutputPair {
    /// Plans the pair for `-o exr`: checks the name, that the directory exists and can be
    /// written, and sweeps stale temporary files there.
    ///
    /// # Errors
    /// [`OutputError`] for a name that is a directory or does not end in `.exr`, an existing
    /// output that is not a regular file, or a directory that is missing or not writable.
    pub fn new(exr: &Path) -> Result<OutputPair, OutputError> {
        let pair = OutputPair::unswept(exr)?;
        sweep_stale(&pair.dir);
        Ok(pair)
    }

    /// [`OutputPair::new`] without the sweep, for a caller that sweeps each directory once: a
    /// batch of a million outputs in one directory would otherwise read it a million times.
    ///
    /// # Errors
    /// As [`OutputPair::new`].
    pub fn unswept(exr: &Path) -> Result<OutputPair, OutputError> {
        let as_dir = std::fs::metadata(exr).is_ok_and(|m| m.is_dir())
            || exr.file_name().is_none()
            || exr.as_os_str().to_string_lossy().ends_with('/');
        if as_dir {
            return Err(error(
                exr,
                format!(
                    "is a directory: give the EXR file's name, e.g. -o {}",
                    exr.join("out.exr").display()
                ),
            ));
        }
        if !exr
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
        {
            let stem = exr.with_extension("");
            return Err(error(
                exr,
                format!(
                    "the output must end in .exr; the PNG preview is written beside it \
                     (-o {0}.exr writes {0}.exr and {0}.png)",
                    stem.display()
                ),
            ));
        }
        let png = exr.with_extension("png");
        check_file(exr)?;
        check_file(&png)?;
        let dir = directory_of(exr)?;
        drop(Temp::create(&dir).map_err(|e| {
            error(
                &dir,
                format!("cannot write in this directory: {}", e.kind()),
            )
        })?);
        Ok(OutputPair {
            exr: exr.to_owned(),
            png,
            denoised: None,
            dir,
        })
    }

    /// Adds the denoised PNG, `NAME.denoised.png`, to the pair, checked as [`OutputPair::new`]
    /// checks the other two.
    ///
    /// # Errors
    /// [`OutputError`] for an existing file there that is not a regular file, or a name too
    /// long for the file system.
    pub fn with_denoised(self) -> Result<OutputPair, OutputError> {
        let denoised = self.exr.with_extension("denoised.png");
        check_file(&denoised)?;
        Ok(OutputPair {
            denoised: Some(denoised),
            ..self
        })
    }

    /// The denoised PNG, when planned ([`OutputPair::with_denoised`]).
    pub fn denoised(&self) -> Option<&Path> {
        self.denoised.as_deref()
    }

    /// The EXR file.
    pub fn exr(&self) -> &Path {
        &self.exr
    }

    /// The PNG preview.
    pub fn png(&self) -> &Path {
        &self.png
    }

    /// Refuses the pair when either file is one of `inputs`, by canonical path or by inode
    /// (a hard link or a symlink to an input counts as that input).
    ///
    /// # Errors
    /// [`OutputError`] naming the output and the input it would replace.
    pub fn check_inputs<'a>(
        &self,
        inputs: impl IntoIterator<Item = &'a Path>,
    ) -> Result<(), OutputError> {
        let mut outs = vec![self.exr.as_path(), &self.png];
        outs.extend(self.denoised.as_deref());
        refuse_inputs(&outs, "-o", inputs)
    }

    /// Writes both files to temporary files, then renames them into place together.
    ///
    /// `exr` and `png` encode into the writer they are given. On any error, and on SIGINT or
    /// SIGTERM before the renames, the temporary files are removed and the previous pair
    /// stays as it was.
    ///
    /// # Errors
    /// [`OutputError`] naming the file for an encoding error, a full disk, or a failed rename.
    pub fn commit(
        &self,
        exr: impl FnOnce(&mut BufWriter<&File>) -> Result<(), String>,
        png: impl FnOnce(&mut BufWriter<&File>) -> Result<(), String>,
    ) -> Result<(), OutputError> {
        self.commit_with(exr, png, None::<Encode>)
    }

    /// As [`OutputPair::commit`], with `denoised` encoding the denoised PNG: the three files
    /// are renamed into place as one commit. `denoised` must be given exactly when the pair
    /// was planned with [`OutputPair::with_denoised`].
    ///
    /// # Errors
    /// As [`OutputPair::commit`], and [`OutputError`] when `denoised` and the plan disagree.
    pub fn commit_with(
        &self,
        exr: impl FnOnce(&mut BufWriter<&File>) -> Result<(), String>,
        png: impl FnOnce(&mut BufWriter<&File>) -> Result<(), String>,
        denoised: Option<impl FnOnce(&mut BufWriter<&File>) -> Result<(), String>>,
    ) -> Result<(), OutputError> {
        let mut denoised_tmp = match (&self.denoised, denoised) {
            (Some(path), Some(write)) => Some((self.write_temp(path, write)?, path)),
            (None, None) => None,
            (planned, _) => {
                return Err(error(
                    &self.exr,
                    if planned.is_some() {
                        "the denoised PNG was planned but not given"
                    } else {
                        "a denoised PNG was given but not planned (OutputPair::with_denoised)"
                    },
                ));
            }
        };
        let mut exr_tmp = self.write_temp(&self.exr, exr)?;
        let mut png_tmp = self.write_temp(&self.png, png)?;
        // Signals wait for the registry, so all renames happen or none does.
        let mut temps = registry();
        let dir = File::open(&self.dir).map_err(|e| error(&self.dir, e.to_string()))?;
        rustix::fs::flock(&dir, rustix::fs::FlockOperation::LockExclusive)
            .map_err(|e| error(&self.dir, format!("cannot lock: {e}")))?;
        // The PNGs first: the EXR, which records the settings hash, is renamed last, so an EXR
        // with a job's hash means its PNG is in place too (what a resumed batch relies on).
        let renames = denoised_tmp.iter_mut().map(|(tmp, path)| (tmp, *path));
        let renames = renames.chain([(&mut png_tmp, &self.png), (&mut exr_tmp, &self.exr)]);
        for (tmp, path) in renames {
            std::fs::rename(&tmp.path, path).map_err(|e| error(path, e.to_string()))?;
            temps.retain(|p| *p != tmp.path);
            tmp.committed = true;
        }
        // The renames are durable once the directory is; an error here changes nothing.
        let _ = dir.sync_all();
        Ok(())
    }

    /// A temporary file beside `path` with what `write` put in it, flushed to disk.
    fn write_temp(
        &self,
        path: &Path,
        write: impl FnOnce(&mut BufWriter<&File>) -> Result<(), String>,
    ) -> Result<Temp, OutputError> {
        let err = |m: String| error(path, m);
        let tmp = Temp::create(&self.dir).map_err(|e| err(format!("cannot write: {e}")))?;
        let mut buf = BufWriter::new(&tmp.file);
        write(&mut buf).map_err(err)?;
        buf.flush().map_err(|e| err(e.to_string()))?;
        drop(buf);
        tmp.file.sync_all().map_err(|e| err(e.to_string()))?;
        Ok(tmp)
    }
}

/// Writes one file atomically (a checkpoint): what `write` puts in a temporary file beside
/// `path`, flushed to disk, then renamed onto it with signals deferred as in
/// [`OutputPair::commit`]; on any error the previous file stays as it was.
///
/// # Errors
/// [`OutputError`] naming the file.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<&File>) -> Result<(), String>,
) -> Result<(), OutputError> {
    let dir = directory_of(path)?;
    let pair = OutputPair {
        exr: path.to_owned(),
        png: path.to_owned(),
        denoised: None,
        dir,
    };
    let mut tmp = pair.write_temp(path, write)?;
    let mut temps = registry();
    std::fs::rename(&tmp.path, path).map_err(|e| error(path, e.to_string()))?;
    temps.retain(|p| *p != tmp.path);
    tmp.committed = true;
    if let Ok(d) = File::open(&pair.dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Refuses an output `p` that exists and is not a regular file (or a symlink), or whose name
/// is longer than a file system allows (the temporary files are shorter: such a name would
/// fail only at the rename, after the render).
///
/// # Errors
/// [`OutputError`] naming `p` and the cause.
fn check_file(p: &Path) -> Result<(), OutputError> {
    if let Ok(m) = std::fs::symlink_metadata(p) {
        if !(m.is_file() || m.file_type().is_symlink()) {
            return Err(error(p, "exists and is not a regular file"));
        }
    }
    let len = p.file_name().map_or(0, |n| n.len());
    if len > MAX_NAME_BYTES {
        return Err(error(
            p,
            format!(
                "the file name has {len} bytes, more than the {MAX_NAME_BYTES} a file system allows"
            ),
        ));
    }
    Ok(())
}

/// Plans a single output file such as a log, a JSON report or a plot, before any work: it must
/// not be a directory, its directory must exist, and it must not be one of `inputs`
/// ([`refuse_inputs`]).
///
/// # Errors
/// [`OutputError`] naming the file and the cause.
pub fn plan_file(
    out: &Path,
    flag: &str,
    inputs: impl IntoIterator<Item = impl AsRef<Path>>,
) -> Result<(), OutputError> {
    if std::fs::metadata(out).is_ok_and(|m| m.is_dir()) || out.file_name().is_none() {
        return Err(error(
            out,
            format!("is a directory: give {flag} a file name"),
        ));
    }
    directory_of(out)?;
    refuse_inputs(&[out], flag, inputs)
}

/// The directory `out` goes in (`.` for a bare name), which must exist and be a directory.
///
/// # Errors
/// [`OutputError`] naming `out` when the directory is missing or is a file.
fn directory_of(out: &Path) -> Result<PathBuf, OutputError> {
    let dir = match out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_owned(),
        _ => PathBuf::from("."),
    };
    match std::fs::metadata(&dir) {
        Ok(m) if m.is_dir() => Ok(dir),
        Ok(_) => Err(error(
            out,
            format!("{} is a file, not a directory", dir.display()),
        )),
        Err(_) => Err(error(
            out,
            format!("directory {} does not exist", dir.display()),
        )),
    }
}

/// Refuses to write any of `outs` (named by the option `flag`: `-o`, `--log`, `--json`,
/// `--plot`) when it is one of `inputs`, by canonical path or by inode (a hard link or a
/// symlink to an input counts as that input). Each input's identity is read once.
///
/// # Errors
/// [`OutputError`] naming the output and the input it would replace.
pub fn refuse_inputs(
    outs: &[&Path],
    flag: &str,
    inputs: impl IntoIterator<Item = impl AsRef<Path>>,
) -> Result<(), OutputError> {
    let outs: Vec<(&Path, Identity)> = outs.iter().map(|&p| (p, identity(p))).collect();
    for input in inputs {
        let input = input.as_ref();
        let id = identity(input);
        if let Some((out, _)) = outs.iter().find(|(_, out_id)| out_id.same(&id)) {
            return Err(error(
                out,
                format!(
                    "is the input {}: choose another {flag}, inputs are never overwritten",
                    input.display()
                ),
            ));
        }
    }
    Ok(())
}

/// A file's identity: its canonical path (the directory's, for a file not yet there) and,
/// when it exists, its device and inode.
struct Identity {
    path: Option<PathBuf>,
    inode: Option<(u64, u64)>,
}

impl Identity {
    fn same(&self, other: &Identity) -> bool {
        (self.path.is_some() && self.path == other.path)
            || (self.inode.is_some() && self.inode == other.inode)
    }
}

fn identity(p: &Path) -> Identity {
    let path = std::fs::canonicalize(p).ok().or_else(|| {
        let dir = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        Some(std::fs::canonicalize(dir).ok()?.join(p.file_name()?))
    });
    let inode = std::fs::metadata(p).ok().map(|m| (m.dev(), m.ino()));
    Identity { path, inode }
}

/// Our temporary files that exist now, removed by the signal handler.
fn registry() -> MutexGuard<'static, Vec<PathBuf>> {
    static TEMPS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
    // A panic while the lock was held cannot leave the list inconsistent (pushes and
    // retains are single calls), so a poisoned lock is still usable.
    TEMPS
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// A temporary file of our naming, removed on drop unless committed.
struct Temp {
    path: PathBuf,
    file: File,
    committed: bool,
}

impl Temp {
    /// Creates `.metarender-PID-N.tmp` in `dir`, registered for removal on a signal.
    fn create(dir: &Path) -> std::io::Result<Temp> {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let mut temps = registry();
        loop {
            let n = COUNTER.fetch_add(1, Ordering::Relaxed);
            let name = format!("{PREFIX}{}-{n}{SUFFIX}", std::process::id());
            let path = dir.join(name);
            match OpenOptions::new()
                .write(true)
                .create_new(true)
                .mode(0o644)
                .open(&path)
            {
                Ok(file) => {
                    temps.push(path.clone());
                    return Ok(Temp {
                        path,
                        file,
                        committed: false,
                    });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(e),
            }
        }
    }
}

impl Drop for Temp {
    fn drop(&mut self) {
        if !self.committed {
            let mut temps = registry();
            let _ = std::fs::remove_file(&self.path);
            temps.retain(|p| *p != self.path);
        }
    }
}

/// Removes from `dir` the temporary files of our naming whose process is gone, or that are
/// older than [`STALE_AGE`]; returns how many.
pub fn sweep_stale(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(middle) = name
            .to_str()
            .and_then(|n| n.strip_prefix(PREFIX)?.strip_suffix(SUFFIX))
        else {
            continue;
        };
        let pid = middle.split('-').next().and_then(|p| p.parse::<i32>().ok());
        let old = entry
            .metadata()
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.elapsed().ok())
            .is_some_and(|age| age > STALE_AGE);
        let dead = pid.is_some_and(|p| {
            p != std::process::id() as i32
                && rustix::process::Pid::from_raw(p).is_some_and(|pid| {
                    rustix::process::test_kill_process(pid) == Err(rustix::io::Errno::SRCH)
                })
        });
        if (old || dead) && std::fs::remove_file(entry.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// The signals whose default action ends the process and that a handler may catch: each
/// removes our temporary files first. SIGPIPE stays ignored (a closed pipe is a write error).
const CLEANUP_SIGNALS: [(i32, &str); 8] = {
    use signal_hook::consts::*;
    [
        (SIGINT, "SIGINT"),
        (SIGTERM, "SIGTERM"),
        (SIGHUP, "SIGHUP"),
        (SIGQUIT, "SIGQUIT"),
        (SIGUSR1, "SIGUSR1"),
        (SIGUSR2, "SIGUSR2"),
        (SIGXCPU, "SIGXCPU"),
        (SIGXFSZ, "SIGXFSZ"),
    ]
};

/// The first SIGINT or SIGTERM received while [`defer_interrupts`] holds, or 0.
static DEFERRED: std::sync::atomic::AtomicI32 = std::sync::atomic::AtomicI32::new(0);
/// Whether SIGINT and SIGTERM are deferred.
static DEFER: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// From now on, the first SIGINT or SIGTERM does not exit: it is kept for [`interrupted`],
/// so that a render can write its checkpoint and exit by itself. A second one exits as
/// [`install_signal_cleanup`] says.
pub fn defer_interrupts() {
    DEFER.store(true, Ordering::SeqCst);
}

/// The deferred SIGINT or SIGTERM, if one came (see [`defer_interrupts`]).
pub fn interrupted() -> Option<i32> {
    Some(DEFERRED.load(Ordering::SeqCst)).filter(|&s| s != 0)
}

/// The name of signal `sig` among [`CLEANUP_SIGNALS`].
pub fn signal_name(sig: i32) -> &'static str {
    CLEANUP_SIGNALS
        .iter()
        .find(|(s, _)| *s == sig)
        .map_or("a signal", |(_, name)| name)
}

/// Makes SIGINT, SIGTERM and the other [`CLEANUP_SIGNALS`] remove our temporary files and exit
/// with 128 + the signal's number (130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP), after any
/// commit in progress has finished; the first SIGINT or SIGTERM is only noted after
/// [`defer_interrupts`]. Idempotent.
///
/// # Errors
/// A message when the handler cannot be installed.
pub fn install_signal_cleanup() -> Result<(), String> {
    static INSTALLED: OnceLock<Result<(), String>> = OnceLock::new();
    INSTALLED
        .get_or_init(|| {
            let mut signals =
                signal_hook::iterator::Signals::new(CLEANUP_SIGNALS.iter().map(|(s, _)| *s))
                    .map_err(|e| format!("cannot handle signals: {e}"))?;
            std::thread::Builder::new()
                .name("signals".into())
                .spawn(move || {
                    use signal_hook::consts::{SIGINT, SIGTERM};
                    for sig in signals.forever() {
                        if [SIGINT, SIGTERM].contains(&sig)
                            && DEFER.load(Ordering::SeqCst)
                            && DEFERRED
                                .compare_exchange(0, sig, Ordering::SeqCst, Ordering::SeqCst)
                                .is_ok()
                        {
                            continue;
                        }
                        // Held until exit: no temporary file is created or renamed after this.
                        let temps = registry();
                        for p in temps.iter() {
                            let _ = std::fs::remove_file(p);
                        }
                        let name = signal_name(sig);
                        crate::util::stdio::note(&format!("error: interrupted by {name}"));
                        signal_hook::low_level::exit(128 + sig);
                    }
                })
                .map(drop)
                .map_err(|e| format!("cannot handle signals: {e}"))
        })
        .clone()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_directories_are_checked() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let e = OutputPair::new(d).unwrap_err();
        assert!(e.message.starts_with("is a directory"), "{e}");
        let e = OutputPair::new(&d.join("x.png")).unwrap_err();
        assert!(e.message.contains("must end in .exr"), "{e}");
        let e = OutputPair::new(Path::new("/nonexistent/out.exr")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "/nonexistent/out.exr: directory /nonexistent does not exist"
        );
        let pair = OutputPair::new(&d.join("x.EXR")).unwrap();
        assert_eq!(pair.png(), d.join("x.png"));
        assert_eq!(std::fs::read_dir(d).unwrap().count(), 0);
        // A file where the directory should be is named as such (issue 21, class 27).
        std::fs::write(d.join("mtl.toml"), "").unwrap();
        let e = OutputPair::new(&d.join("mtl.toml/x.exr")).unwrap_err();
        assert!(
            e.message.ends_with("mtl.toml is a file, not a directory"),
            "{e}"
        );
        // A name the file system cannot hold is refused before the render (class 13).
        let long = format!("{}.exr", "n".repeat(252));
        let e = OutputPair::new(&d.join(&long)).unwrap_err();
        assert!(e.message.contains("256 bytes, more than the 255"), "{e}");
        assert!(OutputPair::new(&d.join(format!("{}.exr", "n".repeat(251)))).is_ok());
    }

    #[test]
    fn inputs_are_found_by_path_and_inode() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::write(d.join("scene.png"), "x").unwrap();
        std::fs::hard_link(d.join("scene.png"), d.join("link.toml")).unwrap();
        let pair = OutputPair::new(&d.join("scene.exr")).unwrap();
        assert!(pair.check_inputs([d.join("scene.png").as_path()]).is_err());
        assert!(pair.check_inputs([d.join("scene.exr").as_path()]).is_err());
        assert!(pair.check_inputs([d.join("link.toml").as_path()]).is_err());
        assert!(pair.check_inputs([d.join("other").as_path()]).is_ok());
    }

    #[test]
    fn failed_commit_keeps_the_old_pair() {
        let dir = tempfile::tempdir().unwrap();
        let pair = OutputPair::new(&dir.path().join("o.exr")).unwrap();
        let put = |s: &'static str| {
            move |w: &mut BufWriter<&File>| w.write_all(s.as_bytes()).map_err(|e| e.to_string())
        };
        pair.commit(put("exr1"), put("png1")).unwrap();
        let e = pair
            .commit(put("exr2"), |_| Err("no space left".to_string()))
            .unwrap_err();
        assert_eq!(e.path, pair.png());
        assert_eq!(std::fs::read_to_string(pair.exr()).unwrap(), "exr1");
        assert_eq!(std::fs::read_to_string(pair.png()).unwrap(), "png1");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
        assert!(registry().is_empty());
    }

    #[test]
    fn denoised_png_commits_with_the_pair() {
        let dir = tempfile::tempdir().unwrap();
        let put = |s: &'static str| {
            move |w: &mut BufWriter<&File>| w.write_all(s.as_bytes()).map_err(|e| e.to_string())
        };
        let plain = OutputPair::new(&dir.path().join("o.exr")).unwrap();
        let pair = plain.clone().with_denoised().unwrap();
        assert_eq!(
            pair.denoised(),
            Some(dir.path().join("o.denoised.png").as_path())
        );
        pair.commit_with(put("exr1"), put("png1"), Some(put("den1")))
            .unwrap();
        // A failing third file leaves all three as they were.
        let e = pair
            .commit_with(
                put("exr2"),
                put("png2"),
                Some(|_: &mut BufWriter<&File>| Err("no space left".to_string())),
            )
            .unwrap_err();
        assert_eq!(e.path, dir.path().join("o.denoised.png"));
        let read = |n: &str| std::fs::read_to_string(dir.path().join(n)).unwrap();
        assert_eq!(
            [read("o.exr"), read("o.png"), read("o.denoised.png")],
            ["exr1", "png1", "den1"]
        );
        // The plan and the call must agree.
        assert!(pair.commit(put("exr3"), put("png3")).is_err());
        assert!(
            plain
                .commit_with(put("exr3"), put("png3"), Some(put("den3")))
                .is_err()
        );
        assert_eq!(read("o.exr"), "exr1");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3);
        // The third name is checked as the others are.
        let long = dir.path().join(format!("{}.exr", "n".repeat(251)));
        let e = OutputPair::new(&long).unwrap().with_denoised().unwrap_err();
        assert!(e.message.contains("264 bytes"), "{e}");
    }

    #[test]
    fn stale_temps_are_swept() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        // A pid above the kernel's maximum (2^22) is never alive.
        std::fs::write(d.join(".metarender-99999999-0.tmp"), "").unwrap();
        let live = d.join(format!(".metarender-{}-77.tmp", std::process::id()));
        std::fs::write(&live, "").unwrap();
        std::fs::write(d.join("keep.tmp"), "").unwrap();
        assert_eq!(sweep_stale(d), 1);
        assert!(live.exists() && d.join("keep.tmp").exists());
    }
}
