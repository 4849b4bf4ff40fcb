//! metarender: a renderer for optical metamaterials inside large ordinary scenes.
//!
//! Loading a scene file gives a back-end-neutral description ([`scene`]); a back-end builds its
//! acceleration structure from it ([`accel`]: Embree 4 by default), and the two together make a
//! [`world::World`] that the integrators render ([`integrator`]). Every ray, of `render` and of
//! `trace` alike, goes through one [`transport`]: straight segments against the surfaces, and
//! the metamaterial volumes (the back-end's custom primitives) crossed by the algorithms of the
//! paper (crate `metarender-media`). The layering is drawn in docs/design.md §1.

#![deny(unsafe_code)]
#![warn(clippy::undocumented_unsafe_blocks)]

pub mod accel;
pub mod batch;
pub mod budget;
pub mod cli;
pub mod geometry;
pub mod integrator;
pub mod render;
pub mod scene;
pub mod transport;
pub mod util;
pub mod world;
