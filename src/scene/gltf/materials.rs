//! glTF materials as `type = "pbr"` tables (`src/scene/pbr_material.rs`): the metallic–
//! roughness parameters with `KHR_materials_emissive_strength`, `KHR_materials_transmission`,
//! `KHR_materials_ior` and `KHR_texture_transform`, each texture with its file, transform and
//! wrap mode. What the table cannot say is one warning naming the material.

use std::fmt::Write as _;
use std::path::PathBuf;

use gltf::material::AlphaMode;
use gltf::texture::WrappingMode;
use serde_json::Value;

use crate::scene::translated::{num, string};

/// One material translated.
pub struct Translated {
    /// The table's body (without `[[materials]]`).
    pub table: String,
    /// The texture-coordinate set its textures read (the base colour's, else the first's).
    pub uv_set: u32,
    /// The material as messages name it: `materials[3] "name"`.
    pub what: String,
}

/// A texture reference: the image, its coordinate set, its transform.
struct TextureUse<'a> {
    texture: gltf::Texture<'a>,
    tex_coord: u32,
    transform: Option<Transform>,
}

/// `KHR_texture_transform`.
#[derive(Debug, Clone, Copy)]
struct Transform {
    offset: [f32; 2],
    rotation: f32,
    scale: [f32; 2],
    /// The texture-coordinate set it overrides the reference's with.
    tex_coord: Option<u32>,
}

