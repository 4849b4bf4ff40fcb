//! Finds the installed Embree 4, generates bindings from *its* headers, and links it.
//!
//! Search order (the same as `scripts/setup.sh`):
//! 1. `EMBREE_DIR`: any prefix with `include/embree4` and `lib/libembree4.so*`;
//! 2. the system's Embree 4 (`/usr/include/embree4` and `libembree4.so` in a system lib dir);
//! 3. `.deps/embree4` in the workspace, made by `scripts/setup.sh` on Debian 12.
//!
//! Bindings must come from the headers that belong to the linked library: with instance arrays
//! on, `RTCHit` is 48 bytes, not 32 (docs/design.md §2). bindgen's layout assertions stay in.
//!
//! Publishes `DEP_EMBREE4_LIB_DIR` and `DEP_EMBREE4_INCLUDE` for the main crate's rpath.

use std::env;
use std::path::{Path, PathBuf};

struct Embree {
    include: PathBuf,
    lib: PathBuf,
}

fn has_library(dir: &Path) -> bool {
    dir.join("libembree4.so").exists()
}

fn from_prefix(prefix: &Path) -> Option<Embree> {
    let include = prefix.join("include");
    if !include.join("embree4/rtcore.h").exists() {
        return None;
    }
    [
        "lib",
        "lib64",
        "lib/x86_64-linux-gnu",
        "lib/aarch64-linux-gnu",
    ]
    .iter()
    .map(|l| prefix.join(l))
    .find(|l| has_library(l))
    .map(|lib| Embree { include, lib })
}

fn find() -> Result<Embree, String> {
    println!("cargo::rerun-if-env-changed=EMBREE_DIR");
    // An empty EMBREE_DIR counts as unset, as in scripts/setup.sh.
    if let Some(dir) = env::var_os("EMBREE_DIR").filter(|d| !d.is_empty()) {
        let dir = PathBuf::from(dir);
        return from_prefix(&dir).ok_or_else(|| {
            format!(
                "EMBREE_DIR={} has no include/embree4/rtcore.h with lib/libembree4.so beside it",
                dir.display()
            )
        });
    }
    for prefix in ["/usr", "/usr/local"] {
        if let Some(e) = from_prefix(Path::new(prefix)) {
            return Ok(e);
        }
    }
    let manifest = PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("cargo sets this"));
    let deps = manifest.join("../.deps/embree4");
    println!("cargo::rerun-if-changed={}", deps.display());
    from_prefix(&deps).ok_or_else(|| "cannot find Embree 4 (libembree4 and include/embree4)".into())
}

fn main() {
    let embree = match find() {
        Ok(e) => e,
        Err(why) => {
            eprintln!(
                "error: {why}\n\nRun scripts/setup.sh, or set EMBREE_DIR to an Embree 4 install prefix."
            );
            std::process::exit(1);
        }
    };
    let header = embree.include.join("embree4/rtcore.h");
    println!("cargo::rerun-if-changed={}", header.display());

    let bindings = bindgen::Builder::default()
        // RTC_INVALID_GEOMETRY_ID is a cast macro that bindgen cannot evaluate; a typed
        // constant with the macro as its initializer comes through with its value.
        .header_contents(
            "metarender_embree.h",
            "#include <embree4/rtcore.h>\n\
             const unsigned int RTC_INVALID_ID = RTC_INVALID_GEOMETRY_ID;\n",
        )
        .clang_arg(format!("-I{}", embree.include.display()))
        .allowlist_function("rtc.*")
        .allowlist_type("RTC.*")
        .allowlist_var("RTC.*")
        .default_enum_style(bindgen::EnumVariation::NewType {
            is_bitfield: false,
            is_global: false,
        })
        .bitfield_enum(".*Flags")
        .derive_default(true)
        .rust_edition(bindgen::RustEdition::Edition2024)
        .generate()
        .unwrap_or_else(|e| {
            eprintln!(
                "error: bindgen failed on {}: {e}\n\nInstall libclang-dev (scripts/setup.sh does).",
                header.display()
            );
            std::process::exit(1);
        });
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets this")).join("bindings.rs");
    bindings
        .write_to_file(&out)
        .unwrap_or_else(|e| panic!("cannot write {}: {e}", out.display()));

    println!("cargo::rustc-link-search=native={}", embree.lib.display());
    println!("cargo::rustc-link-lib=dylib=embree4");
    // This crate's own tests need the rpath too; dependents set theirs from the metadata.
    println!("cargo::rustc-link-arg=-Wl,-rpath,{}", embree.lib.display());
    println!("cargo::metadata=lib_dir={}", embree.lib.display());
    println!("cargo::metadata=include={}", embree.include.display());
}
