//! Real third-party files: every `.obj` of Debian's `assimp-testmodels` (the Open Asset Import
//! Library's test models), which `scripts/test-assets.sh` (run by `scripts/setup.sh`) unpacks
//! into `.deps/assimp-testmodels` of the checkout.
//!
//! Each OBJ is read with `load_obj`, and each of its `mtllib`s with `load_mtl` (relative to the
//! OBJ's folder; a missing MTL file is allowed). Every result must be either a success or an
//! error whose text starts with the file's path and says where (`:LINE:`) or, for the file as a
//! whole, why; no reader may panic. The table of results is printed.
//!
//! When the assets are absent the test is skipped with a note, unless the environment variable
//! `METARENDER_REQUIRE_ASSETS` is set: then their absence is a failure.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use metarender_meshio::{MeshError, MtlLibrary, load_mtl, load_obj};

/// The files loaded successfully when this test was written (assimp-testmodels 5.2.5).
const MIN_OK: usize = 18;

fn assets() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../.deps/assimp-testmodels");
    if dir.is_dir() {
        return Some(dir);
    }
    assert!(
        std::env::var_os("METARENDER_REQUIRE_ASSETS").is_none(),
        "METARENDER_REQUIRE_ASSETS is set but {} is absent: run scripts/test-assets.sh",
        dir.display()
    );
    println!(
        "note: {} is absent (run scripts/test-assets.sh); skipping",
        dir.display()
    );
    None
}

fn objs(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            objs(&path, out);
        } else if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("obj"))
        {
            out.push(path);
        }
    }
}

/// The error must name `path` first and then a line or a file-level reason.
fn check_located(path: &Path, e: &MeshError) -> String {
    let text = e.to_string();
    let prefix = format!("{}:", path.display());
    assert!(text.starts_with(&prefix), "{text}");
    let after = &text[prefix.len()..];
    match e {
        MeshError::Line { line, .. } => {
            assert!(after.starts_with(&format!("{line}: ")), "{text}");
        }
        _ => assert!(after.trim().len() > 3, "a reason: {text}"),
    }
    text
}

/// The outcome of one OBJ: its MTL libraries (those that exist), or the first error.
fn load(path: &Path) -> Result<Vec<MtlLibrary>, String> {
    let mesh = load_obj(path).map_err(|e| check_located(path, &e))?;
    let dir = path.parent().unwrap();
    let mut libs = Vec::new();
    for lib in &mesh.mtllibs {
        let mtl = dir.join(lib);
        match load_mtl(&mtl) {
            Ok(l) => libs.push(l),
            Err(MeshError::Io { source, .. }) if source.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(check_located(&mtl, &e)),
        }
    }
    Ok(libs)
}

#[test]
fn assimp_models_load_or_fail_with_a_location() {
    let Some(dir) = assets() else {
        return;
    };
    let mut files = Vec::new();
    objs(&dir, &mut files);
    files.sort();
    assert!(!files.is_empty(), "no .obj under {}", dir.display());
    let mut ok = 0;
    let mut outcomes = Vec::new();
    for path in &files {
        let result = catch_unwind(AssertUnwindSafe(|| load(path)))
            .unwrap_or_else(|_| panic!("{}: a reader panicked", path.display()));
        let name = path.strip_prefix(&dir).unwrap().display().to_string();
        match &result {
            Ok(libs) => {
                ok += 1;
                let warnings: usize = libs.iter().map(|l| l.warnings.len()).sum();
                println!("{name:60} ok ({} MTL, {warnings} warnings)", libs.len());
            }
            Err(e) => println!("{name:60} “{e}”"),
        }
        outcomes.push((name, result));
    }
    println!("{ok} of {} loaded", files.len());
    assert!(ok >= MIN_OK, "{ok} of {} loaded", files.len());

    let find = |file: &str| {
        outcomes
            .iter()
            .find(|(name, _)| name.ends_with(&format!("/{file}")))
            .unwrap_or_else(|| panic!("{file} is among the models"))
            .1
            .as_ref()
            .unwrap_or_else(|e| panic!("{file}: {e}"))
    };
    let spider = find("spider.obj");
    assert_eq!(spider.len(), 1);
    let materials = &spider[0].materials;
    assert_eq!(materials.len(), 5);
    for m in materials {
        let t = m.diffuse_texture.as_ref().expect("map_Kd");
        assert!(
            t.path.starts_with(".\\") && t.path.ends_with(".jpg"),
            "{t:?}"
        );
    }
    // `Ni 0` is read with a warning.
    let regr = find("regr_3429812.obj");
    if let Some(lib) = regr.first() {
        assert_eq!(lib.materials[0].index_of_refraction, None);
        assert_eq!(lib.warnings.len(), 1);
    }
    // A bare `usemtl`.
    let empty_mat = files.iter().find(|p| p.ends_with("empty_mat.obj")).unwrap();
    let mesh = load_obj(empty_mat).unwrap();
    assert!(
        (0..mesh.triangle_count()).all(|t| mesh.material_of(t).is_none()),
        "no material after a bare usemtl"
    );
}