impl<'a> TextureUse<'a> {
    fn of_info(info: &gltf::texture::Info<'a>) -> TextureUse<'a> {
        TextureUse {
            texture: info.texture(),
            tex_coord: info.tex_coord(),
            transform: info.texture_transform().map(|t| Transform {
                offset: t.offset(),
                rotation: t.rotation(),
                scale: t.scale(),
                tex_coord: t.tex_coord(),
            }),
        }
    }

    /// For the normal texture, whose transform the crate leaves as JSON.
    fn of_json(texture: gltf::Texture<'a>, tex_coord: u32, ext: Option<&Value>) -> TextureUse<'a> {
        let pair = |v: Option<&Value>, d: [f32; 2]| {
            v.and_then(Value::as_array)
                .filter(|a| a.len() == 2)
                .map_or(d, |a| {
                    [0, 1].map(|i| a[i].as_f64().unwrap_or(f64::from(d[i])) as f32)
                })
        };
        TextureUse {
            texture,
            tex_coord,
            transform: ext.map(|e| Transform {
                offset: pair(e.get("offset"), [0.0; 2]),
                rotation: e.get("rotation").and_then(Value::as_f64).unwrap_or(0.0) as f32,
                scale: pair(e.get("scale"), [1.0; 2]),
                tex_coord: e.get("texCoord").and_then(Value::as_u64).map(|s| s as u32),
            }),
        }
    }

    fn set(&self) -> u32 {
        self.transform
            .and_then(|t| t.tex_coord)
            .unwrap_or(self.tex_coord)
    }
}

/// The TOML name of each glTF material: its own where that is unique and not empty, else
/// `#INDEX`.
pub fn names(doc: &gltf::Document) -> Vec<String> {
    let all: Vec<Option<&str>> = doc.materials().map(|m| m.name()).collect();
    all.iter()
        .enumerate()
        .map(|(i, n)| match n {
            Some(n)
                if !n.is_empty()
                    && !n.starts_with('#')
                    && all.iter().filter(|m| **m == Some(*n)).count() == 1 =>
            {
                (*n).to_owned()
            }
            _ => format!("#{i}"),
        })
        .collect()
}

/// The name of the material of primitives that name none (glTF's default material).
pub const DEFAULT: &str = "#default";

/// The table of glTF's default material: white, fully metallic, fully rough.
pub fn default_table() -> String {
    format!("type = \"pbr\"\nname = {}\n", string(DEFAULT))
}

/// Translates `m` named `name`, with `images` the file (or skip warning) of each image;
/// appends its warnings.
pub fn translate(
    m: &gltf::Material<'_>,
    name: &str,
    images: &[Result<PathBuf, String>],
    warnings: &mut Vec<String>,
) -> Translated {
    let at = format!("materials[{}] {name:?}", m.index().unwrap_or(0));
    let mut t = format!("type = \"pbr\"\nname = {}\n", string(name));
    let pbr = m.pbr_metallic_roughness();
    let [r, g, b, a] = pbr.base_color_factor();
    let _ = writeln!(
        t,
        "base_color = [{}, {}, {}]",
        num(r.into()),
        num(g.into()),
        num(b.into())
    );
    if a != 1.0 {
        let _ = writeln!(t, "alpha = {}", num(a.into()));
    }
    let _ = writeln!(t, "metallic = {}", num(pbr.metallic_factor().into()));
    let _ = writeln!(t, "roughness = {}", num(pbr.roughness_factor().into()));
    let e = m.emissive_factor();
    if e != [0.0; 3] {
        let _ = writeln!(
            t,
            "emission = [{}, {}, {}]",
            num(e[0].into()),
            num(e[1].into()),
            num(e[2].into())
        );
    }
    if let Some(s) = m.emissive_strength() {
        let _ = writeln!(t, "emission_strength = {}", num(s.into()));
    }
    match m.alpha_mode() {
        AlphaMode::Opaque => {}
        AlphaMode::Mask => {
            let _ = writeln!(
                t,
                "alpha_mode = \"mask\"\nalpha_cutoff = {}",
                num(m.alpha_cutoff().unwrap_or(0.5).into())
            );
        }
        AlphaMode::Blend => {
            let _ = writeln!(t, "alpha_mode = \"blend\"");
        }
    }
    if let Some(tr) = m.transmission() {
        let f = tr.transmission_factor();
        if f > 0.0 {
            let _ = writeln!(t, "transmission = {}", num(f.into()));
            if f < 1.0 {
                warnings.push(format!(
                    "{at}: transmission {f} approximated by {}",
                    if f >= 0.5 {
                        "a thin glass sheet"
                    } else {
                        "an opaque surface"
                    }
                ));
            }
        }
        if tr.transmission_texture().is_some() {
            warnings.push(format!(
                "{at}: transmissionTexture skipped (the factor alone is read)"
            ));
        }
    }
    if let Some(ior) = m.ior() {
        let _ = writeln!(t, "ior = {}", num(ior.max(1.0).into()));
    }
    let mut uses: Vec<(&str, TextureUse<'_>)> = Vec::new();
    if let Some(i) = pbr.base_color_texture() {
        uses.push(("base_color_texture", TextureUse::of_info(&i)));
    }
    if let Some(i) = pbr.metallic_roughness_texture() {
        uses.push(("metallic_roughness_texture", TextureUse::of_info(&i)));
    }
    if let Some(n) = m.normal_texture() {
        if n.scale() != 1.0 {
            let _ = writeln!(t, "normal_scale = {}", num(n.scale().into()));
        }
        let ext = n.extension_value("KHR_texture_transform");
        uses.push((
            "normal_texture",
            TextureUse::of_json(n.texture(), n.tex_coord(), ext),
        ));
    }
    if let Some(i) = m.emissive_texture() {
        uses.push(("emission_texture", TextureUse::of_info(&i)));
    }
    if m.occlusion_texture().is_some() {
        warnings.push(format!(
            "{at}: occlusionTexture skipped (the path tracer computes occlusion from the geometry)"
        ));
    }
    let uv_set = uses.first().map_or(0, |(_, u)| u.set());
    for (key, u) in &uses {
        if u.set() != uv_set {
            warnings.push(format!(
                "{at}: {key} reads TEXCOORD_{} but the material's textures read TEXCOORD_{uv_set}: approximated by TEXCOORD_{uv_set}",
                u.set()
            ));
        }
        if let Some(line) = texture_line(key, u, images, &at, warnings) {
            t.push_str(&line);
        }
    }
    Translated {
        table: t,
        uv_set,
        what: at,
    }
}

/// `key = { file = …, … }`, or none (and a warning) for an image that is skipped.
fn texture_line(
    key: &str,
    u: &TextureUse<'_>,
    images: &[Result<PathBuf, String>],
    at: &str,
    warnings: &mut Vec<String>,
) -> Option<String> {
    let file = match images.get(u.texture.source().index()) {
        Some(Ok(f)) => f,
        Some(Err(w)) => {
            warnings.push(w.clone());
            return None;
        }
        None => return None,
    };
    let sampler = u.texture.sampler();
    let wrap = |w: WrappingMode| match w {
        WrappingMode::Repeat => "repeat",
        WrappingMode::ClampToEdge => "clamp",
        WrappingMode::MirroredRepeat => "mirror",
    };
    let (s, tw) = (wrap(sampler.wrap_s()), wrap(sampler.wrap_t()));
    if s != tw {
        warnings.push(format!(
            "{at}: {key}: the sampler wraps S ({s}) and T ({tw}) differently: approximated by {s} for both"
        ));
    }
    let mut line = format!(
        "{key} = {{ file = {}, wrap = \"{s}\"",
        string(&file.to_string_lossy())
    );
    if let Some(Transform {
        offset,
        rotation,
        scale,
        ..
    }) = u.transform
    {
        let _ = write!(
            line,
            ", offset = [{}, {}], rotation = {}, scale = [{}, {}]",
            num(offset[0].into()),
            num(offset[1].into()),
            num(rotation.into()),
            num(scale[0].into()),
            num(scale[1].into())
        );
    }
    line.push_str(" }\n");
    Some(line)
}
