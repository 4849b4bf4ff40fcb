//! The lane loops (docs/design.md §3.9, `render/lanes.rs`) against the same maths one lane at
//! a time, side by side in one run: the sampler's draws of one dimension
//! (`Sampler::points_2d` against `next_2d`) and a sphere light's cone samples
//! (`ConeLanes::sample` against `sample_cone`), over 1024 lanes (a tile's wavefront), in
//! alternating rounds.
//!
//! `cargo bench --bench lanes`. Prints ns per lane of each form, median of 9 rounds, and their
//! ratio (scalar / lanes: above 1, the lanes are faster); checks that both give the same bits.

use std::hint::black_box;
use std::time::Instant;

use glam::{Vec2, Vec3};
use metarender::render::sampler::Sampler;
use metarender::render::sphere_light::{ConeLanes, sample_cone};

const LANES: usize = 1024;
const REPEATS: usize = 2000;
const ROUNDS: usize = 9;

/// Median ns per lane of `f` run `REPEATS` times, over the `ROUNDS` entries of `times`.
fn median(times: &mut [f64]) -> f64 {
    times.sort_by(f64::total_cmp);
    times[times.len() / 2] * 1e9 / (REPEATS * LANES) as f64
}

/// Seconds of `REPEATS` calls of `f`.
fn time(mut f: impl FnMut()) -> f64 {
    let t = Instant::now();
    for _ in 0..REPEATS {
        f();
    }
    t.elapsed().as_secs_f64()
}

/// Prints one comparison's line.
fn report(name: &str, scalar: &mut [f64], lanes: &mut [f64]) {
    let (s, l) = (median(scalar), median(lanes));
    println!(
        "{name:<28} scalar {s:6.2} ns/lane   lanes {l:6.2} ns/lane   scalar/lanes {:.2}×",
        s / l
    );
}

fn main() {
    let streams: Vec<Sampler> = (0..LANES as u32)
        .map(|i| Sampler::new(1, i % 16, i / 16, i % 4))
        .collect();
    let mut points = Vec::new();
    let (mut scalar, mut lanes) = (vec![0.0; ROUNDS], vec![0.0; ROUNDS]);
    let mut one = vec![Vec2::ZERO; LANES];
    for r in 0..ROUNDS {
        scalar[r] = time(|| {
            for (o, s) in one.iter_mut().zip(&streams) {
                let mut s = s.clone();
                s.set_dimension(black_box(5));
                *o = s.next_2d();
            }
        });
        lanes[r] = time(|| Sampler::points_2d(&streams, black_box(5), &mut points));
    }
    assert_eq!(one, points, "the lanes draw each stream's own point");
    report("sampler draw (one dim)", &mut scalar, &mut lanes);

    // Shading points around a sphere light of radius 0.5, 2 to 40 radii from its centre.
    let (center, radius) = (Vec3::new(3.0, 4.0, 5.0), 0.5);
    let p: Vec<Vec3> = (0..LANES)
        .map(|i| {
            let d = Vec3::new((i as f32 * 0.37).sin(), (i as f32 * 0.53).cos(), 0.4);
            center + d.normalize() * radius * (2.0 + (i % 39) as f32)
        })
        .collect();
    let u: Vec<Vec2> = one.clone();
    let mut cones = ConeLanes::default();
    let mut samples = Vec::with_capacity(LANES);
    for r in 0..ROUNDS {
        scalar[r] = time(|| {
            samples.clear();
            samples.extend(
                p.iter()
                    .zip(&u)
                    .map(|(&p, &u)| sample_cone(black_box(center), radius, p, u)),
            );
        });
        lanes[r] = time(|| cones.sample(black_box(center), radius, &p, &u));
    }
    assert!(
        (0..LANES).all(|i| cones.get(i) == samples[i]),
        "the lanes give each point's own cone sample"
    );
    report("sphere light cone sample", &mut scalar, &mut lanes);
}
