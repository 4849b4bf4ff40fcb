//! The integration tests: one binary, one module per area.

mod backends;
mod backends_cutout;
mod batch;
mod cli;
mod common;
mod embree;
mod fuzz;
mod fuzz_numbers;
mod layout;
mod lights;
mod media_failures;
mod media_render;
mod reliability;
mod render;
mod resume;
mod scale;
mod scene_errors;
mod sppm;
mod tev;
mod textures;
mod trace;
mod transport;
mod volume;
