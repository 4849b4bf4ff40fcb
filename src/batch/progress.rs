//! Batch progress: bars on the terminal, or NDJSON events on stdout.
//!
//! On a terminal ([`Mode::Bars`]) an overall bar counts jobs and a second one follows the image
//! being rendered, each with an ETA (indicatif's `MultiProgress`; both hidden when stderr is
//! not a terminal). With `--progress json` ([`Mode::Json`]) each line on stdout is one event:
//! `{"event":"start","index":3,"job":"orbit","frame":3,"output":"…"}`,
//! `{"event":"progress","index":3,"fraction":0.5}` (at most every tenth of an image),
//! `{"event":"end","index":3,"status":"rendered"}` (with `"lost":{…}` when the job lost paths
//! to rays that media could not carry, [`Lost`]) and at last
//! `{"event":"batch","jobs":8,"rendered":6,"skipped":1,"failed":1}`.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering::Relaxed};

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use serde_json::json;

use super::expand::Job;
use super::log::{Lost, Status};
use crate::util::stdio::StdoutError;

/// Where progress goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// Progress bars on stderr.
    #[default]
    Bars,
    /// NDJSON events on stdout.
    Json,
}

/// Reports a batch's progress.
pub struct Progress {
    mode: Mode,
    overall: ProgressBar,
    image: ProgressBar,
    /// The tenth of the current image last reported as JSON.
    reported: Mutex<u64>,
    /// Whether the reader of the JSON events went away.
    closed: AtomicBool,
    _bars: MultiProgress,
}

/// A bar style, falling back to the default one if the template were rejected.
fn style(template: &str) -> ProgressStyle {
    ProgressStyle::with_template(template)
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ")
}

impl Progress {
    /// Progress over `jobs` jobs.
    pub fn new(mode: Mode, jobs: usize) -> Progress {
        let bars = MultiProgress::new();
        if mode == Mode::Json {
            bars.set_draw_target(indicatif::ProgressDrawTarget::hidden());
        }
        let overall = bars.add(ProgressBar::new(jobs as u64).with_style(style(
            "batch  [{bar:30}] {pos}/{len} jobs, {elapsed} elapsed, ETA {eta}",
        )));
        let image = bars.add(
            ProgressBar::new(1).with_style(style("{msg:20} [{bar:30}] {percent:>3}% ETA {eta}")),
        );
        Progress {
            mode,
            overall,
            image,
            reported: Mutex::new(0),
            closed: AtomicBool::new(false),
            _bars: bars,
        }
    }

    /// A job starts.
    ///
    /// # Errors
    /// [`StdoutError`] when a JSON event cannot be written.
    pub fn start(&self, job: &Job) -> Result<(), StdoutError> {
        self.image.reset();
        self.image.set_length(1);
        self.image
            .set_message(format!("{} {}", job.name, job.frame));
        *self.lock() = 0;
        self.event(json!({
            "event": "start",
            "index": job.index,
            "job": job.name,
            "frame": job.frame,
            "output": job.output.display().to_string(),
        }))
    }

    /// `done` of `total` tiles of job `index` are rendered (called from render threads; a
    /// JSON event that cannot be written is dropped: the job's end reports it).
    pub fn tiles(&self, index: usize, done: u64, total: u64) {
        self.image.set_length(total);
        self.image.set_position(done);
        let tenth = done * 10 / total.max(1);
        let mut last = self.lock();
        if tenth > *last {
            *last = tenth;
            drop(last);
            let fraction = done as f64 / total.max(1) as f64;
            let _ = self.event(json!({"event": "progress", "index": index, "fraction": fraction}));
        }
    }

    /// A job ended with `status`, having lost `lost` paths.
    ///
    /// # Errors
    /// [`StdoutError`] when a JSON event cannot be written.
    pub fn end(&self, job: &Job, status: Status, lost: Option<&Lost>) -> Result<(), StdoutError> {
        self.overall.inc(1);
        let mut e = json!({"event": "end", "index": job.index, "status": status});
        if let Some(lost) = lost {
            e["lost"] = json!(lost);
        }
        self.event(e)
    }

    /// The batch ended: the bars go, the summary event is written.
    ///
    /// # Errors
    /// [`StdoutError`] when a JSON event cannot be written.
    pub fn finish(&self, counts: [usize; 3]) -> Result<(), StdoutError> {
        self.image.finish_and_clear();
        self.overall.finish_and_clear();
        let [rendered, skipped, failed] = counts;
        self.event(json!({
            "event": "batch",
            "jobs": rendered + skipped + failed,
            "rendered": rendered,
            "skipped": skipped,
            "failed": failed,
        }))
    }

    /// Prints a diagnostic line above the bars.
    pub fn note(&self, line: &str) {
        self.image.suspend(|| crate::util::stdio::note(line));
    }

    /// Writes one JSON event. A reader that went away (`--progress json | head -c1`) ends the
    /// events, with one warning, but not the batch: a Slurm task must not report success with
    /// jobs missing.
    fn event(&self, e: serde_json::Value) -> Result<(), StdoutError> {
        if self.mode != Mode::Json || self.closed.load(Relaxed) {
            return Ok(());
        }
        match crate::util::stdio::print(&e.to_string()) {
            Err(StdoutError::BrokenPipe) => {
                if !self.closed.swap(true, Relaxed) {
                    self.note(
                        "warning: the reader of the progress events went away; \
                         the batch goes on without them",
                    );
                }
                Ok(())
            }
            other => other,
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, u64> {
        // A counter stays consistent whatever panicked while holding it.
        self.reported
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use super::*;

    fn job(index: usize) -> Job {
        Job {
            index,
            name: "orbit".into(),
            frame: 7,
            scene: PathBuf::from("s.toml"),
            overrides: Vec::new(),
            output: PathBuf::from("out/07.exr"),
        }
    }

    #[test]
    fn progress_is_reported_by_tenths_and_restarts_with_each_job() {
        // Bars mode: no event is written (stdout stays clean), the throttle still counts.
        let p = Progress::new(Mode::Bars, 2);
        p.start(&job(0)).unwrap();
        let mut seen = Vec::new();
        for done in 0..=40 {
            p.tiles(0, done, 40);
            seen.push(*p.lock());
        }
        // The tenth last reported rises by one every 4 of 40 tiles and never falls.
        let want: Vec<u64> = (0..=40).map(|d| d / 4).collect();
        assert_eq!(seen, want);
        p.tiles(0, 12, 40);
        assert_eq!(*p.lock(), 10, "a late, smaller count moved the report back");
        assert_eq!((p.image.position(), p.image.length()), (12, Some(40)));
        p.end(&job(0), Status::Rendered, None).unwrap();
        assert_eq!(p.overall.position(), 1);
        // The next job starts from nothing; a job of no tiles divides by nothing.
        p.start(&job(1)).unwrap();
        assert_eq!(*p.lock(), 0);
        p.tiles(1, 0, 0);
        assert_eq!(*p.lock(), 0);
        p.end(&job(1), Status::Skipped, None).unwrap();
        p.finish([1, 1, 0]).unwrap();
        assert_eq!(p.overall.position(), 2);
        assert!(!p.closed.load(Relaxed));
    }
}
