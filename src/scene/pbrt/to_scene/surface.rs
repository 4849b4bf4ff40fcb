//! A shape's `alpha`, a material's `displacement` and `normalmap`: pbrt-v4's float textures as the scene
//! format's `alpha`/`alpha_texture` and `displacement`/`displacement_texture` keys
//! ([`crate::scene::surface_maps`], which reads images as pbrt-v4's `FloatImageTexture`).
//!
//! pbrt-v4 tests a shape's alpha at every hit (`GeometricPrimitive::Intersect`): alpha 0 is a
//! hole, a fraction a keeps the hit with probability a, the same for the same ray — what the
//! scene format's cut-outs do. The alpha is the shape's, the material the material's, so each
//! (material, alpha) pair of shapes becomes a material of its own: the material's table with
//! the alpha keys added, written once.

use std::fmt::Write as _;

use super::{Builder, Sidedness, Tex};
use crate::scene::pbrt::Loc;
use crate::scene::pbrt::params::{Float, ParamList};
use crate::scene::pbrt::parser::{Error, Param};
use crate::scene::translated::{num, string};

/// What a shape's `alpha` asks.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Alpha {
    /// 1, or no `alpha`.
    Opaque,
    /// 0: every ray passes.
    Hole,
    /// The TOML keys of a fraction or a texture.
    Keys(String),
}

impl Builder {
    /// The shape's `alpha` (`"float alpha"` or `"texture alpha"`).
    pub(super) fn alpha(&mut self, p: &[Param]) -> Result<Alpha, Error> {
        let tex = match p.float_or_texture("alpha")? {
            None => return Ok(Alpha::Opaque),
            Some(Float::Value(a)) => Tex {
                value: glam::DVec3::splat(a),
                image: None,
            },
            Some(Float::Texture(t, at)) => self.texture_named(&t, &at)?,
        };
        let a = tex.value.x;
        Ok(match &tex.image {
            None if a <= 0.0 => Alpha::Hole,
            None if a >= 1.0 => Alpha::Opaque,
            None => Alpha::Keys(format!("alpha = {}\n", num(a))),
            Some(image) => {
                if !(0.0..=1.0).contains(&a) {
                    self.warn(
                        &image.loc,
                        format!("Texture {:?}: alpha scale {a} outside [0, 1]: approximated by clamping", image.name),
                    );
                }
                Alpha::Keys(format!(
                    "alpha = {}\nalpha_texture = {}\n",
                    num(a.clamp(0.0, 1.0)),
                    image.table()
                ))
            }
        })
    }

    /// The TOML material of a `kind` shape of `material` with alpha `keys`: a variant of the
    /// material with them, written the first time; the material itself (with a warning) where
    /// the scene format takes no alpha (spheres, emitters).
    pub(super) fn with_alpha(
        &mut self,
        material: &str,
        keys: &str,
        kind: &str,
        loc: &Loc,
    ) -> String {
        let id = (material.to_owned(), keys.to_owned());
        if let Some(v) = self.alpha_variants.get(&id) {
            return v.clone();
        }
        let head = format!("name = {}\n", string(material));
        let body = self
            .materials
            .iter()
            .find_map(|t| t.body.strip_prefix(&head))
            .map(str::to_owned);
        // The scene format's emitters and mixes take no alpha (a mix's materials may).
        let takes = |b: &str| {
            !["emissive", "mix"]
                .iter()
                .any(|t| b.starts_with(&format!("type = \"{t}\"")))
        };
        let body = match body {
            Some(b) if kind != "sphere" && takes(&b) => b,
            other => {
                let what = match other {
                    _ if kind == "sphere" => "a sphere",
                    Some(b) if b.starts_with("type = \"mix\"") => "a mix material",
                    _ => "an area light",
                };
                self.warn(
                    loc,
                    format!("Shape {kind:?}: alpha on {what} approximated by opaque"),
                );
                return material.to_owned();
            }
        };
        let variant = format!("{material} alpha #{}", self.alpha_variants.len());
        let table = self.material_table(format!("name = {}\n{body}{keys}", string(&variant)), loc);
        self.materials.push(table);
        self.alpha_variants.insert(id, variant.clone());
        variant
    }

    /// The TOML keys of a material's `displacement`: an image's, as a bump map in world units
    /// (pbrt-v4's `BumpMap`); a constant displaces without tilting, so it adds none.
    pub(super) fn displacement(&mut self, p: &[Param]) -> Result<String, Error> {
        let tex = match p.float_or_texture("displacement")? {
            Some(Float::Texture(t, at)) => self.texture_named(&t, &at)?,
            _ => return Ok(String::new()),
        };
        let mut keys = String::new();
        if let Some(image) = &tex.image {
            let _ = writeln!(keys, "displacement = {}", num(tex.value.x));
            let _ = writeln!(keys, "displacement_texture = {}", image.table());
        }
        Ok(keys)
    }

    /// The TOML key of a material's `normalmap`: its image as a tangent-space normal map
    /// (pbrt-v4's `NormalMap`: read linear, repeated, in pbrt's texture coordinates, in the
    /// frame of ∂p/∂u and the shading normal, as the scene format's `normal_texture` is); a
    /// missing image is skipped with a warning.
    pub(super) fn normal_map(&mut self, p: &[Param]) -> Result<String, Error> {
        let Some((file, at)) = p.string("normalmap")? else {
            return Ok(String::new());
        };
        let path = self.resolve(&file);
        if metarender_texture::resolve(&self.dir, &file).is_none() {
            self.warn(
                &at,
                format!("normalmap: image {} not found: skipped", path.display()),
            );
            return Ok(String::new());
        }
        let image = super::Image {
            file: path,
            mapping: [1.0, 1.0, 0.0, 0.0],
            wrap: "repeat",
            encoding: "linear",
            name: file,
            loc: at.clone(),
        };
        self.images.entry(image.table()).or_insert(at);
        Ok(format!("normal_texture = {}\n", image.table()))
    }
}

impl Builder {
    /// `Material "mix"` of the named materials `names` with `amount` (pbrt-v4's
    /// `MixMaterial`: the second chosen with probability `amount` at each hit): the scene
    /// format's `mix`; the one material itself for an amount of 0 or 1. Its orientation is the
    /// likelier material's; where either is `interface` (no surface), the likelier material
    /// stands for the mix (approximated).
    pub(super) fn mix(
        &mut self,
        names: &[String],
        amount: f64,
        at: &Loc,
        loc: &Loc,
    ) -> Result<Option<(String, Sidedness)>, Error> {
        let mut made = Vec::new();
        for n in names {
            match self.named.get(n) {
                Some(m) => made.push(m.clone()),
                None => {
                    return Err((
                        at.clone(),
                        format!("Material \"mix\": no named material {n:?}"),
                    ));
                }
            }
        }
        let likelier = usize::from(amount >= 0.5);
        if amount <= 0.0 || amount >= 1.0 {
            return Ok(made[usize::from(amount >= 1.0)].clone());
        }
        let (Some(first), Some(second)) = (&made[0], &made[1]) else {
            self.warn(loc, format!("Material \"mix\" (amount {amount}) of an \"interface\": approximated by the likelier material {:?}", names[likelier]));
            return Ok(made[likelier].clone());
        };
        let side = [first.1, second.1][likelier];
        Ok(Some((
            format!(
                "type = \"mix\"\nmaterials = [{}, {}]\namount = {}\n",
                string(&names[0]),
                string(&names[1]),
                num(amount)
            ),
            side,
        )))
    }
}
