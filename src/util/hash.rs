//! The hash behind every random stream: SplitMix64's finalizer, and what turns its bits into
//! numbers in [0, 1).

/// The largest f32 below one: samples in [0, 1) are clamped to it.
pub const ONE_MINUS_EPSILON: f32 = 1.0 - f32::EPSILON / 2.0;

/// SplitMix64's finalizer: a good 64-bit mix.
pub const fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A seeded stream of uniform numbers in [0, 1) (24 bits each) for tests that need many
/// reproducible random inputs.
#[cfg(test)]
pub fn seeded_uniform(seed: u64) -> impl FnMut() -> f32 {
    let mut state = seed;
    move || {
        state = mix(state);
        (state >> 40) as f32 / (1u32 << 24) as f32
    }
}
