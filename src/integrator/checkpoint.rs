//! The film state on disk: checkpoints (`render --checkpoint`) and the shares of a frame split
//! over nodes (`render --passes I/N`, combined by `metarender merge`) are one format.
//!
//! A small fixed little-endian layout, so that a 4K state streams to disk at the speed of the
//! disk with no intermediate copy of the whole state:
//!
//! ```text
//! "metarender film\n"  16 bytes
//! version              u32 (2)
//! header length        u64, then the header, then its CRC-32 (u32)
//! body                 fixed size, known from the header; then its CRC-32 (u32)
//! ```
//!
//! The header records what made the state (the settings hash and the digests of the input
//! files, as [`Stamp`] records them in an EXR, the tone mapping and exposure of the PNG the
//! state will give) and the state's frame, sample range, counts and lost paths (`path`: per
//! tile with lost paths, its count and first loss; `sppm`: the camera paths' and then the
//! photon paths' count and first loss, since version 2, which version 1 could not hold). The
//! body holds
//! the per-pixel sums: `path` tile by tile (radiance as 3 × f64, then, when the scene asks for
//! AOVs, albedo, normal as 3 × f32, depth f32 and hits u32), `sppm` pixel by pixel (radius
//! f32, N f64, τ and emission as 3 × f64, then the AOV sums). Each part is checked against
//! its CRC and the body's length against the file's before anything is allocated, so a
//! truncated or damaged file is an error that names it, never a panic or a wrong image.

use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use glam::{DVec3, Vec3};

use super::LostPaths;
use super::accumulation::{AovSums, FilmState, PixelState, SppmSums, Sums, TileSums};
use crate::batch::resume::Stamp;
use crate::render::film::{Aovs, ToneMap};

const MAGIC: &[u8; 16] = b"metarender film\n";
/// 2: `sppm` states keep their lost camera and photon paths (version 1 refused them).
const VERSION: u32 = 2;
/// The largest header read: a header holds paths and loss messages, never megabytes.
const MAX_HEADER: u64 = 64 << 20;

/// A film state file that cannot be read or written, or does not match.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct StateFileError {
    /// The file.
    pub path: PathBuf,
    /// What is wrong.
    pub message: String,
}

/// What made a film state: the [`Stamp`] of the EXR it will give (its PNG digest unused) and
/// the PNG's tone mapping, so that `merge` can write the pair with no scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Origin {
    /// The settings hash, scene directory and input digests.
    pub stamp: Stamp,
    /// The PNG's tone mapping.
    pub tonemap: ToneMap,
    /// The PNG's exposure.
    pub exposure: f32,
    /// `sppm`'s photons per iteration (0 for `path`).
    pub photons: u64,
}

impl Origin {
    /// Why a state made by `self` cannot go on as one made by `now`, if it cannot: the first
    /// difference, in words.
    pub fn differs(&self, now: &Origin) -> Option<String> {
        let (a, b) = (&self.stamp, &now.stamp);
        if a.settings != b.settings {
            return Some(format!(
                "made with other settings (settings hash {}, now {}): the scene file or an \
                 option such as --spp or --set changed",
                short(&a.settings),
                short(&b.settings)
            ));
        }
        let missing = |from: &Stamp, to: &Stamp| {
            from.inputs
                .iter()
                .find(|i| !to.inputs.contains(i))
                .map(|(_, p)| p.clone())
        };
        if let Some(p) = missing(a, b).or_else(|| missing(b, a)) {
            return Some(format!("the input {p} changed since it was written"));
        }
        if (self.tonemap, self.exposure.to_bits(), self.photons)
            != (now.tonemap, now.exposure.to_bits(), now.photons)
        {
            return Some("made with another tone mapping, exposure or photon count".into());
        }
        None
    }
}

/// The first 12 hex digits of a hash, for messages.
fn short(hash: &str) -> &str {
    hash.get(..12).unwrap_or(hash)
}

