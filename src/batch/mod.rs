//! Batch rendering: many jobs from one manifest, one load, resumable, sharded.
//!
//! - [`manifest`]: the file format (`docs/batch.md`);
//! - [`expand`]: jobs × sweep combinations × frames, with their overrides and outputs;
//! - [`keyframe`]: keyed values, interpolated linearly or by Catmull–Rom;
//! - [`shard`]: which jobs one process renders (`--shard I/N`, Slurm arrays);
//! - [`reuse`]: keeping meshes and the built back-end across jobs;
//! - [`scenes`]: the scene files read and parsed once, each job's overrides checked against them;
//! - [`resume`]: finished outputs, recognised by their settings hash;
//! - [`log`], [`progress`]: the JSON-lines log and the progress bars or NDJSON events.
//!
//! `crate::cli::batch` runs them.

pub mod expand;
pub mod keyframe;
pub mod log;
pub mod manifest;
pub mod progress;
pub mod resume;
pub mod reuse;
pub mod scenes;
pub mod shard;
