//! pbrt-v4's spectra as the RGB the scene format takes.
//!
//! The scene format is RGB, pbrt-v4 spectral. A spectrum is read at three wavelengths, the
//! dominant wavelengths of the sRGB primaries: 611 nm (red), 549 nm (green), 464 nm (blue).
//! The named metals' complex indices (pbrt-v4's measured `metal-Ag`, `-Al`, `-Au`, `-Cu` and
//! `-CuZn`) are instead what reproduces pbrt-v4's own colours: per channel, the (η, k) whose
//! Fresnel reflectance matches, in least squares over angles of incidence from 0° to 87°, the
//! linear-sRGB reflectance pbrt-v4 renders for a smooth plane of the metal under a white sky
//! (`scripts/pbrt-metals.py` runs pbrt-v4 and fits them; rms error 0.0005 or less per channel,
//! gold's red 0.004, which pbrt-v4 renders at 1.02, above any reflectance). Read at the three
//! wavelengths instead, gold came out 8 % too green and 10 % too little red at normal
//! incidence, against pbrt-v4's render of the Killeroo (`tests/it/reference_renders.rs`). The
//! other named spectra (`metal-MgO`, `metal-TiO2`, the glasses) are pbrt's tables read at the
//! three wavelengths (computed once from pbrt-v4's data, not copied); a glass's single index is
//! the green one. A sampled `spectrum [λ v λ v …]` is interpolated the same way here. A
//! `blackbody T` light colour is Planck's law at the three wavelengths, scaled to luminance 1,
//! as pbrt-v4 divides an emitter's spectrum by its photometric integral. Colours of emitters
//! given as RGB are taken as they are: pbrt-v4's RGB illuminant spectra are normalised so that
//! `rgb L [1 1 1]` renders white of value 1.

use glam::DVec3;

/// The wavelengths (nm) each channel is read at.
pub const WAVELENGTHS: [f64; 3] = [611.0, 549.0, 464.0];

/// A named spectrum: the metals' `eta` and `k`, the glasses' index, the standard illuminants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Named {
    /// Per channel (a metal's η or k; a glass's index in every channel).
    Rgb(DVec3),
    /// An illuminant: its colour, and whether it is white in sRGB (D65) rather than only
    /// approximated as white.
    Illuminant { exact: bool },
}

/// The named spectrum `name`, if pbrt-v4 has it.
pub fn named(name: &str) -> Option<Named> {
    let rgb = |r, g, b| Some(Named::Rgb(DVec3::new(r, g, b)));
    let glass = |n| Some(Named::Rgb(DVec3::splat(n)));
    match name {
        "metal-Ag-eta" => rgb(0.1299, 0.1229, 0.1543),
        "metal-Ag-k" => rgb(4.1130, 3.3260, 2.4290),
        "metal-Al-eta" => rgb(1.4220, 0.9249, 0.5950),
        "metal-Al-k" => rgb(7.7130, 6.5990, 5.3510),
        "metal-Au-eta" => rgb(0.1239, 0.4080, 1.5675),
        "metal-Au-k" => rgb(11.7270, 2.3540, 1.7160),
        "metal-Cu-eta" => rgb(0.1513, 0.9746, 1.2135),
        "metal-Cu-k" => rgb(3.4150, 2.6190, 2.3660),
        "metal-CuZn-eta" => rgb(0.4428, 0.5209, 1.1255),
        "metal-CuZn-k" => rgb(4.1370, 2.6610, 1.8100),
        "metal-MgO-eta" => rgb(1.7360, 1.7405, 1.7503),
        "metal-TiO2-eta" => rgb(2.8890, 2.9565, 3.1201),
        "metal-MgO-k" | "metal-TiO2-k" => rgb(0.0, 0.0, 0.0),
        "glass-BK7" => glass(1.5186),
        "glass-BAF10" => glass(1.6731),
        "glass-FK51A" => glass(1.4878),
        "glass-LASF9" => glass(1.8560),
        "glass-F5" => glass(1.6772),
        "glass-F10" => glass(1.7337),
        "glass-F11" => glass(1.7913),
        "stdillum-D65" => Some(Named::Illuminant { exact: true }),
        n if n.starts_with("stdillum-") || n == "illum-acesD60" => {
            Some(Named::Illuminant { exact: false })
        }
        _ => None,
    }
}

/// The named spectrum a spectrum file of pbrt's older scenes stands for, by its name:
/// `…/Au.eta.spd` is `metal-Au-eta` (pbrt-v4 ships those tables built in).
pub fn named_for_file(file: &str) -> Option<(String, DVec3)> {
    let stem = std::path::Path::new(file).file_stem()?.to_str()?;
    let (metal, part) = stem.rsplit_once('.')?;
    let name = format!("metal-{metal}-{part}");
    match named(&name)? {
        Named::Rgb(c) => Some((name, c)),
        Named::Illuminant { .. } => None,
    }
}

/// The numbers of a spectrum file (pbrt's `.spd`: wavelength–value pairs, `#` comments), read
/// as [`sampled`]; `None` when it is not that.
pub fn from_file_text(text: &str) -> Option<DVec3> {
    let mut pairs = Vec::new();
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or("");
        for word in line.split_whitespace() {
            pairs.push(word.parse::<f64>().ok().filter(|x| x.is_finite())?);
        }
    }
    sampled(&pairs)
}

/// A sampled spectrum `[λ0 v0 λ1 v1 …]` (λ increasing) read at the three wavelengths, or
/// `None` for an odd count or wavelengths out of order.
pub fn sampled(pairs: &[f64]) -> Option<DVec3> {
    if pairs.len() < 2 || pairs.len() % 2 != 0 {
        return None;
    }
    let points: Vec<(f64, f64)> = pairs.chunks(2).map(|c| (c[0], c[1])).collect();
    if points.windows(2).any(|w| w[1].0 <= w[0].0) {
        return None;
    }
    let at = |l: f64| {
        let (first, last) = (points[0], points[points.len() - 1]);
        if l <= first.0 {
            return first.1;
        }
        if l >= last.0 {
            return last.1;
        }
        let i = points.partition_point(|p| p.0 <= l);
        let ((a, x), (b, y)) = (points[i - 1], points[i]);
        x + (y - x) * (l - a) / (b - a)
    };
    Some(DVec3::from(WAVELENGTHS.map(at)))
}

/// The colour of a blackbody at `kelvin`, of luminance 1 (Rec. 709 weights), or `None` for a
/// temperature that is not positive.
pub fn blackbody(kelvin: f64) -> Option<DVec3> {
    if kelvin <= 0.0 {
        return None;
    }
    // Planck's law up to constant factors: λ⁻⁵ / (exp(hc / λkT) − 1).
    const HC_OVER_K: f64 = 1.438_776_877e-2; // m·K
    let planck = |nm: f64| {
        let l = nm * 1e-9;
        l.powi(-5) / ((HC_OVER_K / (l * kelvin)).exp() - 1.0)
    };
    let c = DVec3::from(WAVELENGTHS.map(planck));
    Some(c / luminance(c))
}

/// Rec. 709 luminance.
pub fn luminance(c: DVec3) -> f64 {
    c.dot(DVec3::new(0.2126, 0.7152, 0.0722))
}
