//! What the command line says about itself: shell completions, man pages and `--version`,
//! each checked against a list or a source independent of the code that makes it.

use std::path::Path;
use std::process::Command;

use crate::common::{Dir, assert_error, metarender, repo};

/// The subcommands, by hand (not from the clap definition, which the output comes from).
const SUBCOMMANDS: [&str; 9] = [
    "render",
    "merge",
    "convert",
    "validate",
    "trace",
    "batch",
    "bench",
    "completions",
    "man",
];

/// `render`'s flags, by hand.
const RENDER_FLAGS: [&str; 17] = [
    "--output",
    "-o",
    "--spp",
    "--threads",
    "--integrator",
    "--max-depth",
    "--accel",
    "--set",
    "--stats",
    "--checkpoint",
    "--resume",
    "--time-limit",
    "--passes",
    "--pass-spp",
    "--display",
    "--denoise",
    "--help",
];

fn stdout(dir: &Path, args: &[&str]) -> String {
    let out = metarender(dir, args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8")
}

#[test]
fn bash_completions_offer_every_subcommand_and_render_flag() {
    let dir = Dir::new();
    let script = stdout(&dir.path(""), &["completions", "bash"]);
    // A bash script: it registers its function for the command.
    assert!(
        script.contains("complete -F _metarender"),
        "not a bash completion script:\n{script}"
    );
    let words: Vec<&str> = script
        .split(|c: char| c.is_whitespace() || c == '"' || c == '\'')
        .collect();
    for sub in SUBCOMMANDS {
        assert!(words.contains(&sub), "subcommand {sub} not offered");
    }
    // The function that completes `metarender render`, up to the next subcommand's.
    let render = &script[script
        .find("metarender__subcmd__render)")
        .expect("render's case")..];
    let render = &render[..render[1..]
        .find("metarender__subcmd__")
        .map_or(render.len(), |i| i + 1)];
    let render_words: Vec<&str> = render
        .split(|c: char| c.is_whitespace() || c == '"')
        .collect();
    for flag in RENDER_FLAGS {
        assert!(
            render_words.contains(&flag),
            "render flag {flag} not offered:\n{render}"
        );
    }
    // And bash reads it.
    let path = dir.write("metarender.bash", &script);
    let check = Command::new("bash").arg("-n").arg(&path).output();
    if let Ok(check) = check {
        assert!(
            check.status.success(),
            "{}",
            String::from_utf8_lossy(&check.stderr)
        );
    }
}

#[test]
fn every_shell_gets_its_own_script_and_others_are_refused() {
    let dir = Dir::new();
    let mut scripts = Vec::new();
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let script = stdout(&dir.path(""), &["completions", shell]);
        assert!(script.contains("max-depth"), "{shell}: no render flag");
        assert!(
            !scripts.contains(&script),
            "{shell}: same script as another shell"
        );
        scripts.push(script);
    }
    let out = metarender(&dir.path(""), &["completions", "tcsh"]);
    assert_error(&out, &["tcsh"]);
}

