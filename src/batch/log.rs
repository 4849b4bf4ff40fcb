//! The batch log: one JSON object per line and per job, appended as each job ends.
//!
//! Fields: `job`, `index`, `frame`, `output`, `settings` (the hash), `status` (`rendered`,
//! `skipped` or `failed`), `start` and `end` (RFC 3339, UTC, milliseconds), `seconds`,
//! `samples_per_second` (rendered jobs), `lost` (rendered jobs that lost paths to rays that
//! media could not carry, below the fraction that fails a render: [`Lost`]), `error` (failed
//! jobs, one line, located).

use std::fs::File;
use std::io::Write;
use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

use serde::Serialize;

/// How a job ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Rendered and committed.
    Rendered,
    /// Its output was already finished with the same settings.
    Skipped,
    /// It failed; `error` says why.
    Failed,
}

/// The paths a rendered job lost to rays that media could not carry (ended there, counted;
/// past `integrator::MAX_LOST_FRACTION` the job fails instead): in the log's line and the
/// `end` progress event, as `{"camera_paths":3,"photon_paths":0,"first":"medium …"}`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Lost {
    /// Camera paths lost.
    pub camera_paths: u64,
    /// Photon paths lost (`sppm`).
    pub photon_paths: u64,
    /// The first loss: the medium, why, and where.
    pub first: String,
}

/// One line of the log.
#[derive(Debug, Clone, Serialize)]
pub struct Record {
    /// The manifest job's name.
    pub job: String,
    /// The job's index in the expanded batch.
    pub index: usize,
    /// The frame.
    pub frame: i64,
    /// The EXR.
    pub output: String,
    /// The settings hash (absent when the scene could not be read).
    pub settings: Option<String>,
    /// How it ended.
    pub status: Status,
    /// When it started.
    pub start: String,
    /// When it ended.
    pub end: String,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Camera samples per second (rendered jobs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub samples_per_second: Option<f64>,
    /// The paths it lost (rendered jobs that lost any).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lost: Option<Lost>,
    /// Why it failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// An open log file (or none).
#[derive(Debug, Default)]
pub struct Log {
    file: Option<File>,
}

impl Log {
    /// Opens `path` for appending (creating it), or no log for `None`.
    ///
    /// # Errors
    /// The I/O error when the file cannot be opened.
    pub fn open(path: Option<&Path>) -> std::io::Result<Log> {
        let file = match path {
            Some(p) => Some(File::options().create(true).append(true).open(p)?),
            None => None,
        };
        Ok(Log { file })
    }

    /// Appends `record` as one line, in one write.
    ///
    /// # Errors
    /// The I/O error when it cannot be written.
    pub fn write(&mut self, record: &Record) -> std::io::Result<()> {
        let Some(f) = &mut self.file else {
            return Ok(());
        };
        let mut line = serde_json::to_string(record).map_err(std::io::Error::other)?;
        line.push('\n');
        f.write_all(line.as_bytes())
    }
}

/// `t` as RFC 3339 in UTC with milliseconds: `2025-01-31T12:00:00.123Z`.
pub fn rfc3339(t: SystemTime) -> String {
    let d = t.duration_since(UNIX_EPOCH).unwrap_or_default();
    let secs = d.as_secs();
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    // Civil date from days since 1970-01-01 (Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}.{:03}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60,
        d.subsec_millis()
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn dates_are_rfc3339() {
        assert_eq!(rfc3339(UNIX_EPOCH), "1970-01-01T00:00:00.000Z");
        let t = UNIX_EPOCH + Duration::from_millis(951_782_400_123); // 2000-02-29
        assert_eq!(rfc3339(t), "2000-02-29T00:00:00.123Z");
        let t = UNIX_EPOCH + Duration::from_secs(1_735_689_599); // the last second of 2024
        assert_eq!(rfc3339(t), "2024-12-31T23:59:59.000Z");
    }
}
