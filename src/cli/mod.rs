//! One function per subcommand; `main.rs` turns the command line into their configs.

mod batch;
mod bench;
mod merge;
mod render;
mod stats;
mod trace;
mod validate;

pub use batch::{BatchConfig, JobsFailed, batch};
pub use bench::{BenchConfig, bench};
pub use merge::{MergeConfig, merge};
pub use render::{Checkpointed, EXIT_CHECKPOINTED, RenderConfig, render};
pub use trace::{TraceConfig, trace};
pub use validate::{Invalid, ValidateConfig, validate};
