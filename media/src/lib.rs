//! Metamaterial optics for metarender, independent of any ray-tracing back-end.
//!
//! [Etter] "Developing an Algorithm for Visualizing Metamaterials" (the paper in
//! ../shared/paper).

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
mod oracles;