/// Writes `state` made by `origin` into `out` (see the module's layout).
///
/// # Errors
/// The I/O error's message.
pub fn write(out: &mut impl Write, origin: &Origin, state: &FilmState) -> Result<(), String> {
    let e = |e: std::io::Error| e.to_string();
    let mut h = Bytes::default();
    h.str(&origin.stamp.settings);
    h.opt_str(origin.stamp.scene_dir.as_deref().and_then(Path::to_str));
    h.u32(origin.stamp.inputs.len() as u32);
    for (digest, path) in &origin.stamp.inputs {
        h.opt_str(digest.as_deref());
        h.str(path);
    }
    h.u8(match origin.tonemap {
        ToneMap::Clamp => 0,
        ToneMap::Reinhard => 1,
        ToneMap::Aces => 2,
    });
    h.f32(origin.exposure);
    h.u64(origin.photons);
    h.u8(u8::from(matches!(state.sums, Sums::Sppm(_))));
    for v in [state.width, state.height, state.spp] {
        h.u32(v);
    }
    h.u8(aov_bits(state.aovs));
    for v in [state.range.start, state.range.end, state.next] {
        h.u32(v);
    }
    h.u64(state.rays);
    h.u64(state.dropped);
    match &state.sums {
        Sums::Tiles(tiles) => {
            let lost: Vec<(usize, &TileSums)> = tiles
                .iter()
                .enumerate()
                .filter(|(_, t)| t.lost > 0)
                .collect();
            h.u32(lost.len() as u32);
            for (i, t) in lost {
                h.u32(i as u32);
                h.u64(t.lost);
                match &t.first {
                    None => h.u8(0),
                    Some(((row, sample, col), message)) => {
                        h.u8(1);
                        h.u32(*row);
                        h.u32(*sample);
                        h.u32(*col);
                        h.str(message);
                    }
                }
            }
        }
        Sums::Sppm(s) => {
            for lost in [&s.lost, &s.lost_photons] {
                h.u64(lost.paths);
                h.opt_str(lost.first.as_deref());
            }
        }
    }
    out.write_all(MAGIC).map_err(e)?;
    out.write_all(&VERSION.to_le_bytes()).map_err(e)?;
    out.write_all(&(h.0.len() as u64).to_le_bytes())
        .map_err(e)?;
    out.write_all(&h.0).map_err(e)?;
    out.write_all(&crc32fast::hash(&h.0).to_le_bytes())
        .map_err(e)?;
    // The body, a block at a time (a tile, or a row of sppm pixels).
    let mut crc = crc32fast::Hasher::new();
    let mut block = |b: &mut Bytes| {
        crc.update(&b.0);
        let r = out.write_all(&b.0);
        b.0.clear();
        r
    };
    let mut b = Bytes::default();
    match &state.sums {
        Sums::Tiles(tiles) => {
            for t in tiles {
                t.l.iter().for_each(|l| b.dvec3(*l));
                t.aov.iter().for_each(|a| b.aov(a));
                block(&mut b).map_err(e)?;
            }
        }
        Sums::Sppm(SppmSums { pixels, .. }) => {
            for row in pixels.chunks(state.width as usize) {
                for p in row {
                    b.f32(p.r);
                    b.f64(p.n);
                    b.dvec3(p.tau);
                    b.dvec3(p.le);
                    b.aov(&p.aov);
                }
                block(&mut b).map_err(e)?;
            }
        }
    }
    out.write_all(&crc.finalize().to_le_bytes()).map_err(e)
}

/// Bytes per pixel of a body: `sppm`, or `path` with or without AOVs.
fn pixel_bytes(sppm: bool, any_aov: bool) -> u64 {
    match (sppm, any_aov) {
        (true, _) => 4 + 8 + 24 + 24 + 32,
        (false, true) => 24 + 32,
        (false, false) => 24,
    }
}

fn aov_bits(a: Aovs) -> u8 {
    u8::from(a.albedo) | u8::from(a.normal) << 1 | u8::from(a.depth) << 2
}

