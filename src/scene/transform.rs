//! Object transforms: the steps a scene file lists ([`TransformOp`]), composed the way pbrt
//! composes its transform directives.
//!
//! pbrt post-multiplies the current transformation matrix with each directive, so in
//! `transform = [{ scale = 0.5 }, { rotate = [-60, 0, 0, 1] }, { translate = [100, 200, -140] }]`
//! the translation is applied to the object first and the scale last:
//! `world_from_object = S · R · T`.
//!
//! ```
//! use metarender::scene::transform::{TransformOp, compose};
//! use glam::Vec3;
//! let m = compose(&[TransformOp::Scale(metarender::scene::check::Rgb(Vec3::splat(2.0))),
//!                   TransformOp::Translate(Vec3::X)]).unwrap();
//! assert_eq!(m.transform_point3(Vec3::ZERO), Vec3::new(2.0, 0.0, 0.0));
//! ```

use glam::{Affine3A, Mat3, Mat4, Vec3};
use serde::Deserialize;

use super::check::Rgb;

/// One step of an object's transform, composed like pbrt's (the first listed is outermost).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "lowercase")]
pub enum TransformOp {
    /// Move by a vector.
    Translate(Vec3),
    /// `[angle_degrees, axis_x, axis_y, axis_z]`.
    Rotate([f32; 4]),
    /// A uniform factor or one per axis.
    Scale(Rgb),
    /// A 4×4 matrix, row-major (the last row must be 0 0 0 1).
    Matrix([f32; 16]),
}

/// Why a transform was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TransformError {
    /// A rotation about the zero vector.
    #[error("transform step {0}: rotation axis must not be zero")]
    ZeroAxis(usize),
    /// A matrix whose last row is not 0 0 0 1.
    #[error("transform step {0}: matrix must be affine (last row 0 0 0 1)")]
    Projective(usize),
    /// The composition cannot be inverted (a zero scale, a singular matrix) or is not finite.
    #[error("transform is singular or not finite (determinant {})", crate::util::msg::num(f64::from(*.0)))]
    Singular(f32),
}

/// The object-to-world transform of the steps, composed like pbrt's.
///
/// # Errors
/// [`TransformError`] for a zero rotation axis, a projective matrix, or a singular result.
pub fn compose(ops: &[TransformOp]) -> Result<Affine3A, TransformError> {
    let mut m = Affine3A::IDENTITY;
    for (i, op) in ops.iter().enumerate() {
        let step = match *op {
            TransformOp::Translate(t) => Affine3A::from_translation(t),
            TransformOp::Rotate([angle, x, y, z]) => {
                let axis = Vec3::new(x, y, z);
                if axis.length_squared() == 0.0 {
                    return Err(TransformError::ZeroAxis(i + 1));
                }
                Affine3A::from_mat3(Mat3::from_axis_angle(axis.normalize(), angle.to_radians()))
            }
            TransformOp::Scale(s) => Affine3A::from_scale(s.0),
            TransformOp::Matrix(r) => {
                if r[12] != 0.0 || r[13] != 0.0 || r[14] != 0.0 || r[15] != 1.0 {
                    return Err(TransformError::Projective(i + 1));
                }
                // Row-major in the file; glam is column-major.
                Affine3A::from_mat4(Mat4::from_cols_array(&r).transpose())
            }
        };
        m *= step;
    }
    let det = m.matrix3.determinant();
    if !(det.is_finite() && det.abs() > 1e-12 && m.translation.is_finite()) {
        return Err(TransformError::Singular(det));
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn composes_like_pbrt_killeroo() {
        // pbrt: Scale 0.5 · Rotate −60 z · Translate (100, 200, −140), applied to the origin.
        let m = compose(&[
            TransformOp::Scale(Rgb(Vec3::splat(0.5))),
            TransformOp::Rotate([-60.0, 0.0, 0.0, 1.0]),
            TransformOp::Translate(Vec3::new(100.0, 200.0, -140.0)),
        ])
        .unwrap();
        let p = m.transform_point3(Vec3::ZERO);
        let (s, c) = (-60f32.to_radians()).sin_cos();
        let want = 0.5 * Vec3::new(100.0 * c - 200.0 * s, 100.0 * s + 200.0 * c, -140.0);
        assert!((p - want).length() < 1e-4, "{p} vs {want}");
        // A row-major matrix equals the steps it spells out.
        let t = compose(&[TransformOp::Matrix([
            1.0, 0.0, 0.0, 5.0, 0.0, 1.0, 0.0, 6.0, 0.0, 0.0, 1.0, 7.0, 0.0, 0.0, 0.0, 1.0,
        ])])
        .unwrap();
        assert_eq!(t.transform_point3(Vec3::ZERO), Vec3::new(5.0, 6.0, 7.0));
        assert!(matches!(
            compose(&[TransformOp::Scale(Rgb(Vec3::new(1.0, 0.0, 1.0)))]),
            Err(TransformError::Singular(_))
        ));
    }
}
