//! The wavefront `path` integrator against the scalar `path-scalar` tracer it must equal
//! (docs/design.md §3.9): the image statistics of shipped scenes with and without media, the
//! white furnace of an emitting enclosure, and the determinism of the image.
//!
//! Tolerances come from the data: the two images share their random numbers, so a block's
//! mean pixel difference is compared with the standard error of the differences in the block
//! (σ̂/√64 over an 8×8 block): a block where packet and single-ray queries answer differently
//! lets a few paths part ways, which that allows; a wavefront that drops or double-counts a
//! term moves every pixel of the block the same way, which it does not.

use std::path::Path;

use metarender::accel::AccelKind;
use metarender::render::film::Film;
use metarender::scene::{IntegratorKind, Purpose};
use metarender::world::World;

use crate::common::{Dir, repo};

/// `scene` loaded at `width`×`height` and `spp` with `integrator`, on back-end `kind`.
fn world(
    scene: &Path,
    (width, height, spp): (u32, u32, u32),
    integrator: IntegratorKind,
    kind: AccelKind,
) -> World {
    let mut desc =
        metarender::scene::load(scene, Purpose::Render).unwrap_or_else(|e| panic!("{e}"));
    let s = &mut desc.settings;
    (s.width, s.height, s.spp, s.integrator) = (width, height, spp, integrator);
    World::build_with(desc, kind).unwrap_or_else(|e| panic!("{e}"))
}

fn render(world: &World, threads: usize) -> Film {
    metarender::integrator::render(world, threads)
        .expect("render")
        .0
}

/// The worst block of the paired comparison of `a` and `b` (same size): over 8×8 blocks of the
/// per-pixel differences (summed over the channels), the largest |mean| / (5·σ̂/8 + 1e-6·scale),
/// where `scale` is the block's mean of `b`. Above 1, a block differs beyond its noise. Also
/// the fraction of pixels equal bit for bit.
fn worst_block(a: &Film, b: &Film) -> (f64, f64) {
    assert_eq!((a.width, a.height), (b.width, b.height));
    let (mut worst, mut equal) = (0.0f64, 0usize);
    for by in (0..a.height).step_by(8) {
        for bx in (0..a.width).step_by(8) {
            let (mut d, mut scale) = (Vec::new(), 0.0);
            for y in by..(by + 8).min(a.height) {
                for x in bx..(bx + 8).min(a.width) {
                    let (pa, pb) = (a.get(x, y), b.get(x, y));
                    equal += usize::from(pa == pb);
                    d.push(f64::from(pa.element_sum()) - f64::from(pb.element_sum()));
                    scale += f64::from(pb.element_sum());
                }
            }
            let n = d.len() as f64;
            let mean = d.iter().sum::<f64>() / n;
            let var = d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
            let tolerance = 5.0 * (var / n).sqrt() + 1e-6 * (scale / n).abs();
            worst = worst.max(if mean == 0.0 {
                0.0
            } else {
                mean.abs() / tolerance
            });
        }
    }
    (worst, equal as f64 / f64::from(a.width * a.height))
}