/// Reads the film state file `path`.
///
/// # Errors
/// [`StateFileError`] for a file that cannot be read, is not a film state, is of another
/// version, is truncated or damaged (a CRC differs), or holds values out of range.
pub fn read(path: &Path) -> Result<(Origin, FilmState), StateFileError> {
    let err = |message: String| StateFileError {
        path: path.to_owned(),
        message,
    };
    let file = File::open(path).map_err(|e| err(format!("cannot read: {e}")))?;
    let len = file
        .metadata()
        .map_err(|e| err(format!("cannot read: {e}")))?
        .len();
    let mut r = Input {
        r: BufReader::with_capacity(1 << 20, file),
        at: 0,
        len,
        path,
    };
    let r = &mut r;
    if r.take(16)? != MAGIC {
        return Err(err(
            "not a metarender film state (checkpoint or share)".into()
        ));
    }
    let fixed = r.take(12)?;
    let version = u32::from_le_bytes(fixed[..4].try_into().unwrap_or_default());
    if version != VERSION {
        let why = if version < VERSION {
            " (written by an older metarender: render the frame again, or resume it with that \
             version)"
        } else {
            " (written by a newer metarender)"
        };
        return Err(err(format!(
            "film state version {version}; this metarender reads version {VERSION}{why}"
        )));
    }
    let header_len = u64::from_le_bytes(fixed[4..].try_into().unwrap_or_default());
    if header_len > MAX_HEADER {
        return Err(err(format!("damaged: a header of {header_len} bytes")));
    }
    let header = r.take(header_len)?;
    let crc = r.take(4)?;
    if crc32fast::hash(&header).to_le_bytes() != crc[..] {
        return Err(err("damaged: the header's checksum differs".into()));
    }
    let (origin, mut state, any_aov) =
        parse_header(&header).map_err(|m| err(format!("damaged header: {m}")))?;
    let sppm = matches!(state.sums, Sums::Sppm(_));
    let pixels = u64::from(state.width) * u64::from(state.height);
    let body = pixels * pixel_bytes(sppm, any_aov);
    if r.at + body + 4 != len {
        return Err(err(format!(
            "truncated or damaged: {len} bytes, but its header says {}",
            r.at + body + 4
        )));
    }
    let mut crc = crc32fast::Hasher::new();
    let mut block = |n: usize, r: &mut Input<'_>| {
        let bytes = r.take(n as u64 * pixel_bytes(sppm, any_aov))?;
        crc.update(&bytes);
        Ok::<_, StateFileError>(bytes)
    };
    // The lengths are those of the blocks read, so the reads below cannot run out.
    let short = |m: String| err(format!("damaged: {m}"));
    match &mut state.sums {
        Sums::Tiles(tiles) => {
            for t in tiles.iter_mut() {
                let bytes = block(t.l.len(), r)?;
                let mut b = Reader::new(&bytes);
                for l in t.l.iter_mut() {
                    *l = b.dvec3().map_err(short)?;
                }
                for a in t.aov.iter_mut() {
                    *a = b.aov().map_err(short)?;
                }
            }
        }
        Sums::Sppm(SppmSums { pixels, .. }) => {
            for row in pixels.chunks_mut(state.width as usize) {
                let bytes = block(row.len(), r)?;
                let mut b = Reader::new(&bytes);
                for p in row {
                    *p = b.sppm_pixel().map_err(short)?;
                }
            }
        }
    }
    if crc.finalize().to_le_bytes() != r.take(4)?[..] {
        return Err(err("damaged: the pixels' checksum differs".into()));
    }
    Ok((origin, state))
}

/// A film state file being read, `at` bytes in.
struct Input<'a> {
    r: BufReader<File>,
    at: u64,
    len: u64,
    path: &'a Path,
}

impl Input<'_> {
    /// The next `n` bytes, which the file's length must hold.
    fn take(&mut self, n: u64) -> Result<Vec<u8>, StateFileError> {
        let err = |message: String| StateFileError {
            path: self.path.to_owned(),
            message,
        };
        if self.at + n > self.len {
            return Err(err(format!(
                "truncated: {} bytes, but {} are needed (an interrupted copy?)",
                self.len,
                self.at + n
            )));
        }
        let mut v = vec![0; n as usize];
        self.r
            .read_exact(&mut v)
            .map_err(|e| err(format!("cannot read at byte {}: {e}", self.at)))?;
        self.at += n;
        Ok(v)
    }
}

