//! Mesh parsing speed, on the same file, warm in the page cache: this crate's parallel OBJ
//! parser against single-threaded `tobj` (with the options the renderer used), or its PLY
//! reader against `ply-rs-bw`'s own reader of generic elements.
//!
//! ```text
//! cargo run --release -p metarender-meshio --example parse_speed -- FILE.obj|FILE.ply [--alone]
//! cargo run --release -p metarender-meshio --example parse_speed -- --generate 10000000 [DIR]
//! ```
//! `--alone` times this crate's reader only (the reference takes minutes on a 100M file).
//! `--generate N` first writes copies of the Stanford dragon (from the shared test data) with at
//! least N triangles into DIR (default: a temporary folder, removed afterwards).

use std::path::{Path, PathBuf};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let _keep;
    let alone = args.iter().any(|a| a == "--alone");
    let args: Vec<String> = args.into_iter().filter(|a| a != "--alone").collect();
    let path: PathBuf = match args.as_slice() {
        [flag, n, rest @ ..] if flag == "--generate" => {
            let triangles: u64 = n.parse()?;
            let dir = match rest.first() {
                Some(d) => PathBuf::from(d),
                None => {
                    let t = tempfile::tempdir()?;
                    let p = t.path().to_owned();
                    _keep = t;
                    p
                }
            };
            let dragon = metarender_meshio::generate::shared_data("stanford-dragon.obj")
                .ok_or("stanford-dragon.obj not found (set METARENDER_SHARED_DATA)")?;
            let base = metarender_meshio::load_obj(&dragon)?;
            let out = dir.join(format!("dragons-{triangles}.obj"));
            let t0 = Instant::now();
            let written = metarender_meshio::generate::write_copies(
                &base,
                triangles,
                &out,
                metarender_meshio::generate::Format::Obj,
            )?;
            eprintln!(
                "wrote {} ({written} triangles) in {:.1} s",
                out.display(),
                t0.elapsed().as_secs_f64()
            );
            out
        }
        [file] => PathBuf::from(file),
        _ => {
            return Err(
                "usage: parse_speed FILE.obj|FILE.ply [--alone] | --generate TRIANGLES [DIR]"
                    .into(),
            );
        }
    };
    run(&path, alone)
}

fn run(path: &Path, alone: bool) -> Result<(), Box<dyn std::error::Error>> {
    let mb = std::fs::metadata(path)?.len() as f64 / 1e6;
    // Warm the page cache so both parsers read from memory.
    std::fs::read(path)?;
    let threads = rayon::current_num_threads();

    let ply = path.extension().is_some_and(|e| e == "ply");
    let (t0, cpu0) = (Instant::now(), cpu_seconds());
    let mesh = if ply {
        metarender_meshio::load_ply(path)?
    } else {
        metarender_meshio::load_obj(path)?
    };
    let (ours, ours_cpu) = (t0.elapsed().as_secs_f64(), cpu_seconds() - cpu0);
    if alone {
        println!(
            "{}: {} triangles in {ours:.3} s, {:.0} MB/s on {threads} threads (CPU {ours_cpu:.2} s)",
            path.display(),
            mesh.triangle_count(),
            mb / ours
        );
        return Ok(());
    }
    let (theirs, theirs_cpu, name) = if ply {
        let (t0, cpu0) = (Instant::now(), cpu_seconds());
        let mut file = std::io::BufReader::new(std::fs::File::open(path)?);
        let parser = ply_rs_bw::parser::Parser::<ply_rs_bw::ply::DefaultElement>::new();
        let ply = parser.read_ply(&mut file)?;
        let faces = ply.payload.get("face").map_or(0, Vec::len);
        assert_eq!(
            faces,
            mesh.triangle_count(),
            "both readers read the same faces"
        );
        let secs = (t0.elapsed().as_secs_f64(), cpu_seconds() - cpu0);
        (secs.0, secs.1, "ply-rs-bw (1 thread):")
    } else {
        let (theirs, theirs_cpu) = tobj_seconds(path, mesh.triangle_count())?;
        (theirs, theirs_cpu, "tobj (1 thread):")
    };
    println!(
        "file: {} ({mb:.1} MB, {} triangles)",
        path.display(),
        mesh.triangle_count()
    );
    let report = |name: &str, wall: f64, cpu: f64| {
        println!(
            "{name:<32} {wall:.3} s, {:>4.0} MB/s   (CPU {cpu:.2} s: {:.0} MB per CPU-second)",
            mb / wall,
            mb / cpu
        );
    };
    report(
        &format!("metarender-meshio ({threads} threads):"),
        ours,
        ours_cpu,
    );
    report(name, theirs, theirs_cpu);
    println!("ratio: {:.1}x (wall clock)", theirs / ours);
    Ok(())
}

/// The wall-clock and CPU seconds `tobj` takes to read `path`, checked for `triangles`.
fn tobj_seconds(path: &Path, triangles: usize) -> Result<(f64, f64), Box<dyn std::error::Error>> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let (t0, cpu0) = (Instant::now(), cpu_seconds());
    let (models, _) = tobj::load_obj(path, &options)?;
    let seconds = (t0.elapsed().as_secs_f64(), cpu_seconds() - cpu0);
    let tobj_tris: usize = models.iter().map(|m| m.mesh.indices.len() / 3).sum();
    assert_eq!(tobj_tris, triangles, "both parsers read the same triangles");
    Ok(seconds)
}

/// User plus system time of this process so far (Linux `/proc/self/stat`, 100 ticks a second),
/// which shows the per-core rate when other work shares the cores.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // The fields after the parenthesised command name; utime and stime are the 12th and 13th.
    let after = stat.rsplit_once(')').map_or("", |(_, rest)| rest);
    let ticks: f64 = after
        .split_whitespace()
        .skip(11)
        .take(2)
        .filter_map(|t| t.parse::<f64>().ok())
        .sum();
    ticks / 100.0
}
