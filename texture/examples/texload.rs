//! Times [`metarender_texture::decode`] of image files, one after another, for
//! docs/benchmarks.md ("Textures at scale"):
//!
//! ```text
//! cargo build --release -p metarender-texture --example texload
//! target/release/examples/texload FILE... [--digest]
//! ```
//!
//! Prints, per file, the wall and CPU (user + system) time of the whole decode (read, decode,
//! MIP pyramid), ns per level-0 texel and MB/s of file read. `--digest` also prints an FNV-1a
//! hash of every level's linear texels read back, so two builds can be checked to agree.

use std::path::Path;
use std::time::Instant;

use metarender_texture::{Encoding, Wrap, decode};

/// User and system CPU seconds of this process so far, from `/proc/self/stat` (0 elsewhere).
fn cpu_seconds() -> (f64, f64) {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the command name (which is in parentheses): utime is the 12th, stime 13th.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| {
        fields
            .get(i)
            .and_then(|f| f.parse::<f64>().ok())
            .unwrap_or(0.0)
            / 100.0
    };
    (tick(11), tick(12))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let digest = args.iter().any(|a| a == "--digest");
    for file in args.iter().filter(|a| !a.starts_with("--")) {
        let path = Path::new(file);
        let size = std::fs::metadata(path).map_or(0, |m| m.len());
        let (u0, s0) = cpu_seconds();
        let start = Instant::now();
        let texture = match decode(path, Encoding::Srgb, Wrap::Repeat) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1);
            }
        };
        let wall = start.elapsed().as_secs_f64();
        let (u1, s1) = cpu_seconds();
        let texels = f64::from(texture.width()) * f64::from(texture.height());
        print!(
            "{file}: {}x{} {} ch, {} levels, {:.1} MB in memory; wall {wall:.3} s, user {:.2} s, sys {:.2} s; {:.1} ns/texel (wall), {:.0} MB/s of file",
            texture.width(),
            texture.height(),
            texture.channels(),
            texture.levels(),
            texture.bytes() as f64 / 1e6,
            u1 - u0,
            s1 - s0,
            wall * 1e9 / texels,
            size as f64 / 1e6 / wall,
        );
        if digest {
            let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
            for level in 0..texture.levels() {
                let (w, h) = texture.level_size(level);
                for y in 0..i64::from(h) {
                    for x in 0..i64::from(w) {
                        for v in texture.texel(level, x, y).to_array() {
                            for b in v.to_bits().to_le_bytes() {
                                hash = (hash ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
                            }
                        }
                    }
                }
            }
            print!("; digest {hash:016x}");
        }
        println!();
    }
}
