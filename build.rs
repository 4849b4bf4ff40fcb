//! Turns the Embree library directory that `embree4-sys` reports into an rpath for this crate's
//! binaries, tests, examples and benchmarks (link arguments do not propagate from a dependency's
//! build script). With the feature `denoise`, Open Image Denoise's `OIDN_DIR/lib` likewise.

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
}
