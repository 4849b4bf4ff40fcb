//! The long version (`metarender --version`): the program's version and those of the two
//! ray-tracing libraries with the instruction set the first runs on, since throughput and bug
//! reports depend on all three ([`crate::accel::backend::library_versions`]).

/// The text after `metarender ` in `--version`: the program's version, then one line per
/// ray-tracing library.
pub fn long_version() -> String {
    format!(
        "{}\n{}",
        env!("CARGO_PKG_VERSION"),
        crate::accel::backend::library_versions()
    )
}