#[test]
fn wavefront_matches_scalar_path_on_shipped_scenes() {
    // Every shipped scene that `path` renders, with and without media (the cloak and the
    // lenses: their rays go through the media queue), on both back-ends: the block means of the
    // wavefront's image equal the scalar tracer's within the noise of the block.
    let scenes = [
        ("scenes/killeroo.toml", false),
        ("scenes/killeroo-cloak.toml", true),
        ("scenes/killeroo-luneburg.toml", true),
        ("scenes/killeroo-linear.toml", true),
        ("scenes/killeroo-sphere.toml", false),
        ("scenes/pbrt-killeroo-lens.toml", true),
    ];
    // And the lens with a white ball inside it: rays leaving the ball start inside the medium,
    // which only the media queue carries out (a packet's hit would send them on straight).
    let dir = Dir::new();
    let lens =
        std::fs::read_to_string(repo().join("scenes/killeroo-luneburg.toml")).expect("scene");
    let obj = repo().join("scenes/killeroo.obj");
    let core = dir.write(
        "lens-core.toml",
        &(lens.replace(
            "\"killeroo.obj\"",
            &format!("{:?}", obj.display().to_string()),
        ) + "\n[[objects]]\ntype = \"sphere\"\ncenter = [160.0, 100.0, -94.0]\nradius = 25.0\n\
               material = \"white\"\n"),
    );
    let core = core.to_str().expect("utf-8 path");
    for (scene, media) in scenes.into_iter().chain([(core, true)]) {
        for kind in [AccelKind::Embree, AccelKind::Obvhs] {
            let path = repo().join(scene);
            let size = (40, 32, 6);
            let scalar = world(&path, size, IntegratorKind::PathScalar, kind);
            assert_eq!(scalar.has_media(), media, "{scene}");
            let wave = world(&path, size, IntegratorKind::Path, kind);
            let (a, b) = (render(&wave, 2), render(&scalar, 2));
            let (worst, equal) = worst_block(&a, &b);
            eprintln!(
                "{scene} ({kind:?}): worst block {worst:.3} of its tolerance, {:.1} % of pixels equal",
                100.0 * equal
            );
            assert!(
                worst <= 1.0,
                "{scene} ({kind:?}): a block {worst:.2}× its tolerance"
            );
            let mean = |f: &Film| {
                f.pixels
                    .iter()
                    .map(|p| f64::from(p.element_sum()))
                    .sum::<f64>()
            };
            assert!(mean(&b) > 0.0, "{scene}: a black reference");
        }
    }
}

/// An axis-aligned cube of half side 1 around the origin whose twelve triangles face inwards,
/// with the MTL material `m`.
const INWARD_CUBE: &str = "mtllib box.mtl\nusemtl m\n\
v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n\
f 1 2 3\nf 1 3 4\nf 5 8 7\nf 5 7 6\nf 1 5 6\nf 1 6 2\nf 4 3 7\nf 4 7 8\nf 1 4 8\nf 1 8 5\nf 2 6 7\nf 2 7 3\n";

#[test]
fn white_furnace_enclosure_returns_emission_over_one_minus_albedo() {
    // Inside a closed diffuse box of albedo ρ whose every wall emits Le (flat-shaded: the
    // interpolated normals of a box's corners would not conserve energy), every ray sees
    // L = Le + ρL, so L = Le/(1 − ρ) in every pixel: emission seen, light samples of the twelve
    // emitting triangles (one chosen by power: more than 8 lights) MIS-weighted against BSDF
    // sampling, bounces and Russian roulette all take part. Both integrators; 5 standard errors
    // of the image's mean, plus the paths cut at max_depth (ρ^100, nothing).
    let (le, rho) = (0.5f64, 0.75f64);
    let dir = Dir::new();
    dir.write("box.obj", INWARD_CUBE);
    dir.write(
        "box.mtl",
        &format!("newmtl m\nKd {rho} {rho} {rho}\nKe {le} {le} {le}\n"),
    );
    let scene = dir.write(
        "furnace.toml",
        "[render]\nwidth = 24\nheight = 24\nspp = 16\nmax_depth = 100\nseed = 5\n\
         [camera]\neye = [0.1, 0.2, 0.3]\nlook_at = [0.5, 0.3, -1.0]\nfov = 70.0\n\
         [[objects]]\ntype = \"mesh\"\nfile = \"box.obj\"\nshading = \"flat\"\n",
    );
    let want = le / (1.0 - rho);
    for integrator in [IntegratorKind::PathScalar, IntegratorKind::Path] {
        let w = world(&scene, (24, 24, 16), integrator, AccelKind::Embree);
        assert!(w.scene.lights.len() > 8, "{} lights", w.scene.lights.len());
        let film = render(&w, 2);
        let v: Vec<f64> = film.pixels.iter().map(|p| f64::from(p.x)).collect();
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let se = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
        eprintln!("furnace {integrator:?}: {mean:.5} vs {want} (σ_mean {se:.5})");
        assert!(
            (mean - want).abs() < 5.0 * se + 1e-4,
            "{integrator:?}: {mean} vs {want} (σ_mean {se})"
        );
    }
}

