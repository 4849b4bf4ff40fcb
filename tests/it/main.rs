//! The integration tests: one binary, one module per area.

mod common;
mod embree;
mod cli;
mod render;
