//! Choosing one light among many in proportion to its power, in O(1) per choice: the alias
//! table of Walker and Vose ([PBR4] pbrt-v4 §A.1, `AliasTable`; `PowerLightSampler`, §12.6.2).
//!
//! Next-event estimation past a few lights and the photon pass of SPPM both draw their light
//! here (docs/design.md §3.7), so a scene of 100 000 emitting triangles costs one shadow ray
//! per light sample, not 100 000.
//!
//! ```
//! use metarender::render::light_sampler::LightSampler;
//! let s = LightSampler::new(&[1.0, 3.0]);
//! assert_eq!(s.pmf(1), 0.75);
//! let (k, pmf, _) = s.sample(0.9);
//! assert_eq!((k, pmf), (1, 0.75));
//! ```

use glam::DVec3;

use super::emission::SceneSphere;
use super::light::Light;

/// One bin of the table: its own item kept with probability `q`, else `alias`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Bin {
    /// The probability of keeping this bin's own item.
    q: f32,
    /// The item drawn otherwise.
    alias: u32,
    /// The bin's own item's probability mass.
    pmf: f32,
}

/// Lights (or any items) chosen with probability proportional to non-negative weights;
/// uniformly when every weight is zero.
#[derive(Debug, Clone, PartialEq)]
pub struct LightSampler {
    bins: Vec<Bin>,
}

impl LightSampler {
    /// The sampler of items weighted by `weights` (negative or non-finite weights count as
    /// zero). Built by Vose's method in f64, so an item of weight zero is never drawn.
    pub fn new<W: Into<f64> + Copy>(weights: &[W]) -> LightSampler {
        let n = weights.len();
        let w = |x: W| {
            let x: f64 = x.into();
            if x.is_finite() { x.max(0.0) } else { 0.0 }
        };
        let sum: f64 = weights.iter().map(|&x| w(x)).sum();
        let p: Vec<f64> = if sum > 0.0 {
            weights.iter().map(|&x| w(x) / sum).collect()
        } else {
            vec![1.0 / n as f64; n]
        };
        // Scaled so that the mean is 1: below 1 a bin has room for an alias.
        let mut q: Vec<f64> = p.iter().map(|&p| p * n as f64).collect();
        let (mut under, mut over): (Vec<usize>, Vec<usize>) = (0..n).partition(|&i| q[i] < 1.0);
        let mut alias: Vec<usize> = (0..n).collect();
        while let (Some(&u), Some(&o)) = (under.last(), over.last()) {
            under.pop();
            alias[u] = o;
            // The over-full item gives bin u what it lacks.
            q[o] -= 1.0 - q[u];
            if q[o] < 1.0 {
                over.pop();
                under.push(o);
            }
        }
        // What is left is full to round-off.
        for i in under.into_iter().chain(over) {
            q[i] = 1.0;
        }
        LightSampler {
            bins: (0..n)
                .map(|i| Bin {
                    q: q[i] as f32,
                    alias: alias[i] as u32,
                    pmf: p[i] as f32,
                })
                .collect(),
        }
    }

    /// The sampler of `lights` by their power (its luminance) in the scene bounded by `sphere`.
    pub fn by_power(lights: &[Light], sphere: &SceneSphere) -> LightSampler {
        // In f64, where the power of a light as large as f32 coordinates allow is finite.
        let power: Vec<f64> = lights.iter().map(|l| luminance(l.power(sphere))).collect();
        LightSampler::new(&power)
    }

    /// The item `u` ∈ [0, 1) chooses, its probability, and `u` stretched back over [0, 1)
    /// within the choice (sample reuse: the remapped numbers a light gets are as stratified as
    /// the `u`s that chose it). The sampler must not be empty.
    pub fn sample(&self, u: f32) -> (usize, f32, f32) {
        let n = self.bins.len();
        let scaled = u * n as f32;
        let k = (scaled as usize).min(n - 1);
        let up = (scaled - k as f32).clamp(0.0, ONE_MINUS_EPSILON);
        let bin = &self.bins[k];
        if up < bin.q {
            (k, bin.pmf, (up / bin.q).min(ONE_MINUS_EPSILON))
        } else {
            let a = bin.alias as usize;
            let rest = ((up - bin.q) / (1.0 - bin.q)).min(ONE_MINUS_EPSILON);
            (a, self.bins[a].pmf, rest)
        }
    }

    /// The probability that [`LightSampler::sample`] chooses item `k`.
    pub fn pmf(&self, k: usize) -> f32 {
        self.bins[k].pmf
    }
}

/// The largest f32 below 1.
const ONE_MINUS_EPSILON: f32 = 1.0 - f32::EPSILON / 2.0;

/// The luminance of a linear sRGB colour (Rec. 709 weights).
fn luminance(c: DVec3) -> f64 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}
