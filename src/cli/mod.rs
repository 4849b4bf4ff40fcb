//! One function per subcommand; `main.rs` turns the command line into their configs.

mod bench;
mod render;
mod trace;
mod validate;

pub use bench::{BenchConfig, bench};
pub use render::{RenderConfig, render};
pub use trace::{TraceConfig, trace};
pub use validate::{Invalid, ValidateConfig, validate};