#[test]
fn man_writes_one_page_per_subcommand_that_groff_reads() {
    let dir = Dir::new();
    std::fs::create_dir(dir.path("man")).unwrap();
    let listed = stdout(&dir.path(""), &["man", "-o", "man"]);
    let mut want: Vec<String> = std::iter::once("metarender.1".to_owned())
        .chain(SUBCOMMANDS.iter().map(|s| format!("metarender-{s}.1")))
        .collect();
    want.sort();
    let mut files: Vec<String> = std::fs::read_dir(dir.path("man"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    // Exactly the pages: no temporary file left, no page for `help`.
    assert_eq!(files, want);
    let mut listed: Vec<&str> = listed.lines().collect();
    listed.sort();
    let want_listed: Vec<String> = want.iter().map(|f| format!("man/{f}")).collect();
    assert_eq!(listed, want_listed);

    for file in &want {
        let page = std::fs::read_to_string(dir.path("man").join(file)).unwrap();
        let title = file.trim_end_matches(".1").to_uppercase();
        // clap_mangen's two string definitions come first, then the title.
        let th = page.lines().find(|l| l.starts_with(".TH "));
        assert!(
            th.is_some_and(|l| l.starts_with(&format!(".TH {title} 1 "))),
            "{file}: title line {th:?}"
        );
    }
    let render = std::fs::read_to_string(dir.path("man/metarender-render.1")).unwrap();
    assert!(render.contains(r"\-\-max\-depth"), "{render}");

    // groff formats every page without a warning, and the text has the flags.
    let groff = |page: &Path| {
        Command::new("groff")
            .args(["-man", "-Tascii", "-ww", "-P-cbou"])
            .arg(page)
            .output()
    };
    if let Ok(out) = groff(&dir.path("man/metarender-render.1")) {
        assert!(out.status.success());
        assert!(
            out.stderr.is_empty(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8_lossy(&out.stdout);
        for flag in RENDER_FLAGS {
            assert!(
                text.contains(flag),
                "{flag} not in the formatted page:\n{text}"
            );
        }
        for file in &want {
            let out = groff(&dir.path("man").join(file)).unwrap();
            assert!(out.status.success() && out.stderr.is_empty(), "{file}");
        }
    }
}

#[test]
fn man_into_a_missing_directory_is_one_error_and_writes_nothing() {
    let dir = Dir::new();
    let out = metarender(&dir.path(""), &["man", "-o", "nowhere"]);
    assert_error(&out, &["nowhere", "not a directory"]);
    dir.write("file", "");
    let out = metarender(&dir.path(""), &["man", "-o", "file"]);
    assert_error(&out, &["file", "not a directory"]);
    assert_eq!(dir.files(), ["file"]);
}

/// The version Cargo.lock resolved for `name`.
fn locked(name: &str) -> String {
    let lock: toml::Table = std::fs::read_to_string(repo().join("Cargo.lock"))
        .unwrap()
        .parse()
        .unwrap();
    let versions: Vec<&str> = lock["package"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| p["name"].as_str() == Some(name))
        .map(|p| p["version"].as_str().unwrap())
        .collect();
    assert_eq!(versions.len(), 1, "{name} in Cargo.lock: {versions:?}");
    versions[0].to_owned()
}

/// The widest of Embree's targets that `/proc/cpuinfo`'s flags allow (the feature sets of
/// Embree's `common/sys/sysinfo.h`; the kernel reports LZCNT as `abm`).
fn cpuinfo_isa() -> Option<&'static str> {
    let info = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    let flags: Vec<&str> = info
        .lines()
        .find_map(|l| l.strip_prefix("flags"))?
        .trim_start_matches([' ', '\t', ':'])
        .split_whitespace()
        .collect();
    let all = |names: &[&str]| names.iter().all(|n| flags.contains(n));
    let ladder: [(&str, &[&str]); 4] = [
        ("sse4.2", &["sse4_2", "popcnt"]),
        ("avx", &["avx"]),
        ("avx2", &["f16c", "avx2", "fma", "bmi1", "bmi2", "abm"]),
        (
            "avx512",
            &["avx512f", "avx512dq", "avx512cd", "avx512bw", "avx512vl"],
        ),
    ];
    let mut isa = "sse2";
    for (name, needs) in ladder {
        if !all(needs) {
            break;
        }
        isa = name;
    }
    Some(isa)
}

/// The version string compiled into the Embree library this test process has loaded (the
/// binary is linked the same way): the first NUL-terminated `4.X.Y` in the file that
/// `/proc/self/maps` names. Not the headers' `RTC_VERSION_STRING`: `.deps/embree4` pairs
/// Debian's 4.3.3 headers with the wheel's 4.4.0 library, and `--version` must name the library.
fn loaded_embree_version() -> String {
    // Make sure the library is mapped.
    drop(metarender::accel::embree::Device::new().unwrap());
    let maps = std::fs::read_to_string("/proc/self/maps").unwrap();
    let lib = maps
        .lines()
        .filter_map(|l| l.split_whitespace().nth(5))
        .find(|p| p.contains("libembree4.so"))
        .expect("libembree4 mapped");
    let bytes = std::fs::read(lib).unwrap();
    bytes
        .split(|b| *b == 0)
        .filter_map(|s| std::str::from_utf8(s).ok())
        .find(|s| {
            let parts: Vec<&str> = s.split('.').collect();
            parts.len() == 3
                && parts[0] == "4"
                && parts
                    .iter()
                    .all(|p| !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()))
        })
        .expect("a version string in the library")
        .to_owned()
}

#[test]
fn long_version_names_embree_with_its_isa_and_obvhs() {
    let dir = Dir::new();
    let text = stdout(&dir.path(""), &["--version"]);
    let lines: Vec<&str> = text.lines().collect();
    let embree = loaded_embree_version();
    let isa = cpuinfo_isa().expect("/proc/cpuinfo has flags");
    assert_eq!(
        lines,
        [
            format!("metarender {}", locked("metarender")),
            format!("Embree {embree} ({isa})"),
            format!("obvhs {}", locked("obvhs")),
        ]
    );
    // -V stays the one line.
    let short = stdout(&dir.path(""), &["-V"]);
    assert_eq!(short.trim_end(), lines[0]);
}
