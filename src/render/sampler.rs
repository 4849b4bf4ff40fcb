//! Per-sample random numbers that depend only on (seed, pixel, sample index).
//!
//! Each camera sample owns a small PCG32 stream seeded by hashing its coordinates, so the image
//! is the same whatever the number of threads or the order tiles finish in.

use glam::Vec2;

/// A PCG32 generator (O'Neill 2014, XSH-RR output).
#[derive(Debug, Clone)]
pub struct Sampler {
    state: u64,
    inc: u64,
}

/// SplitMix64's finalizer: a good 64-bit mix.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Sampler {
    /// The stream of sample `index` of pixel (x, y) under `seed`.
    pub fn new(seed: u64, x: u32, y: u32, index: u32) -> Sampler {
        let key = mix(seed ^ mix((u64::from(x) << 32) | u64::from(y)) ^ mix(u64::from(index) + 1));
        let mut s = Sampler {
            state: 0,
            inc: (mix(key) << 1) | 1,
        };
        s.next_u32();
        s.state = s.state.wrapping_add(key);
        s.next_u32();
        s
    }

    /// The next 32 random bits.
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        xorshifted.rotate_right((old >> 59) as u32)
    }

    /// A uniform number in [0, 1).
    pub fn next_1d(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
    }

    /// A uniform point in [0, 1)².
    pub fn next_2d(&mut self) -> Vec2 {
        Vec2::new(self.next_1d(), self.next_1d())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_mean_and_variance() {
        let mut s = Sampler::new(7, 3, 4, 0);
        let n = 100_000;
        let xs: Vec<f64> = (0..n).map(|_| f64::from(s.next_1d())).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        // Standard error of the mean is sqrt(1/12 / n) ≈ 0.0009; allow 5σ.
        assert!((mean - 0.5).abs() < 0.0046, "mean {mean}");
        assert!((var - 1.0 / 12.0).abs() < 0.002, "var {var}");
    }

    #[test]
    fn streams_differ_by_pixel_and_index_and_repeat_by_key() {
        let a = Sampler::new(1, 0, 0, 0).next_u32();
        assert_eq!(a, Sampler::new(1, 0, 0, 0).next_u32());
        assert_ne!(a, Sampler::new(1, 1, 0, 0).next_u32());
        assert_ne!(a, Sampler::new(1, 0, 1, 0).next_u32());
        assert_ne!(a, Sampler::new(1, 0, 0, 1).next_u32());
        assert_ne!(a, Sampler::new(2, 0, 0, 0).next_u32());
    }
}
