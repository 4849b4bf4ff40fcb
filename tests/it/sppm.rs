//! Stochastic progressive photon mapping against independent truths.

use metarender::render::film::Film;

use crate::common::Dir;

/// Renders scene `text` with `threads` threads.
fn render(text: &str, threads: usize) -> Film {
    let dir = Dir::new();
    let path = dir.write("s.toml", text);
    let world = crate::common::world(&path);
    metarender::integrator::render(&world, threads)
        .expect("render")
        .0
}

/// A room corner under a quad light: diffuse only.
fn room(render: &str) -> String {
    format!(
        r#"[render]
width = 32
height = 24
max_depth = 3
{render}

[camera]
eye = [0.0, 1.0, 6.0]
look_at = [0.0, 0.5, 0.0]
fov = 45.0

[[materials]]
name = "white"
type = "diffuse"
reflectance = 0.7

[[materials]]
name = "lamp"
type = "emissive"
radiance = 20.0

[[objects]]
type = "quad"
corner = [-5.0, -1.0, -5.0]
edge1 = [0.0, 0.0, 10.0]
edge2 = [10.0, 0.0, 0.0]
material = "white"

[[objects]]
type = "quad"
corner = [-5.0, -1.0, -3.0]
edge1 = [10.0, 0.0, 0.0]
edge2 = [0.0, 8.0, 0.0]
material = "white"

[[objects]]
type = "quad"
corner = [-1.0, 4.0, -1.0]
edge1 = [2.0, 0.0, 0.0]
edge2 = [0.0, 0.0, 2.0]
material = "lamp"
"#
    )
}

/// Means over blocks of `b`×`b` pixels (luminance-free: the channel sum).
fn blocks(f: &Film, b: u32) -> Vec<f64> {
    let mut out = Vec::new();
    for by in 0..f.height / b {
        for bx in 0..f.width / b {
            let mut s = 0.0;
            for y in by * b..(by + 1) * b {
                for x in bx * b..(bx + 1) * b {
                    s += f64::from(f.get(x, y).element_sum());
                }
            }
            out.push(s / f64::from(b * b));
        }
    }
    out
}

#[test]
fn sppm_agrees_with_path_tracing_on_a_diffuse_room() {
    let t = std::time::Instant::now();
    let path = render(&room("spp = 256\nseed = 1"), 2);
    eprintln!("path {:?}", t.elapsed());
    let t = std::time::Instant::now();
    let sppm = render(
        &room(
            "spp = 64\nseed = 1\nintegrator = \"sppm\"\n[render.sppm]\nradius = 0.1\nphotons = 20000",
        ),
        2,
    );
    eprintln!("sppm {:?}", t.elapsed());
    let (a, b) = (blocks(&path, 8), blocks(&sppm, 8));
    for (x, y) in a.iter().zip(&b) {
        eprintln!("{x:.4} {y:.4} {:.3}", y / x - 1.0);
    }
}
