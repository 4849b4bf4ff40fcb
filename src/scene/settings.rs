//! `[render]` and `[camera]`: the sections as a scene file writes them, and the render settings
//! and the camera they are checked into.

use glam::Vec3;
use serde::Deserialize;
use toml::Spanned;

use super::check;
use super::error::SceneError;
use super::locator::Locator;
use crate::accel::AccelKind;
use crate::geometry::BvhFlavor;
use crate::render::camera::Camera;
use crate::render::film::{Aovs, ToneMap};

/// Longest path in bounces, in `render.max_depth` and `--max-depth`.
pub const MAX_DEPTH: u32 = 1000;

/// The light transport algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum IntegratorKind {
    /// Path tracing with NEE, MIS and Russian roulette, traced as a wavefront: queues of
    /// paths, camera rays in packets (docs/design.md §3.9).
    #[default]
    Path,
    /// Direct lighting with shadow rays and specular chains.
    Direct,
    /// Stochastic progressive photon mapping; `spp` counts its iterations.
    Sppm,
    /// `Path`'s estimator traced one path at a time: the reference the wavefront is tested
    /// against (docs/design.md §3.9).
    PathScalar,
}

/// Parameters of stochastic progressive photon mapping ([HJ09]; pbrt-v4's names).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SppmParams {
    /// Initial gather radius (None: 1% of the scene's bounding-sphere radius).
    pub radius: Option<f32>,
    /// Photons per iteration (None: one per pixel).
    pub photons: Option<u32>,
    /// Fraction α of new photons kept in each radius update, in (0, 1).
    pub alpha: f32,
}

impl IntegratorKind {
    /// The name `render.integrator` gives it.
    pub fn as_str(self) -> &'static str {
        match self {
            IntegratorKind::Path => "path",
            IntegratorKind::Direct => "direct",
            IntegratorKind::Sppm => "sppm",
            IntegratorKind::PathScalar => "path-scalar",
        }
    }

    /// Whether it is traced as a wavefront ([`crate::integrator::wavefront`]): `path` is,
    /// the others trace one path at a time.
    pub fn is_wavefront(self) -> bool {
        self == IntegratorKind::Path
    }

    /// The estimator it runs: `path-scalar`'s is `path`'s.
    pub fn estimator(self) -> IntegratorKind {
        match self {
            IntegratorKind::PathScalar => IntegratorKind::Path,
            kind => kind,
        }
    }
}

/// Render settings after validation.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Longest path in bounces.
    pub max_depth: u32,
    /// Bounces a `path` sample makes before Russian roulette may end it.
    pub rr_depth: u32,
    /// Seed of the sample sequence.
    pub seed: u64,
    /// The light transport algorithm.
    pub integrator: IntegratorKind,
    /// Worker threads; 0 = one per core.
    pub threads: usize,
    /// Extra EXR channels.
    pub aovs: Aovs,
    /// PNG tone mapping.
    pub tonemap: ToneMap,
    /// PNG exposure in stops.
    pub exposure: f32,
    /// The ray-tracing back-end.
    pub accel: AccelKind,
    /// The BVH flavour the back-end builds (for meshes without a `bvh` of their own).
    pub bvh: BvhFlavor,
    /// Whether `bvh` is left to the scene's size (`bvh = "auto"`, the default): the loader
    /// sets it by [`BvhFlavor::auto`] once the meshes are read.
    pub bvh_auto: bool,
    /// `integrator = "sppm"`'s parameters.
    pub sppm: SppmParams,
    /// How often `render` writes a checkpoint of the film state (None: never).
    pub checkpoint: Option<std::time::Duration>,
}

/// `[render]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderSection {
    /// Image width in pixels.
    pub width: Spanned<u32>,
    /// Image height in pixels.
    pub height: Spanned<u32>,
    /// Samples per pixel.
    pub spp: Spanned<u32>,
    /// Longest path, in bounces (`direct`: longest specular chain).
    pub max_depth: Spanned<u32>,
    /// Bounces before Russian roulette may end a path (`path`).
    pub rr_depth: u32,
    /// Seed of the sample sequence.
    pub seed: u64,
    /// `path`, `direct`, `sppm` or `wavefront`.
    pub integrator: Spanned<String>,
    /// Worker threads; 0 means one per core.
    pub threads: usize,
    /// Extra EXR channels: any of `albedo`, `normal`, `depth`.
    pub aovs: Vec<Spanned<String>>,
    /// PNG tone mapping: `clamp`, `reinhard` or `aces`.
    pub tonemap: Spanned<String>,
    /// PNG exposure in stops.
    pub exposure: f32,
    /// The ray-tracing back-end [default: `crate::accel::AccelKind::default()`].
    pub accel: Option<Spanned<String>>,
    /// The BVH flavour: `auto` (default: by the scene's size), `fast`, `balanced` or `compact`.
    pub bvh: Spanned<String>,
    /// `[render.sppm]`: parameters of `integrator = "sppm"`.
    pub sppm: SppmSection,
    /// How often `render` checkpoints the film state: a duration such as `"10m"` or `"90s"`.
    pub checkpoint: Option<Spanned<String>>,
}

