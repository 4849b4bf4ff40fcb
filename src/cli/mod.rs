//! One function per subcommand; `main.rs` turns the command line into their configs.

mod render;

pub use render::{RenderConfig, render};
