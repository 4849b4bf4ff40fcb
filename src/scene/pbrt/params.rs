//! Reading a directive's parameter list: each value by name and by the types pbrt-v4 accepts
//! for it, marking it read, so that whatever the importer did not read can be warned about
//! (nothing is dropped silently).
//!
//! As pbrt-v4's `ParameterDictionary`: a lookup matches the name and the type; a parameter of
//! the right name but another type is not read (pbrt reports it unused, here it is warned
//! about as skipped).

use glam::DVec3;

use super::Loc;
use super::parser::{Error, Param, Values};
use super::spectra::{self, Named};

/// A colour parameter as written: a colour (with the reason it is approximate, if it is),
/// or the name of a texture.
#[derive(Debug, Clone, PartialEq)]
pub enum Colour {
    /// RGB, and why it only approximates the spectrum written.
    Rgb(DVec3, Option<String>),
    /// `"texture name" "tex"`.
    Texture(String, Loc),
    /// `"spectrum name" "file.spd"`: a spectrum file, as written (a string that is none of
    /// pbrt-v4's named spectra).
    File(String, Loc),
}

/// A float parameter: a number or a texture's name.
#[derive(Debug, Clone, PartialEq)]
pub enum Float {
    /// A number.
    Value(f64),
    /// `"texture name" "tex"`.
    Texture(String, Loc),
}

/// How a spectrum is meant: pbrt-v4 reads RGB as albedo, unbounded or illuminant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpectrumUse {
    /// A reflectance or an index.
    Plain,
    /// Emission: a `blackbody` is normalised to luminance 1, an RGB taken as it is.
    Illuminant,
}

/// The lookups of a parameter list.
pub trait ParamList {
    /// The parameter `name` of one of `types`, marked read.
    fn find(&self, name: &str, types: &[&str]) -> Option<&Param>;

    /// The numbers of `name` of one of `types`.
    fn nums(&self, name: &str, types: &[&str]) -> Option<(&[f64], &Loc)> {
        self.find(name, types).and_then(|p| match &p.values {
            Values::Nums(v) => Some((v.as_slice(), &p.loc)),
            _ => None,
        })
    }

    /// A single `float`.
    ///
    /// # Errors
    /// More than one value.
    fn float(&self, name: &str) -> Result<Option<f64>, Error> {
        one(self.nums(name, &["float"]), name)
    }

    /// A single `integer`.
    ///
    /// # Errors
    /// More than one value.
    fn int(&self, name: &str) -> Result<Option<i64>, Error> {
        Ok(one(self.nums(name, &["integer"]), name)?.map(|x| x as i64))
    }

    /// A single `string`.
    ///
    /// # Errors
    /// More than one value.
    fn string(&self, name: &str) -> Result<Option<(String, Loc)>, Error> {
        match self.find(name, &["string"]) {
            Some(Param {
                values: Values::Strs(v),
                loc,
                ..
            }) if v.len() == 1 => Ok(Some((v[0].clone(), loc.clone()))),
            Some(p) => Err((p.loc.clone(), format!("\"string {name}\" takes one value"))),
            None => Ok(None),
        }
    }

    /// All `string` values of `name`.
    fn strings(&self, name: &str) -> Option<(Vec<String>, Loc)> {
        match self.find(name, &["string"]) {
            Some(Param {
                values: Values::Strs(v),
                loc,
                ..
            }) => Some((v.clone(), loc.clone())),
            _ => None,
        }
    }

    /// A single `bool`.
    ///
    /// # Errors
    /// More than one value.
    fn boolean(&self, name: &str) -> Result<Option<bool>, Error> {
        match self.find(name, &["bool"]) {
            Some(Param {
                values: Values::Bools(v),
                ..
            }) if v.len() == 1 => Ok(Some(v[0])),
            Some(p) => Err((p.loc.clone(), format!("\"bool {name}\" takes one value"))),
            None => Ok(None),
        }
    }

    /// A `float` or a float `texture`.
    ///
    /// # Errors
    /// More than one value.
    fn float_or_texture(&self, name: &str) -> Result<Option<Float>, Error> {
        match self.find(name, &["float", "texture"]) {
            Some(Param {
                values: Values::Strs(v),
                loc,
                ..
            }) if v.len() == 1 => Ok(Some(Float::Texture(v[0].clone(), loc.clone()))),
            Some(Param {
                values: Values::Nums(v),
                ..
            }) if v.len() == 1 => Ok(Some(Float::Value(v[0]))),
            Some(p) => Err((
                p.loc.clone(),
                format!("\"{} {name}\" takes one value", p.ty),
            )),
            None => Ok(None),
        }
    }

    /// A colour: `rgb`, `spectrum` (named or sampled), `blackbody`, or a `texture`.
    ///
    /// # Errors
    /// A malformed sampled spectrum, a bad temperature, a count that is not one colour.
    fn colour(&self, name: &str, usage: SpectrumUse) -> Result<Option<Colour>, Error> {
        let Some(p) = self.find(name, &["rgb", "spectrum", "blackbody", "texture"]) else {
            return Ok(None);
        };
        let bad = |why: &str| Err((p.loc.clone(), format!("\"{} {name}\": {why}", p.ty)));
        let c = match (&p.values, p.ty.as_str()) {
            (Values::Nums(v), "rgb") if v.len() == 3 => {
                Colour::Rgb(DVec3::new(v[0], v[1], v[2]), None)
            }
            (Values::Nums(v), "blackbody") if v.len() == 1 => match spectra::blackbody(v[0]) {
                Some(c) if usage == SpectrumUse::Illuminant => Colour::Rgb(c, None),
                // pbrt normalises a blackbody to its peak when it is not emission.
                Some(c) => Colour::Rgb(c / c.max_element(), None),
                None => return bad("the temperature must be positive"),
            },
            (Values::Nums(v), "spectrum") => match spectra::sampled(v) {
                Some(c) => Colour::Rgb(
                    c,
                    Some("a sampled spectrum read at 611, 549 and 464 nm: approximated".into()),
                ),
                None => return bad("expected wavelength-value pairs, wavelengths increasing"),
            },
            (Values::Strs(v), "spectrum") if v.len() == 1 => match spectra::named(&v[0]) {
                Some(Named::Rgb(c)) => Colour::Rgb(c, None),
                Some(Named::Illuminant { exact }) => Colour::Rgb(
                    DVec3::ONE,
                    (!exact).then(|| format!("illuminant {:?} approximated as white", v[0])),
                ),
                None => Colour::File(v[0].clone(), p.loc.clone()),
            },
            (Values::Strs(v), "texture") if v.len() == 1 => {
                Colour::Texture(v[0].clone(), p.loc.clone())
            }
            _ => return bad("takes one colour"),
        };
        Ok(Some(c))
    }
}

impl ParamList for [Param] {
    fn find(&self, name: &str, types: &[&str]) -> Option<&Param> {
        let p = self
            .iter()
            .rev()
            .find(|p| p.name == name && types.contains(&p.ty.as_str()))?;
        p.used.set(true);
        Some(p)
    }
}

/// The single value of a numeric parameter.
fn one(found: Option<(&[f64], &Loc)>, name: &str) -> Result<Option<f64>, Error> {
    match found {
        Some((&[x], _)) => Ok(Some(x)),
        Some((_, loc)) => Err((loc.clone(), format!("{name:?} takes one value"))),
        None => Ok(None),
    }
}
