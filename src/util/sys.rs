//! The process and its machine: CPU time, peak resident memory, the memory available, core
//! count, and sizes in bytes for people and from the environment.
//!
//! ```
//! use metarender::util::sys::bytes;
//! assert_eq!(bytes(52_000_000), "52.0 MB");
//! ```

use std::path::Path;

/// Environment variable that replaces the available memory as the limit (bytes, or with a
/// K, M, G or T suffix in powers of 1024).
pub const MEMORY_LIMIT_VAR: &str = "METARENDER_MEMORY_LIMIT";

/// The cores this process may run on.
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, std::num::NonZero::get)
}

/// The memory a render may use: [`MEMORY_LIMIT_VAR`] if set, else what the system has
/// available (`MemAvailable`, or the cgroup's remaining limit if smaller) plus `resident`
/// (what the process already holds for the scene); `None` when neither can be read.
///
/// # Errors
/// A message when [`MEMORY_LIMIT_VAR`] is set but not a size.
pub fn memory_limit(resident: u64) -> Result<Option<u64>, String> {
    if let Some(v) = std::env::var_os(MEMORY_LIMIT_VAR) {
        let v = v.to_string_lossy();
        return parse_size(&v)
            .map(Some)
            .ok_or_else(|| format!("{MEMORY_LIMIT_VAR}={v:?} is not a size (like 512M or 8G)"));
    }
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok();
    let available = meminfo.as_deref().and_then(|m| {
        let line = m.lines().find(|l| l.starts_with("MemAvailable:"))?;
        let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(kb * 1024)
    });
    let read = |f: &str| std::fs::read_to_string(Path::new("/sys/fs/cgroup").join(f)).ok();
    let cgroup = read("memory.max").and_then(|max| {
        let max: u64 = max.trim().parse().ok()?;
        let current: u64 = read("memory.current")?.trim().parse().ok()?;
        Some(max.saturating_sub(current))
    });
    Ok(match (available, cgroup) {
        (Some(a), Some(c)) => Some(a.min(c)),
        (a, c) => a.or(c),
    }
    .map(|a| a.saturating_add(resident)))
}

/// The process's peak resident memory so far (`VmHWM` of `/proc/self/status`), where the system
/// reports it.
pub fn peak_rss() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// The CPU time (user and system, all threads) the process has used so far, from
/// `/proc/self/stat` (in clock ticks of 10 ms), where the system reports it. On a shared,
/// loaded machine this tells work from waiting.
pub fn cpu_time() -> Option<std::time::Duration> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The command name (field 2) may hold spaces; the fields after its `)` are plain.
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    // utime and stime are fields 14 and 15 of the line, 12 and 13 after the name.
    let ticks = fields.get(11)?.parse::<u64>().ok()? + fields.get(12)?.parse::<u64>().ok()?;
    Some(std::time::Duration::from_millis(ticks * 10))
}

/// The CPU time the process spent since [`cpu_time`] gave `start`, where the system tells.
pub fn cpu_since(start: Option<std::time::Duration>) -> Option<std::time::Duration> {
    cpu_time()
        .zip(start)
        .map(|(end, start)| end.saturating_sub(start))
}

/// Parses `512`, `64K`, `512M`, `8G`, `1T` (powers of 1024; an optional trailing `B`).
pub fn parse_size(s: &str) -> Option<u64> {
    let s = s.trim().trim_end_matches(['b', 'B']);
    let (digits, shift) = match s.char_indices().last()? {
        (i, 'k' | 'K') => (&s[..i], 10),
        (i, 'm' | 'M') => (&s[..i], 20),
        (i, 'g' | 'G') => (&s[..i], 30),
        (i, 't' | 'T') => (&s[..i], 40),
        _ => (s, 0),
    };
    digits.trim().parse::<u64>().ok()?.checked_mul(1 << shift)
}

/// `n` bytes for a person: `820.0 GB`, `12.3 MB`, `512 B` (powers of 1000).
pub fn bytes(n: u64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut x = n as f64;
    let mut u = 0;
    while x >= 1000.0 && u + 1 < units.len() {
        x /= 1000.0;
        u += 1;
    }
    if u == 0 {
        format!("{n} B")
    } else {
        format!("{x:.1} {}", units[u])
    }
}

/// Checks, before anything is built, that `need` bytes for what the scene file multiplies
/// (copies, subdivision levels) fit in [`memory_limit`], so that a scene too large for the
/// machine is refused at its key instead of swapping or aborting while it is built.
///
/// # Errors
/// `what()`, then the memory needed and the limit.
pub fn fits_in_memory(need: u64, what: impl FnOnce() -> String) -> Result<(), String> {
    match memory_limit(0)? {
        Some(limit) if need > limit => Err(format!(
            "{}, about {} of memory, more than the {} available (set {MEMORY_LIMIT_VAR} to \
             change the limit)",
            what(),
            bytes(need),
            bytes(limit)
        )),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse() {
        assert_eq!(parse_size("512"), Some(512));
        assert_eq!(parse_size("64K"), Some(64 << 10));
        assert_eq!(parse_size("8G"), Some(8 << 30));
        assert_eq!(parse_size("1tb"), Some(1 << 40));
        assert_eq!(parse_size("lots"), None);
        assert_eq!(parse_size(""), None);
    }

    #[test]
    fn byte_counts_read_well() {
        assert_eq!(bytes(512), "512 B");
        assert_eq!(bytes(820_000_000_000), "820.0 GB");
    }
}
