//! pbrt-v4's graphics state: the current transformation matrix and what attribute blocks save
//! and restore (the material, the area light, `ReverseOrientation`), and the named coordinate
//! systems.
//!
//! As pbrt-v4's `BasicSceneBuilder` (src/pbrt/scene.cpp): every transform directive
//! post-multiplies the CTM (`Translate` makes `CTM · T`), so the directive written last acts on
//! the object first; `Transform` and `ConcatTransform` take their 16 numbers column by column
//! (pbrt transposes them); `LookAt` multiplies by the camera-from-world matrix of its frame.
//! `AttributeBegin` saves the whole state, `TransformBegin` (deprecated in v4) the CTM only.
//! Named materials and textures are not part of the state: they are global, as in pbrt-v4.

use std::collections::HashMap;

use glam::{DMat3, DMat4, DVec3, DVec4};

use super::Loc;

/// Which material the shapes that follow get.
#[derive(Debug, Clone, PartialEq)]
pub enum MaterialRef {
    /// pbrt's default: diffuse, reflectance 0.5.
    Default,
    /// The n-th `Material` directive.
    Anonymous(usize),
    /// `NamedMaterial "name"`, where it was named.
    Named(String, Loc),
}

/// What an attribute block saves.
#[derive(Debug, Clone)]
pub struct Attributes {
    /// The current transformation matrix: object to world.
    pub ctm: DMat4,
    /// `ReverseOrientation`: normals, and the side area lights emit on, are flipped.
    pub reverse_orientation: bool,
    /// The current material.
    pub material: MaterialRef,
    /// The index of the current `AreaLightSource`, if any.
    pub area_light: Option<usize>,
}

/// The graphics state with its stack and the named coordinate systems.
#[derive(Debug)]
pub struct GraphicsState {
    /// The current state.
    pub cur: Attributes,
    /// Saved states: the state, whether only the CTM is restored (`TransformBegin`), and
    /// where the block began.
    stack: Vec<(Attributes, bool, Loc)>,
    /// `CoordinateSystem` names, and `camera` once the camera is declared.
    named: HashMap<String, DMat4>,
}

impl Default for GraphicsState {
    fn default() -> Self {
        GraphicsState {
            cur: Attributes {
                ctm: DMat4::IDENTITY,
                reverse_orientation: false,
                material: MaterialRef::Default,
                area_light: None,
            },
            stack: Vec::new(),
            named: HashMap::new(),
        }
    }
}

/// pbrt's `LookAt`: the camera-from-world matrix of the frame at `eye` looking at `look` with
/// `up` (`right = up × dir`, `up' = dir × right`: pbrt's left-handed camera space), or `None`
/// when `up` is parallel to the view or the eye is the target.
pub fn look_at(eye: DVec3, look: DVec3, up: DVec3) -> Option<DMat4> {
    let dir = (look - eye).try_normalize()?;
    let right = up.try_normalize()?.cross(dir).try_normalize()?;
    let new_up = dir.cross(right);
    let world_from_camera = DMat4::from_cols(
        right.extend(0.0),
        new_up.extend(0.0),
        dir.extend(0.0),
        eye.extend(1.0),
    );
    Some(world_from_camera.inverse())
}

/// pbrt's `Rotate theta x y z` (degrees, right-handed about the normalized axis), or `None` for
/// a zero axis.
pub fn rotate(theta_deg: f64, axis: DVec3) -> Option<DMat4> {
    let a = axis.try_normalize()?;
    Some(DMat4::from_mat3(DMat3::from_axis_angle(
        a,
        theta_deg.to_radians(),
    )))
}

/// A matrix from 16 numbers in pbrt's order (column by column: the translation is 12, 13, 14).
pub fn from_pbrt_order(m: &[f64]) -> DMat4 {
    let c = |i: usize| DVec4::new(m[4 * i], m[4 * i + 1], m[4 * i + 2], m[4 * i + 3]);
    DMat4::from_cols(c(0), c(1), c(2), c(3))
}

impl GraphicsState {
    /// Post-multiplies the CTM by `m`.
    pub fn concat(&mut self, m: DMat4) {
        self.cur.ctm *= m;
    }

    /// `AttributeBegin` (`transform_only`: `TransformBegin`).
    pub fn push(&mut self, transform_only: bool, loc: Loc) {
        self.stack.push((self.cur.clone(), transform_only, loc));
    }

    /// `AttributeEnd` (`transform_only`: `TransformEnd`): restores the state saved by the
    /// matching begin. A message when there is none, or it is of the other kind (the state is
    /// restored anyway, as pbrt-v4 does after its warning).
    pub fn pop(&mut self, transform_only: bool) -> Result<(), String> {
        let Some((saved, only, begin)) = self.stack.pop() else {
            return Err("without a matching begin: skipped".into());
        };
        if only {
            self.cur.ctm = saved.ctm;
        } else {
            self.cur = saved;
        }
        if only == transform_only {
            Ok(())
        } else {
            Err(format!(
                "closes the block begun at {begin}: approximated (restored as that block)"
            ))
        }
    }

    /// Where each block still open began (at the end of the file).
    pub fn open_blocks(&self) -> impl Iterator<Item = &Loc> {
        self.stack.iter().map(|(_, _, l)| l)
    }

    /// `CoordinateSystem name`: names the CTM.
    pub fn name_coordinate_system(&mut self, name: &str) {
        self.named.insert(name.to_owned(), self.cur.ctm);
    }

    /// Names `m` (the camera's world-from-camera matrix as `camera`, as pbrt does).
    pub fn name_matrix(&mut self, name: &str, m: DMat4) {
        self.named.insert(name.to_owned(), m);
    }

    /// `CoordSysTransform name`: makes the named matrix the CTM; `false` for an unknown name.
    pub fn use_coordinate_system(&mut self, name: &str) -> bool {
        match self.named.get(name) {
            Some(&m) => {
                self.cur.ctm = m;
                true
            }
            None => false,
        }
    }
}
