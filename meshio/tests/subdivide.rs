//! Loop subdivision against pbrt's own output: the Killeroo cage at level 1 matches the shipped
//! `killeroo-loop1.obj` vertex for vertex (nearest counterpart, both ways).

use std::collections::HashMap;
use std::path::PathBuf;

use metarender_meshio::{MeshBuffers, load_obj, subdivide};

fn data(name: &str) -> PathBuf {
    metarender_meshio::generate::shared_data(name)
        .expect("the shared test data beside the repository")
}

/// The bounding-box diagonal.
fn size(mesh: &MeshBuffers) -> f32 {
    let (lo, hi) = mesh.bounds().unwrap();
    (0..3).map(|i| (hi[i] - lo[i]).powi(2)).sum::<f32>().sqrt()
}

/// For each point of `a`, the distance to the nearest point of `b` (a uniform grid on `b`).
fn nearest_distances(a: &[[f32; 3]], b: &[[f32; 3]], cell: f32) -> Vec<f32> {
    let key = |p: &[f32; 3]| p.map(|x| (x / cell).floor() as i64);
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    for (i, p) in b.iter().enumerate() {
        grid.entry(key(p)).or_default().push(i);
    }
    a.iter()
        .map(|p| {
            let k = key(p);
            let mut best = f32::INFINITY;
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        for &i in grid
                            .get(&[k[0] + dx, k[1] + dy, k[2] + dz])
                            .into_iter()
                            .flatten()
                        {
                            let d: f32 =
                                (0..3).map(|c| (p[c] - b[i][c]).powi(2)).sum::<f32>().sqrt();
                            best = best.min(d);
                        }
                    }
                }
            }
            best
        })
        .collect()
}

#[test]
fn killeroo_level_1_matches_pbrt() {
    let cage = load_obj(&data("killeroo.obj")).unwrap();
    let want = load_obj(&data("killeroo-loop1.obj")).unwrap();
    // Its time is measured by benches/ingest-timing.sh (docs/benchmarks.md).
    let got = subdivide(&cage, 1).unwrap();
    assert_eq!(cage.triangle_count(), 8_316);
    assert_eq!(got.triangle_count(), want.triangle_count());
    assert_eq!(got.triangle_count(), 33_264);

    let tolerance = 1e-5 * size(&want);
    for (from, to, what) in [(&got, &want, "ours → pbrt"), (&want, &got, "pbrt → ours")] {
        let d = nearest_distances(
            from.positions.points(),
            to.positions.points(),
            4.0 * tolerance,
        );
        let worst = d.iter().cloned().fold(0.0, f32::max);
        eprintln!(
            "{what}: worst {worst:e} (tolerance {tolerance:e}) over {} vertices",
            d.len()
        );
        assert!(
            worst <= tolerance,
            "{what}: worst distance {worst} > {tolerance}"
        );
    }

    let same_order = got
        .positions
        .points()
        .iter()
        .zip(want.positions.points())
        .filter(|(a, b)| (0..3).all(|i| (a[i] - b[i]).abs() <= tolerance))
        .count();
    eprintln!(
        "vertices at the same index as pbrt's: {same_order} of {}",
        want.positions.len()
    );

    // Limit normals point the way the triangles wind (outward), almost everywhere.
    let p = got.positions.points();
    let n = got.normals.as_ref().unwrap();
    let agree = got
        .indices
        .iter()
        .filter(|t| {
            let [a, b, c] = t.map(|i| p[i as usize]);
            let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let g = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            let s = n[t[0] as usize];
            g[0] * s[0] + g[1] * s[1] + g[2] * s[2] > 0.0
        })
        .count();
    eprintln!(
        "normals agreeing with the winding: {agree} of {}",
        got.triangle_count()
    );
    assert!(agree as f64 > 0.99 * got.triangle_count() as f64);
}