/// The header's origin and state (with zero sums), and whether the body has AOV sums.
fn parse_header(header: &[u8]) -> Result<(Origin, FilmState, bool), String> {
    let mut h = Reader::new(header);
    let settings = h.str()?;
    let scene_dir = h.opt_str()?.map(PathBuf::from);
    let n = h.u32()?;
    let inputs = (0..n)
        .map(|_| Ok((h.opt_str()?, h.str()?)))
        .collect::<Result<Vec<_>, String>>()?;
    let tonemap = match h.u8()? {
        0 => ToneMap::Clamp,
        1 => ToneMap::Reinhard,
        2 => ToneMap::Aces,
        t => return Err(format!("tone mapping {t}")),
    };
    let exposure = h.f32()?;
    let photons = h.u64()?;
    let sppm = match h.u8()? {
        0 => false,
        1 => true,
        k => return Err(format!("integrator {k}")),
    };
    let (width, height, spp) = (h.u32()?, h.u32()?, h.u32()?);
    let bits = h.u8()?;
    let aovs = Aovs {
        albedo: bits & 1 != 0,
        normal: bits & 2 != 0,
        depth: bits & 4 != 0,
    };
    let (start, end, next) = (h.u32()?, h.u32()?, h.u32()?);
    if width == 0 || height == 0 || bits > 7 || !(start <= next && next <= end && end <= spp) {
        return Err(format!(
            "{width}x{height}, AOVs {bits}, samples {start}..{next} of {start}..{end} of {spp}"
        ));
    }
    if u64::from(width) * u64::from(height) > 1 << 34 {
        return Err(format!("{width}x{height} pixels"));
    }
    let r0 = sppm.then_some(0.0);
    let mut state = FilmState::new((width, height), aovs, spp, start..end, r0);
    state.next = next;
    state.rays = h.u64()?;
    state.dropped = h.u64()?;
    match &mut state.sums {
        Sums::Tiles(tiles) => {
            for _ in 0..h.u32()? {
                let (i, paths) = (h.u32()? as usize, h.u64()?);
                let first = match h.u8()? {
                    0 => None,
                    _ => Some(((h.u32()?, h.u32()?, h.u32()?), h.str()?)),
                };
                let t = tiles.get_mut(i).ok_or(format!("lost paths in tile {i}"))?;
                t.lost = paths;
                t.first = first;
            }
        }
        Sums::Sppm(s) => {
            for lost in [&mut s.lost, &mut s.lost_photons] {
                let (paths, first) = (h.u64()?, h.opt_str()?);
                if (paths > 0) != first.is_some() {
                    return Err(format!("{paths} lost paths, first loss {first:?}"));
                }
                *lost = LostPaths { paths, first };
            }
        }
    }
    if !h.rest().is_empty() {
        return Err(format!(
            "{} bytes after the header's fields",
            h.rest().len()
        ));
    }
    let any_aov = bits != 0;
    Ok((
        Origin {
            stamp: Stamp {
                settings,
                png: String::new(),
                scene_dir,
                inputs,
            },
            tonemap,
            exposure,
            photons,
        },
        state,
        any_aov,
    ))
}

/// Little-endian bytes being written.
#[derive(Default)]
struct Bytes(Vec<u8>);

impl Bytes {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f32(&mut self, v: f32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn vec3(&mut self, v: Vec3) {
        v.to_array().into_iter().for_each(|x| self.f32(x));
    }
    fn dvec3(&mut self, v: DVec3) {
        v.to_array().into_iter().for_each(|x| self.f64(x));
    }
    fn aov(&mut self, a: &AovSums) {
        self.vec3(a.albedo);
        self.vec3(a.normal);
        self.f32(a.depth);
        self.u32(a.hits);
    }
    fn str(&mut self, s: &str) {
        self.u32(s.len() as u32);
        self.0.extend_from_slice(s.as_bytes());
    }
    fn opt_str(&mut self, s: Option<&str>) {
        match s {
            None => self.u8(0),
            Some(s) => {
                self.u8(1);
                self.str(s);
            }
        }
    }
}

/// Little-endian bytes being read; running past the end is an error.
struct Reader<'a> {
    data: &'a [u8],
}

