//! metarender: a renderer for optical metamaterials inside large ordinary scenes.
//!
//! Embree 4 does all triangle intersection ([`accel`]); metamaterial volumes are Embree user
//! geometry whose callbacks run the algorithms of the paper (crate `metarender-media`).

#![deny(unsafe_code)]
#![warn(clippy::undocumented_unsafe_blocks)]

pub mod accel;
pub mod cli;
pub mod geometry;
pub mod input;
pub mod limits;
pub mod msg;
pub mod output;
pub mod render;
pub mod scene;
pub mod volume;