/// `[render.sppm]`: stochastic progressive photon mapping (pbrt-v4's parameters).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SppmSection {
    /// Initial gather radius [default: 1% of the scene's bounding-sphere radius].
    pub radius: Option<Spanned<f32>>,
    /// Photons per iteration [default: one per pixel].
    pub photons: Option<Spanned<u32>>,
    /// Fraction of new photons kept per iteration, in (0, 1) [default: 2/3].
    pub alpha: Spanned<f32>,
}

impl Default for SppmSection {
    fn default() -> Self {
        SppmSection {
            radius: None,
            photons: None,
            alpha: Spanned::new(0..0, 2.0 / 3.0),
        }
    }
}

impl Default for RenderSection {
    fn default() -> Self {
        RenderSection {
            width: Spanned::new(0..0, 640),
            height: Spanned::new(0..0, 480),
            spp: Spanned::new(0..0, 16),
            max_depth: Spanned::new(0..0, 5),
            rr_depth: 5,
            seed: 0,
            integrator: Spanned::new(0..0, "path".into()),
            threads: 0,
            aovs: Vec::new(),
            tonemap: Spanned::new(0..0, "clamp".into()),
            exposure: 0.0,
            accel: None,
            bvh: Spanned::new(0..0, "auto".into()),
            sppm: SppmSection::default(),
            checkpoint: None,
        }
    }
}

/// Checks `[render]`.
///
/// # Errors
/// [`SceneError`] at the first value out of range or unknown name.
pub fn settings(loc: &Locator<'_>, r: &RenderSection) -> Result<RenderSettings, SceneError> {
    for (v, key) in [(&r.width, "width"), (&r.height, "height"), (&r.spp, "spp")] {
        if *v.get_ref() == 0 {
            return Err(loc.error(v.span(), format!("render.{key} must be positive")));
        }
    }
    if *r.max_depth.get_ref() > MAX_DEPTH {
        return Err(loc.error(
            r.max_depth.span(),
            format!("render.max_depth must be at most {}", MAX_DEPTH),
        ));
    }
    let bvh = crate::geometry::bvh::render_setting(r.bvh.get_ref())
        .map_err(|e| loc.error(r.bvh.span(), e))?;
    let integrator = match r.integrator.get_ref().as_str() {
        "path" => IntegratorKind::Path,
        "direct" => IntegratorKind::Direct,
        "sppm" => IntegratorKind::Sppm,
        "path-scalar" => IntegratorKind::PathScalar,
        other => {
            return Err(loc.error(
                r.integrator.span(),
                format!("unknown integrator {other:?} (known: path, direct, sppm, path-scalar)"),
            ));
        }
    };
    let mut aovs = Aovs::default();
    for a in &r.aovs {
        match a.get_ref().as_str() {
            "albedo" => aovs.albedo = true,
            "normal" => aovs.normal = true,
            "depth" => aovs.depth = true,
            other => {
                return Err(loc.error(
                    a.span(),
                    format!("unknown aov {other:?} (known: albedo, normal, depth)"),
                ));
            }
        }
    }
    let tonemap = match r.tonemap.get_ref().as_str() {
        "clamp" => ToneMap::Clamp,
        "reinhard" => ToneMap::Reinhard,
        "aces" => ToneMap::Aces,
        other => {
            return Err(loc.error(
                r.tonemap.span(),
                format!("unknown tonemap {other:?} (known: clamp, reinhard, aces)"),
            ));
        }
    };
    if !r.exposure.is_finite() {
        return Err(loc.error(0..0, "render.exposure must be finite"));
    }
    let sppm = sppm(loc, &r.sppm)?;
    let checkpoint = match &r.checkpoint {
        Some(c) => Some(
            parse_duration(c.get_ref())
                .map_err(|e| loc.error(c.span(), format!("render.checkpoint: {e}")))?,
        ),
        None => None,
    };
    Ok(RenderSettings {
        width: *r.width.get_ref(),
        height: *r.height.get_ref(),
        spp: *r.spp.get_ref(),
        max_depth: *r.max_depth.get_ref(),
        rr_depth: r.rr_depth,
        seed: r.seed,
        integrator,
        threads: r.threads,
        aovs,
        tonemap,
        exposure: r.exposure,
        accel: match &r.accel {
            Some(a) => a.get_ref().parse().map_err(|e| loc.error(a.span(), e))?,
            None => AccelKind::default(),
        },
        bvh: bvh.unwrap_or_default(),
        bvh_auto: bvh.is_none(),
        sppm,
        checkpoint,
    })
}

