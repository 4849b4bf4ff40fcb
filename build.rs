//! Two things for the root crate's build:
//! - turns the Embree library directory that `embree4-sys` reports into an rpath for this
//!   crate's binaries, tests, examples and benchmarks (link arguments do not propagate from a
//!   dependency's build script), and with the feature `denoise` Open Image Denoise's
//!   `OIDN_DIR/lib` likewise;
//! - records the obvhs version that Cargo.lock resolved as `METARENDER_OBVHS_VERSION`, for
//!   `metarender --version` (Cargo gives a crate its own version, not its dependencies').

fn main() {
    println!("cargo::rerun-if-env-changed=DEP_EMBREE4_LIB_DIR");
    if let Ok(dir) = std::env::var("DEP_EMBREE4_LIB_DIR") {
        println!("cargo::rustc-link-arg=-Wl,-rpath,{dir}");
    }
    println!("cargo::rerun-if-env-changed=OIDN_DIR");
    if let (Some(_), Ok(dir)) = (
        std::env::var_os("CARGO_FEATURE_DENOISE"),
        std::env::var("OIDN_DIR"),
    ) {
        println!("cargo::rustc-link-arg=-Wl,-rpath,{dir}/lib");
    }
    let version = locked_version("obvhs");
    println!("cargo::rustc-env=METARENDER_OBVHS_VERSION={version}");
}

/// The version of the package `name` in the workspace's Cargo.lock (this crate is the
/// workspace root, so the lock file is beside the build script).
fn locked_version(name: &str) -> String {
    println!("cargo::rerun-if-changed=Cargo.lock");
    let text = std::fs::read_to_string("Cargo.lock").expect("Cargo.lock: cannot read it");
    let lock: toml::Table = text.parse().expect("Cargo.lock: not TOML");
    let versions: Vec<&str> = lock
        .get("package")
        .and_then(|p| p.as_array())
        .into_iter()
        .flatten()
        .filter(|p| p.get("name").and_then(|n| n.as_str()) == Some(name))
        .filter_map(|p| p.get("version")?.as_str())
        .collect();
    match versions.as_slice() {
        [one] => (*one).to_owned(),
        other => panic!("Cargo.lock: expected one {name} package, found {other:?}"),
    }
}