#[test]
fn wavefront_image_is_the_same_at_one_and_two_threads() {
    // Each tile's wavefront runs on one thread and sums each pixel's samples in order; 6 spp
    // of 16×16 tiles is two chunks (4 + 2 samples) per tile. A media scene, so that the media
    // queue takes part. Negative control: another seed gives another image.
    let path = repo().join("scenes/killeroo-cloak.toml");
    let w = world(&path, (40, 24, 6), IntegratorKind::Path, AccelKind::Embree);
    let (one, two) = (render(&w, 1), render(&w, 2));
    assert_eq!(one.pixels, two.pixels);
    let mut other = world(&path, (40, 24, 6), IntegratorKind::Path, AccelKind::Embree);
    other.scene.settings.seed += 1;
    assert_ne!(render(&other, 2).pixels, two.pixels);
}

#[test]
fn wavefront_counts_the_scalar_tracers_rays() {
    // Every lane's tracer counts its queries as the scalar path's does (the shadow packets'
    // rays included), so the two report the same rays where their images are equal bit for
    // bit (Vec3 equality of every pixel is what makes the counts comparable).
    let path = repo().join("scenes/killeroo.toml");
    let size = (32, 16, 2);
    let run = |k| {
        metarender::integrator::render(&world(&path, size, k, AccelKind::Obvhs), 2).expect("render")
    };
    let (wave, scalar) = (run(IntegratorKind::Path), run(IntegratorKind::PathScalar));
    assert_eq!(
        wave.0.pixels, scalar.0.pixels,
        "obvhs answers packets ray by ray"
    );
    assert_eq!(wave.1.rays, scalar.1.rays);
    assert_eq!(wave.1.samples, scalar.1.samples);
}

#[test]
fn packet_queries_answer_as_single_rays_on_both_backends() {
    // The wavefront's packets (`rtcIntersect16`/`rtcOccluded16` on Embree, the batched loop on
    // obvhs) against one query per ray of the same back-end: 203 rays (12 packets and a
    // partial one) from random points of the Killeroo's room in random directions, with random
    // ends, half of the shadow rays leaving out the sphere light's surface and a third aimed
    // through the light (where leaving it out changes the answer), the cloak's media among
    // the hits; the closest hits in packets flagged coherent and incoherent.
    use glam::Vec3;
    use metarender::accel::{Accel, Coherence, ShadowRay};
    use metarender::geometry::Ray;
    let mut rng = crate::common::Rng(7);
    for kind in [AccelKind::Embree, AccelKind::Obvhs] {
        let path = repo().join("scenes/killeroo-cloak.toml");
        let w = world(&path, (8, 8, 1), IntegratorKind::Path, kind);
        let light = w
            .scene
            .lights
            .iter()
            .position(|l| !l.is_delta())
            .expect("an area light");
        let surface = w.light_surface(light).expect("the light's surface");
        let centre = Vec3::new(150.0, 120.0, 20.0);
        let mut rays = Vec::new();
        let mut shadows = Vec::new();
        for i in 0..203 {
            let mut unit = || rng.next_f64() as f32;
            let o = Vec3::new(
                400.0 * unit() - 200.0,
                600.0 * unit() - 200.0,
                200.0 * unit() - 139.0,
            );
            let d = if i % 3 == 0 {
                centre - o
            } else {
                Vec3::new(unit() - 0.5, unit() - 0.5, unit() - 0.5)
            };
            let ray = Ray::new(o, d.normalize()).segment(0.0, 50.0 + 500.0 * unit());
            rays.push(ray);
            let skip = (i % 2 == 0).then_some(surface);
            shadows.push(ShadowRay { ray, skip });
        }
        let mut hits = vec![None; rays.len()];
        let mut incoherent = vec![None; rays.len()];
        w.accel
            .intersect_packet(&rays, &mut hits, Coherence::Coherent)
            .expect("packet");
        w.accel
            .intersect_packet(&rays, &mut incoherent, Coherence::Incoherent)
            .expect("packet");
        assert_eq!(
            hits, incoherent,
            "{kind:?}: coherent and incoherent packets"
        );
        let mut blocked = vec![false; rays.len()];
        w.accel
            .occluded_packet(&shadows, &mut blocked)
            .expect("packet");
        let (mut hit, mut skipped) = (0, 0);
        for (i, r) in rays.iter().enumerate() {
            assert_eq!(
                hits[i],
                w.accel.intersect(r).expect("ray"),
                "{kind:?} ray {i}"
            );
            let alone = match shadows[i].skip {
                Some(s) => w.accel.occluded_except(r, s).expect("ray"),
                None => w.accel.occluded(r).expect("ray"),
            };
            assert_eq!(blocked[i], alone, "{kind:?} shadow ray {i}");
            hit += usize::from(hits[i].is_some());
            skipped += usize::from(
                shadows[i].skip.is_some() && !alone && w.accel.occluded(r).expect("ray"),
            );
        }
        // Not vacuous: many rays hit something, and on Embree leaving the light out changed
        // some answers (obvhs tests the light too: `occluded_except`'s default).
        eprintln!(
            "{kind:?}: {hit} of {} rays hit, {skipped} shadow rays cleared by the skip",
            rays.len()
        );
        assert!(hit > 50, "{kind:?}: {hit} hits");
        assert_eq!(
            skipped > 0,
            kind == AccelKind::Embree,
            "{kind:?}: {skipped} skipped"
        );
    }
}