impl<'a> Reader<'a> {
    fn new(data: &'a [u8]) -> Reader<'a> {
        Reader { data }
    }
    fn rest(&self) -> &[u8] {
        self.data
    }
    fn take<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let (a, rest) = self
            .data
            .split_first_chunk::<N>()
            .ok_or("ends in the middle of a field")?;
        self.data = rest;
        Ok(*a)
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take::<1>()?[0])
    }
    fn u32(&mut self) -> Result<u32, String> {
        self.take().map(u32::from_le_bytes)
    }
    fn u64(&mut self) -> Result<u64, String> {
        self.take().map(u64::from_le_bytes)
    }
    fn f32(&mut self) -> Result<f32, String> {
        self.take().map(f32::from_le_bytes)
    }
    fn f64(&mut self) -> Result<f64, String> {
        self.take().map(f64::from_le_bytes)
    }
    fn vec3(&mut self) -> Result<Vec3, String> {
        Ok(Vec3::new(self.f32()?, self.f32()?, self.f32()?))
    }
    fn dvec3(&mut self) -> Result<DVec3, String> {
        Ok(DVec3::new(self.f64()?, self.f64()?, self.f64()?))
    }
    fn str(&mut self) -> Result<String, String> {
        let n = self.u32()? as usize;
        if n > self.data.len() {
            return Err("a string runs past the end".into());
        }
        let (s, rest) = self.data.split_at(n);
        self.data = rest;
        String::from_utf8(s.to_vec()).map_err(|_| "a string is not UTF-8".into())
    }
    fn aov(&mut self) -> Result<AovSums, String> {
        Ok(AovSums {
            albedo: self.vec3()?,
            normal: self.vec3()?,
            depth: self.f32()?,
            hits: self.u32()?,
        })
    }
    fn sppm_pixel(&mut self) -> Result<PixelState, String> {
        Ok(PixelState {
            r: self.f32()?,
            n: self.f64()?,
            tau: self.dvec3()?,
            le: self.dvec3()?,
            aov: self.aov()?,
        })
    }
    fn opt_str(&mut self) -> Result<Option<String>, String> {
        match self.u8()? {
            0 => Ok(None),
            _ => self.str().map(Some),
        }
    }
}

