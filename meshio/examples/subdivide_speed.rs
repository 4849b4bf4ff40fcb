//! Loop subdivision rate: the Killeroo cage (8,316 triangles, from the shared test data) refined
//! level by level, with the triangles per second of each level.
//!
//! ```text
//! cargo run --release -p metarender-meshio --example subdivide_speed -- [MAX_LEVEL, default 6]
//! ```

use std::time::Instant;

use metarender_meshio::generate::shared_data;
use metarender_meshio::{load_obj, subdivide};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let max: u32 = std::env::args().nth(1).map_or(Ok(6), |a| a.parse())?;
    let path =
        shared_data("killeroo.obj").ok_or("killeroo.obj not found (set METARENDER_SHARED_DATA)")?;
    let cage = load_obj(&path)?;
    println!(
        "cage: {} triangles, {} threads",
        cage.triangle_count(),
        rayon::current_num_threads()
    );
    for level in 1..=max {
        let t0 = Instant::now();
        let fine = subdivide(&cage, level)?;
        let s = t0.elapsed().as_secs_f64();
        let tris = fine.triangle_count() as f64;
        println!(
            "level {level}: {:>10} triangles, {:>9} vertices in {s:7.3} s = {:5.1} M triangles/s",
            fine.triangle_count(),
            fine.positions.len(),
            tris / s / 1e6
        );
    }
    Ok(())
}