#[test]
fn path_is_traced_as_a_wavefront_and_path_scalar_is_not() {
    // The comparisons above hold trivially if `path` were traced one path at a time too: the
    // render loop takes the wavefront exactly where `is_wavefront` says.
    assert_eq!(IntegratorKind::default(), IntegratorKind::Path);
    assert!(IntegratorKind::Path.is_wavefront());
    for kind in [
        IntegratorKind::PathScalar,
        IntegratorKind::Direct,
        IntegratorKind::Sppm,
    ] {
        assert!(!kind.is_wavefront(), "{kind:?}");
    }
    assert_eq!(IntegratorKind::PathScalar.estimator(), IntegratorKind::Path);
    assert_eq!(IntegratorKind::Direct.estimator(), IntegratorKind::Direct);
}

#[test]
fn wavefront_profile_counts_every_query_and_times_the_stages_that_ran() {
    // The render's wavefront profile (`render --stats`): on a scene without media every ray the
    // tracers count is a lane of a camera or shadow packet or a single bounce query, the
    // camera rays are the samples, and the media stage never runs; the packet counts are those
    // of cutting each tile's queue into packets of the back-end's width (35×19 at 3 spp: tiles
    // of 16×16, 16×3, 3×16 and 3×3 pixels, in one pass of one chunk each, partial packets
    // included). A scalar render has no profile.
    use metarender::integrator::accumulation::Control;
    use metarender::integrator::wavefront::Stage;
    use std::time::Duration;
    let one_pass = |world: &World| {
        let mut control = Control {
            pass_spp: Some(world.scene.settings.spp),
            ..Control::all(&|_, _| {})
        };
        let (_, stats, count) =
            metarender::integrator::render_passes(world, 2, &mut control).expect("render");
        assert_eq!(count.passes, 1);
        stats
    };
    let path = repo().join("scenes/killeroo.toml");
    let (w, h, spp) = (35u32, 19u32, 3u32);
    let side = |n: u32| [16, 16, n - 32];
    let tile_packets = |width: u64| {
        let mut n = 0;
        for tw in side(w) {
            for th in [16, h - 16] {
                n += (u64::from(tw * th * spp)).div_ceil(width);
            }
        }
        n
    };
    for (kind, width) in [(AccelKind::Embree, 16), (AccelKind::Obvhs, 1)] {
        let wave = world(&path, (w, h, spp), IntegratorKind::Path, kind);
        assert!(!wave.has_media());
        let stats = one_pass(&wave);
        let p = stats.wavefront.expect("a wavefront profile");
        eprintln!("{kind:?}: {p:?}");
        assert_eq!(p.width, width, "{kind:?}");
        assert_eq!(p.camera.lanes, stats.samples, "{kind:?}");
        assert_eq!(p.camera.packets, tile_packets(width as u64), "{kind:?}");
        assert_eq!(
            p.camera.lanes + p.bounce.lanes + p.shadow.lanes,
            stats.rays,
            "{kind:?}: every ray counted once"
        );
        assert_eq!((p.media, p.carried_shadows), (0, 0), "{kind:?}");
        assert!(p.bounce.lanes > 0 && p.shadow.lanes > 0, "{kind:?}");
        for (what, packets) in [("bounce", p.bounce), ("shadow", p.shadow)] {
            let occupancy = packets.occupancy();
            assert!(
                occupancy <= width as f64 && packets.packets * width as u64 >= packets.lanes,
                "{kind:?}: {occupancy} lanes per {what} packet"
            );
        }
        assert_eq!(p.stage(Stage::Media), Duration::ZERO, "{kind:?}");
        for s in [
            Stage::Generate,
            Stage::Intersect,
            Stage::Shade,
            Stage::Shadow,
        ] {
            assert!(p.stage(s) > Duration::ZERO, "{kind:?}: {s:?} not timed");
        }
    }
    // With a medium: the rays that may meet the lens go to the media queue, which their
    // tracers carry (one query at least each), and the media stage is timed.
    let lens = repo().join("scenes/killeroo-luneburg.toml");
    let lensed = world(&lens, (w, h, spp), IntegratorKind::Path, AccelKind::Embree);
    let stats = one_pass(&lensed);
    let p = stats.wavefront.expect("a wavefront profile");
    eprintln!("lens: {p:?}, {} rays", stats.rays);
    assert!(p.media > 0 && p.stage(Stage::Media) > Duration::ZERO);
    assert!(p.camera.lanes <= stats.samples);
    assert!(
        p.camera.lanes + p.bounce.lanes + p.shadow.lanes + p.media + p.carried_shadows
            <= stats.rays
    );
    let scalar = world(
        &path,
        (w, h, spp),
        IntegratorKind::PathScalar,
        AccelKind::Embree,
    );
    assert_eq!(one_pass(&scalar).wavefront, None);
}

#[test]
fn render_stats_print_the_wavefront_line_for_path_only() {
    // `render --stats` of a 32×16 Killeroo at 2 spp: 1,024 camera rays, in 64 full packets of
    // 16 on Embree; `path-scalar` has no wavefront and prints no such line.
    let dir = Dir::new();
    let scene = repo().join("scenes/killeroo.toml");
    let scene = scene.to_str().expect("utf-8 path");
    let run = |integrator: &str| {
        let out = crate::common::metarender(
            &dir.path(""),
            &[
                "render",
                scene,
                "-o",
                "out.exr",
                "--spp",
                "2",
                "--set",
                "render.width=32",
                "--set",
                "render.height=16",
                "--integrator",
                integrator,
                "--stats",
            ],
        );
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(out.status.success(), "{err}");
        err
    };
    let wave = run("path");
    let line = wave
        .lines()
        .find(|l| l.starts_with("wavefront: generate "))
        .unwrap_or_else(|| panic!("no wavefront line in:\n{wave}"));
    assert!(line.contains("media 0.0 %"), "{line}");
    assert!(
        line.contains("packets of 16: camera 64 × 16.0 lanes"),
        "{line}"
    );
    assert!(!run("path-scalar").contains("wavefront:"));
}
