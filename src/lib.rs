//! metarender: a renderer for optical metamaterials inside large ordinary scenes.
//!
//! Loading a scene file gives a back-end-neutral description ([`scene`]); a back-end builds its
//! acceleration structure from it ([`accel`]: Embree 4 by default), and the two together make a
//! [`world::World`] that the integrators render ([`integrator`]). Metamaterial volumes are the
//! back-end's custom primitives, whose intersection and transport run the algorithms of the
//! paper (crate `metarender-media`, bridged in [`media_bridge`]).

#![deny(unsafe_code)]
#![warn(clippy::undocumented_unsafe_blocks)]

pub mod accel;
pub mod batch;
pub mod cli;
pub mod geometry;
pub mod input;
pub mod integrator;
pub mod limits;
pub mod media_bridge;
pub mod msg;
pub mod output;
pub mod render;
pub mod scene;
pub mod world;
