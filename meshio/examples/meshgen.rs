//! Writes a benchmark mesh: copies of the Stanford dragon (shared test data), of the Killeroo
//! at a subdivision level, or of a subdivided sphere, as OBJ or binary PLY, with at least the
//! requested number of triangles.
//!
//! ```text
//! cargo run --release -p metarender-meshio --example meshgen -- dragon 10M out.obj
//! cargo run --release -p metarender-meshio --example meshgen -- sphere:7 100M out.ply
//! cargo run --release -p metarender-meshio --example meshgen -- killeroo:3 30M out.obj
//! ```
//! The output's extension (`.obj` or `.ply`) picks the format; counts take `k` and `M`.

use std::path::Path;
use std::time::Instant;

use metarender_meshio::generate::{Format, icosphere, shared_data, write_copies};
use metarender_meshio::{MeshBuffers, load_obj, subdivide};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [source, count, out] = args.as_slice() else {
        return Err(
            "usage: meshgen dragon|killeroo[:LEVEL]|sphere[:LEVEL] TRIANGLES OUT.obj|OUT.ply"
                .into(),
        );
    };
    let (name, level) = match source.split_once(':') {
        Some((n, l)) => (n, l.parse::<u32>()?),
        None => (source.as_str(), 0),
    };
    let shared = |file: &str| {
        shared_data(file).ok_or(format!("{file} not found (set METARENDER_SHARED_DATA)"))
    };
    let base: MeshBuffers = match name {
        "dragon" => load_obj(&shared("stanford-dragon.obj")?)?,
        "killeroo" => subdivide(&load_obj(&shared("killeroo.obj")?)?, level)?,
        "sphere" => icosphere(level),
        other => return Err(format!("unknown source `{other}` (dragon, killeroo, sphere)").into()),
    };
    let triangles = parse_count(count)?;
    let out = Path::new(out);
    let t0 = Instant::now();
    let format = match out.extension().and_then(|e| e.to_str()) {
        Some("obj") => Format::Obj,
        Some("ply") => Format::Ply,
        _ => return Err("the output must end in .obj or .ply".into()),
    };
    let written = write_copies(&base, triangles, out, format)?;
    let bytes = std::fs::metadata(out)?.len();
    println!(
        "{}: {written} triangles ({} copies), {:.1} MB in {:.1} s",
        out.display(),
        written / base.triangle_count() as u64,
        bytes as f64 / 1e6,
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

/// `123`, `10k`, `30M`.
fn parse_count(s: &str) -> Result<u64, std::num::ParseIntError> {
    let (digits, scale) = match s.as_bytes().last() {
        Some(b'k' | b'K') => (&s[..s.len() - 1], 1_000),
        Some(b'M' | b'm') => (&s[..s.len() - 1], 1_000_000),
        _ => (s, 1),
    };
    Ok(digits.parse::<u64>()? * scale)
}
