//! One function per subcommand; `main.rs` turns the command line into their configs.

mod batch;
mod bench;
mod completions;
mod convert;
mod man;
mod merge;
mod render;
mod stats;
mod trace;
mod validate;
mod version;

pub use batch::{BatchConfig, JobsFailed, batch};
pub use bench::{BenchConfig, bench};
pub use completions::completions;
pub use convert::{ConvertConfig, convert};
pub use man::man;
pub use merge::{MergeConfig, merge};
pub use render::{Checkpointed, EXIT_CHECKPOINTED, RenderConfig, render};
pub use trace::{TraceConfig, trace};
pub use validate::{Invalid, ValidateConfig, validate};
pub use version::long_version;
