//! Hashes: SplitMix64's finalizer behind every random stream (and what turns its bits into
//! numbers in [0, 1)), and SHA-256 digests of files, which a resumed batch compares to decide
//! whether an output is still what its inputs would give.

use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

/// The largest f32 below one: samples in [0, 1) are clamped to it.
pub const ONE_MINUS_EPSILON: f32 = 1.0 - f32::EPSILON / 2.0;

/// SplitMix64's finalizer: a good 64-bit mix.
pub const fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A seeded stream of uniform numbers in [0, 1) (24 bits each) for tests that need many
/// reproducible random inputs.
#[cfg(test)]
pub fn seeded_uniform(seed: u64) -> impl FnMut() -> f32 {
    let mut state = seed;
    move || {
        state = mix(state);
        (state >> 40) as f32 / (1u32 << 24) as f32
    }
}

/// Lower-case hexadecimal of a digest.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The SHA-256 (hex) of `bytes`.
pub fn sha256(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// The SHA-256 (hex) of each file's contents, each distinct file read once: a batch of a
/// hundred frames over one large mesh hashes the mesh once, not a hundred times.
///
/// Files are told apart by their canonical path. The digests are those of the first read in
/// this run: a file edited while the batch runs is not read again (nor is the mesh that the
/// batch keeps loaded across jobs, `crate::batch::reuse`).
#[derive(Debug, Default)]
pub struct FileDigests {
    known: HashMap<PathBuf, Option<String>>,
}

impl FileDigests {
    /// The digest of `path`'s contents, or `None` when it cannot be read.
    pub fn of(&mut self, path: &Path) -> Option<String> {
        let canonical = std::fs::canonicalize(path).ok()?;
        self.known
            .entry(canonical)
            .or_insert_with_key(|p| read_digest(p).ok())
            .clone()
    }
}

/// Streams `path` through SHA-256.
fn read_digest(path: &Path) -> std::io::Result<String> {
    let mut file = std::fs::File::open(path)?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        match file.read(&mut buf)? {
            0 => return Ok(hex(&h.finalize())),
            n => h.update(&buf[..n]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_digests_are_sha256_of_the_contents_read_once_per_file() {
        let d = tempfile::tempdir().unwrap();
        let a = d.path().join("a.obj");
        // FIPS 180-2's example: SHA-256("abc").
        std::fs::write(&a, "abc").unwrap();
        let abc = "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad";
        let mut digests = FileDigests::default();
        assert_eq!(digests.of(&a).as_deref(), Some(abc));
        assert_eq!(sha256(b"abc"), abc);
        // Once per run: another spelling of the same file is the first read.
        std::fs::write(&a, "abd").unwrap();
        let other = d.path().join(".").join("a.obj");
        assert_eq!(digests.of(&other).as_deref(), Some(abc));
        // A new run reads it again; a missing file has no digest.
        assert_eq!(FileDigests::default().of(&a), Some(sha256(b"abd")));
        assert_eq!(digests.of(&d.path().join("missing")), None);
    }
}
