//! Loops over lanes (docs/design.md §3.9): the wavefront's per-lane maths, written once as a
//! scalar function that inlines, run in a loop over many lanes that the compiler vectorizes.
//!
//! The release target is baseline x86-64, so that one binary runs on any node of a cluster;
//! its SSE2 has no 32-bit vector multiply and four f32 lanes at most. [`over_lanes!`] compiles
//! a lane loop also for AVX-512, AVX2 with FMA and SSE4.1, and the CPU picks the widest it has
//! at run time (the `multiversion` crate, which writes the feature test and the
//! `#[target_feature]` call, so no `unsafe` here). Rust contracts no `a * b + c` into an FMA on
//! its own, so every version gives the scalar function's bits.
//!
//! What vectorizes (docs/benchmarks.md, "Light sampling over lanes"): a loop whose body is
//! branch-free arithmetic, inlined, calling nothing (libm's `sincosf` has no vector form:
//! [`sin_cos_2pi`](super::sampling::sin_cos_2pi)), reading arrays of structs and storing each
//! result field to its own column (structure of arrays): a loop that stores structs stays
//! scalar.

/// Compiles the lane loop `fn` for the SIMD levels of the module doc, chosen at run time.
macro_rules! over_lanes {
    ($(#[$meta:meta])* $vis:vis fn $($rest:tt)*) => {
        $(#[$meta])*
        #[multiversion::multiversion(targets(
            "x86_64+avx512f+avx512bw+avx512dq+avx512vl+avx2+fma",
            "x86_64+avx2+fma",
            "x86_64+sse4.1"
        ))]
        $vis fn $($rest)*
    };
}

pub(crate) use over_lanes;