/// Writes `bytes` atomically to `path` (a checkpoint): a temporary file beside it, then a
/// rename, so a kill at any moment leaves the previous checkpoint or the new one.
///
/// # Errors
/// [`StateFileError`] naming the file.
pub fn save(path: &Path, origin: &Origin, state: &FilmState) -> Result<(), StateFileError> {
    crate::util::output::write_atomically(path, |w: &mut BufWriter<&File>| write(w, origin, state))
        .map_err(|e| StateFileError {
            path: e.path,
            message: e.message,
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn origin() -> Origin {
        Origin {
            stamp: Stamp {
                settings: "abc".into(),
                png: String::new(),
                scene_dir: Some("/d".into()),
                inputs: vec![(Some("00".into()), "m.obj".into()), (None, "x".into())],
            },
            tonemap: ToneMap::Aces,
            exposure: 0.5,
            photons: 0,
        }
    }

    /// A 20×17 state (two tile columns and rows, the last ones partial) with distinct sums.
    fn state(sppm: bool) -> FilmState {
        let aovs = Aovs {
            albedo: true,
            normal: false,
            depth: true,
        };
        let mut s = FilmState::new((20, 17), aovs, 8, 2..6, sppm.then_some(0.5));
        s.next = 5;
        s.rays = 123;
        s.dropped = 4;
        let mut x = 0.1f64;
        let mut next = || {
            x = (x * 3.7 + 0.13).fract();
            x
        };
        match &mut s.sums {
            Sums::Tiles(tiles) => {
                for t in tiles.iter_mut() {
                    t.l.iter_mut()
                        .for_each(|l| *l = DVec3::new(next(), next(), 1e300));
                    for a in t.aov.iter_mut() {
                        a.albedo = Vec3::splat(next() as f32);
                        a.hits = 3;
                    }
                }
                tiles[3].lost = 2;
                tiles[3].first = Some(((1, 2, 3), "medium \"m\": lost".into()));
            }
            Sums::Sppm(sums) => {
                sums.pixels.iter_mut().for_each(|p| {
                    p.r = next() as f32;
                    p.tau = DVec3::splat(next());
                    p.aov.depth = 2.0;
                });
                sums.lost = LostPaths {
                    paths: 3,
                    first: Some("medium \"eaton\": geodesic invariant drifted".into()),
                };
                sums.lost_photons = LostPaths {
                    paths: 7,
                    first: Some("medium \"m\": the ray ran out of steps".into()),
                };
            }
        }
        s
    }

    #[test]
    fn a_state_reads_back_as_written() {
        let dir = tempfile::tempdir().unwrap();
        for sppm in [false, true] {
            let (o, s) = (origin(), state(sppm));
            let p = dir.path().join("s.checkpoint");
            save(&p, &o, &s).unwrap();
            let (o2, s2) = read(&p).unwrap();
            assert_eq!((o2, s2), (o, s));
        }
    }

    #[test]
    fn an_sppm_state_keeps_its_lost_camera_and_photon_paths() {
        // Issue 21, class 21: a resumed sppm render counts the paths lost before the kill.
        // Version 1 refused lost paths in an sppm state.
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.checkpoint");
        let s = state(true);
        save(&p, &origin(), &s).unwrap();
        let (_, back) = read(&p).unwrap();
        let (camera, photons) = (back.lost(), back.lost_photons());
        assert_eq!((camera.paths, photons.paths), (3, 7));
        assert_eq!(
            camera.first.as_deref(),
            Some("medium \"eaton\": geodesic invariant drifted")
        );
        assert_eq!(
            photons.first.as_deref(),
            Some("medium \"m\": the ray ran out of steps")
        );
        // none lost reads back as none lost
        let mut none = state(true);
        if let Sums::Sppm(sums) = &mut none.sums {
            sums.lost = LostPaths::default();
            sums.lost_photons = LostPaths::default();
        }
        save(&p, &origin(), &none).unwrap();
        assert_eq!(read(&p).unwrap().1, none);
        // A file of version 1 (its layout otherwise unchanged) is refused with the reason.
        save(&p, &origin(), &s).unwrap();
        let mut old = std::fs::read(&p).unwrap();
        old[16..20].copy_from_slice(&1u32.to_le_bytes());
        std::fs::write(&p, &old).unwrap();
        let e = read(&p).unwrap_err();
        assert_eq!(
            e.message,
            "film state version 1; this metarender reads version 2 (written by an older \
             metarender: render the frame again, or resume it with that version)"
        );
    }

    #[test]
    fn a_damaged_or_truncated_state_is_a_located_error() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.checkpoint");
        save(&p, &origin(), &state(false)).unwrap();
        let good = std::fs::read(&p).unwrap();
        let fails = |bytes: &[u8]| {
            std::fs::write(&p, bytes).unwrap();
            let e = read(&p).unwrap_err();
            assert_eq!(e.path, p);
            e.message
        };
        // Every truncation, and a flipped bit anywhere, fails (never a panic).
        for n in (0..good.len()).step_by(97) {
            fails(&good[..n]);
        }
        for i in (0..good.len()).step_by(53) {
            let mut bad = good.clone();
            bad[i] ^= 0x10;
            fails(&bad);
        }
        assert!(fails(&good[..good.len() - 1]).starts_with("truncated"));
        let mut bad = good.clone();
        let last = bad.len() - 40;
        bad[last] ^= 1;
        assert_eq!(fails(&bad), "damaged: the pixels' checksum differs");
        assert!(fails(b"P3\n").starts_with("truncated"));
        assert!(fails(&[b'x'; 40]).starts_with("not a metarender film state"));
    }

    #[test]
    fn origins_differ_by_settings_then_inputs() {
        let a = origin();
        assert_eq!(a.differs(&a), None);
        let mut b = origin();
        b.stamp.inputs[0].0 = Some("01".into());
        assert_eq!(
            a.differs(&b).unwrap(),
            "the input m.obj changed since it was written"
        );
        b.stamp.settings = "abd".into();
        assert!(
            a.differs(&b)
                .unwrap()
                .starts_with("made with other settings")
        );
    }
}
