//! The integration tests: one binary, one module per area.

mod backends;
mod cli;
mod common;
mod embree;
mod media_render;
mod render;
mod scene_errors;
mod trace;
mod volume;
