//! Metamaterial optics for metarender, independent of any ray-tracing back-end.
//!
//! \[Etter\] "Developing an Algorithm for Visualizing Metamaterials" (the paper in
//! ../shared/paper). \[LP09\] Leonhardt & Philbin, Transformation optics and the
//! geometry of light, Progress in Optics 53 (2009). docs/design.md §3 fixes the paper's
//! loose ends; §4 lists the oracles this crate is tested against (`oracles.rs`).
//!
//! Modules, one per concept: [`transform`] (Φ, Φ⁻¹, DΦ, D²Φ), [`sdf`] (domains Ω),
//! [`metric`] (g(x), ∂g, Christoffel symbols), [`geodesic`] (RK4 / DOPRI5 on
//! [Etter, Eq. 17]), [`march`] (transformed distance estimators, [Etter, Eq. 8–16]),
//! [`interface`] (generalized Snell's law, [Etter, Eq. 19–31]), [`exact`] (closed-form
//! crossings of the built-ins, for rays that meet no surface inside Ω), [`expr_media`]
//! (user expressions), [`medium`] (a placed medium and its single entry point),
//! [`spec`] (the scene-file table) and [`trace`] (`metarender trace`).
//!
//! # Using it from the renderer / CLI
//!
//! 1. Deserialize each `[[objects]]` table with `type = "medium"` into a
//!    [`spec::MediumSpec`] (serde, `deny_unknown_fields`) and call
//!    [`spec::MediumSpec::build`]; a [`spec::SpecError`] names the offending key.
//! 2. For rendering, put [`medium::Medium::bounds`] into the acceleration structure,
//!    find entries with [`medium::Medium::intersect`], and call
//!    [`medium::Medium::transport`] with a geometry callback that intersects each
//!    chord inside Ω with the scene's triangles and returns the hit's fraction along
//!    the chord (keep the hit record in the closure).
//! 3. For `metarender trace`, call [`trace::trace`] and print the result with
//!    `serde_json`: it serializes to exactly docs/design.md §5's JSON.
//!
//! ```
//! use glam::DVec3;
//! use metarender_media::medium::{Chord, Status};
//! use metarender_media::spec::MediumSpec;
//! use metarender_media::trace::trace;
//!
//! // (the CLI deserializes from TOML; any serde format works)
//! let spec: MediumSpec = serde_json::from_str(r#"{
//!     "type": "medium", "name": "cloak", "medium": "pendry-cloak",
//!     "inner_radius": 0.5, "outer_radius": 1.0, "center": [0, 0, 0]
//! }"#).unwrap();
//! let cloak = spec.build().map_err(|e| e.to_string()).unwrap();
//!
//! // renderer: entry point, then transport with a geometry callback
//! let (o, d) = (DVec3::new(-3.0, 0.3, 0.0), DVec3::X);
//! let t = cloak.intersect(o, d, 1e-9, f64::INFINITY).unwrap();
//! let out = cloak
//!     .transport(o + d * t, d, &mut |chord: &Chord| {
//!         // intersect chord.start → chord.end with the scene; Some(fraction) on a hit
//!         let _ = chord;
//!         None
//!     })
//!     .unwrap();
//! assert_eq!(out.status, Status::Exited);
//! assert!((out.direction - d).length() < 1e-9); // the cloak is invisible
//!
//! // CLI: the §5 JSON
//! let json = serde_json::to_string(&trace(&[cloak], o, d).unwrap()).unwrap();
//! assert!(json.starts_with(r#"{"events":[{"kind":"enter","object":"cloak""#));
//! ```

#![deny(unsafe_code)]
// `!(x > 0.0)` is deliberate throughout: it is true for NaN, which must be rejected too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

#[cfg(test)]
macro_rules! assert_close {
    ($got:expr, $want:expr, $eps:expr) => {{
        let (got, want, eps) = (&$got, &$want, $eps as f64);
        let diff = $crate::test_util::Diff::diff(got, want);
        assert!(
            diff <= eps,
            "assert_close failed: {}\n  got:  {:?}\n  want: {:?}\n  diff: {:e} > eps {:e}",
            stringify!($got),
            got,
            want,
            diff,
            eps
        );
    }};
}

pub mod error;
pub mod exact;
pub mod expr_media;
pub mod geodesic;
pub mod interface;
pub mod march;
pub mod medium;
pub mod metric;
pub mod sdf;
pub mod spec;
pub mod trace;
pub mod transform;

pub use error::MediaError;

#[cfg(test)]
pub(crate) mod test_util {
    use glam::{DMat3, DVec3};
    /// The point a message names after "at (" (errors print points as `(x, y, z)`).
    pub fn named_point(message: &str) -> DVec3 {
        let s = &message[message.find("at (").expect("a point") + 4..];
        let v: Vec<f64> = s[..s.find(')').expect("a closing parenthesis")]
            .split(", ")
            .map(|t| t.parse().expect("a number"))
            .collect();
        DVec3::new(v[0], v[1], v[2])
    }

    /// A seeded generator of uniform numbers in [−1, 1) (an LCG: reproducible test cases).
    pub fn uniform(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    /// Distance between a computed and an expected value (max-abs for vectors/matrices).
    pub trait Diff {
        fn diff(&self, other: &Self) -> f64;
    }
    impl Diff for f64 {
        fn diff(&self, o: &f64) -> f64 {
            (self - o).abs()
        }
    }
    impl Diff for DVec3 {
        fn diff(&self, o: &DVec3) -> f64 {
            (*self - *o).abs().max_element()
        }
    }
    impl Diff for DMat3 {
        fn diff(&self, o: &DMat3) -> f64 {
            (*self - *o)
                .to_cols_array()
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()))
        }
    }
}

#[cfg(test)]
mod exact_checks;
#[cfg(test)]
mod oracles;
