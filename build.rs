//! Turns the Embree library directory that `embree4-sys` reports into an rpath for this crate's
//! binaries, tests, examples and benchmarks (link arguments do not propagate from a dependency's
//! build script).

fn main() {
    println!("cargo::rerun-if-env-changed=DEP_EMBREE4_LIB_DIR");
    if let Ok(dir) = std::env::var("DEP_EMBREE4_LIB_DIR") {
        println!("cargo::rustc-link-arg=-Wl,-rpath,{dir}");
    }
}