/// Parses a duration such as `10m`, `2h`, `90s`, `1h 30m` or `0s` (`render.checkpoint`,
/// `--checkpoint`, `--time-limit`).
///
/// # Errors
/// A message saying what is expected.
pub fn parse_duration(s: &str) -> Result<std::time::Duration, String> {
    humantime::parse_duration(s.trim())
        .map_err(|e| format!("{s:?} is not a duration such as 10m, 2h or 90s ({e})"))
}

/// Checks `[render.sppm]`.
///
/// # Errors
/// [`SceneError`] at a value out of range.
fn sppm(loc: &Locator<'_>, s: &SppmSection) -> Result<SppmParams, SceneError> {
    let radius = match &s.radius {
        Some(r) => Some(super::check::positive(loc, r, "render.sppm.radius")?),
        None => None,
    };
    if let Some(p) = s.photons.as_ref().filter(|p| *p.get_ref() == 0) {
        return Err(loc.error(p.span(), "render.sppm.photons must be positive"));
    }
    let alpha = *s.alpha.get_ref();
    if !(alpha > 0.0 && alpha < 1.0) {
        return Err(loc.error(
            s.alpha.span(),
            format!("render.sppm.alpha must be in (0, 1), not {alpha}"),
        ));
    }
    Ok(SppmParams {
        radius,
        photons: s.photons.as_ref().map(|p| *p.get_ref()),
        alpha,
    })
}

/// `[camera]`: a perspective camera, optionally with a thin lens.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSection {
    /// Where the eye is.
    pub eye: Vec3,
    /// The point it looks at.
    pub look_at: Vec3,
    /// The up direction.
    #[serde(default = "default_up")]
    pub up: Vec3,
    /// Vertical field of view in degrees.
    #[serde(default = "default_fov")]
    pub fov: Spanned<f32>,
    /// Radius of the thin lens (0: a pinhole).
    #[serde(default = "zero")]
    pub lens_radius: Spanned<f32>,
    /// Distance of the plane in focus [default: |look_at − eye|].
    pub focus_distance: Option<Spanned<f32>>,
}

fn default_up() -> Vec3 {
    Vec3::Y
}

fn default_fov() -> Spanned<f32> {
    Spanned::new(0..0, 40.0)
}

fn zero() -> Spanned<f32> {
    Spanned::new(0..0, 0.0)
}

/// Checks `[camera]` (required to render).
///
/// # Errors
/// [`SceneError`] when there is none, or a value is out of range.
pub fn camera(
    loc: &Locator<'_>,
    cam: Option<&Spanned<CameraSection>>,
    s: &RenderSettings,
) -> Result<Camera, SceneError> {
    let cam = cam.ok_or_else(|| loc.error(0..0, "no [camera]: rendering needs one"))?;
    let c = cam.get_ref();
    let fov = *c.fov.get_ref();
    if !(fov > 0.0 && fov < 180.0) {
        return Err(loc.error(
            c.fov.span(),
            format!("camera.fov must be in (0, 180) degrees, not {fov}"),
        ));
    }
    if !(c.eye.is_finite() && c.look_at.is_finite() && c.up.is_finite())
        || crate::render::camera::frame_f64(c.eye, c.look_at, c.up).is_none()
    {
        return Err(loc.error(
            cam.span(),
            "camera: eye, look_at and up must be finite and span a frame",
        ));
    }
    // Camera rays start at the eye in f32, as the ray tracers take them (check::MAX_COORDINATE);
    // `look_at` and `up` only give directions (the frame is made in f64), so they may be far.
    check::point(loc, &Spanned::new(cam.span(), c.eye), "camera: eye")?;
    let lens = *c.lens_radius.get_ref();
    if !(lens >= 0.0 && lens.is_finite()) {
        return Err(loc.error(
            c.lens_radius.span(),
            format!("camera.lens_radius must be ≥ 0, not {lens}"),
        ));
    }
    let focus = match &c.focus_distance {
        Some(f) => {
            let d = *f.get_ref();
            if !(d > 0.0 && d.is_finite()) {
                return Err(loc.error(
                    f.span(),
                    format!("camera.focus_distance must be positive, not {d}"),
                ));
            }
            d
        }
        // In f64: the distance of points 1e20 apart squares past f32's range.
        None => c
            .look_at
            .as_dvec3()
            .distance(c.eye.as_dvec3())
            .min(f64::from(f32::MAX)) as f32,
    };
    let aspect = s.width as f32 / s.height as f32;
    Ok(Camera::new(c.eye, c.look_at, c.up, fov, aspect).with_lens(lens, focus))
}

/// The camera `trace` uses when the scene has none (it never renders).
pub fn default_camera() -> Camera {
    Camera::new(Vec3::Z, Vec3::ZERO, Vec3::Y, 40.0, 1.0)
}
