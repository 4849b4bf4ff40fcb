//! The layering rule and the documents that describe the layout, checked against the tree.
//!
//! docs/design.md §1 draws the system as layers, and §1.2 there states the rule that keeps them
//! apart: `A ──► B` lets A import B, nothing imports upwards, so no import cycle may join the
//! top-level modules of a crate or the sibling files of one module; two modules in a cycle can
//! be neither understood, tested nor replaced one without the other. References are read as
//! `../shared/tools/module_cycles.py` reads them, and as rustc does where its regular
//! expressions miss them (grouped `use` trees, inline `mod` blocks, `\`-continued strings).

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

/// The workspace root.
const ROOT: &str = env!("CARGO_MANIFEST_DIR");
/// The source folders of the crates whose modules must not import each other in a cycle.
const CRATE_SOURCES: [&str; 4] = ["src", "media/src", "meshio/src", "expr/src"];
/// The folders whose `.rs` files may cite the design notes (README.md and docs/*.md also may).
const CITING: [&str; 7] = ["src", "media", "meshio", "expr", "ffi", "tests", "benches"];
/// A module inside one crate: `["scene", "file"]` is `crate::scene::file`, `[]` the root.
type Module = Vec<String>;
/// Edges between modules (`scene`, or `scene/file`): from, to, and the file lines making each.
type Graph = BTreeMap<String, BTreeMap<String, BTreeSet<(String, usize)>>>;

/// Top-level modules must not import each other in a cycle: a cycle ties two layers together.
#[test]
fn no_import_cycles_between_top_level_modules() {
    fail_on("import cycles between top-level modules", &cycles(false));
}

/// Files of one folder must not import each other in a cycle either: `scene/file` and
/// `scene/overrides` needing each other is the same knot one level down.
#[test]
fn no_import_cycles_between_sibling_files() {
    fail_on("import cycles between sibling modules", &cycles(true));
}

/// Every `design.md §N` in code and docs names a section docs/design.md has, so a reader sent
/// there finds it, and renumbering the notes cannot leave stale pointers behind.
#[test]
fn design_citations_resolve() {
    let root = Path::new(ROOT);
    let mut sources = vec![root.join("README.md")];
    for dir in CITING {
        sources.extend(rs_files(&root.join(dir)));
    }
    let docs = entries(&root.join("docs")).into_iter();
    sources.extend(docs.filter(|p| p.is_file() && file_name(p).ends_with(".md")));
    let design = fs::read_to_string(root.join("docs/design.md"));
    let mut problems = Vec::new();
    if design.is_err() {
        problems.push("docs/design.md is missing".to_string());
    }
    let design = design.unwrap_or_default();
    for path in &sources {
        for (line, number) in citations(&read(path)) {
            if !has_section(&design, &number) {
                problems.push(format!("{}:{line}: §{number}", shown(path)));
            }
        }
    }
    fail_on("citations of no section of docs/design.md", &problems);
}

/// README.md's `## Layout` table is where a newcomer learns the tree: every path it names must
/// exist, and every top-level module of `src/` must be in it.
#[test]
fn readme_layout_table_matches_the_tree() {
    let root = Path::new(ROOT);
    let table = layout_table(&read(&root.join("README.md")));
    let mut problems = Vec::new();
    if table.is_empty() {
        problems.push("README.md: no `## Layout` table of backticked paths".to_string());
    }
    for (line, path) in &table {
        let full = root.join(path);
        if !full.exists() || (path.ends_with('/') && !full.is_dir()) {
            problems.push(format!("README.md:{line}: `{path}` is not in the tree"));
        }
    }
    for path in entries(&root.join("src")) {
        let (name, dir) = (file_name(&path), path.is_dir());
        let rs = name.ends_with(".rs") && name != "lib.rs" && name != "main.rs";
        let (module, inside) = (format!("src/{name}"), format!("src/{name}/"));
        let named = |p: &String| *p == module || p.starts_with(&inside);
        if ((dir && !name.starts_with('.')) || (!dir && rs)) && !table.iter().any(|t| named(&t.1)) {
            let module = if dir { inside } else { module };
            problems.push(format!("README.md: `{module}` is not in ## Layout"));
        }
    }
    fail_on("README layout table", &problems);
}

/// Fails naming `what` and each problem on a line of its own, if there are any.
#[track_caller]
fn fail_on(what: &str, problems: &[String]) {
    assert!(problems.is_empty(), "{what}:\n{}", problems.join("\n"));
}

/// The cycles of every crate in [`CRATE_SOURCES`]: a line per cycle, then a line per edge
/// inside it with the lines that make it (`src/scene/file.rs:15`).
fn cycles(deep: bool) -> Vec<String> {
    let mut report = Vec::new();
    for src in CRATE_SOURCES {
        let graph = module_graph(&Path::new(ROOT).join(src), deep);
        for members in strongly_connected(&graph) {
            report.push(format!("{src}: cycle: {}", members.join(" <-> ")));
            for from in &members {
                for (to, sites) in graph[from].iter().filter(|(to, _)| members.contains(to)) {
                    let sites: Vec<String> =
                        sites.iter().map(|(f, l)| format!("{f}:{l}")).collect();
                    report.push(format!("    {from} -> {to}: {}", sites.join(", ")));
                }
            }
        }
    }
    report
}

/// The edges between the modules of the crate at `src`: between top-level modules, or with
/// `deep`, between the two modules at the first level where a file's module and the one it
/// names differ (`scene/file -> scene/overrides`), a module naming its parent or child excepted.
fn module_graph(src: &Path, deep: bool) -> Graph {
    let mut modules = Vec::new();
    for path in rs_files(src) {
        let rel = path.with_extension("");
        let rel = rel.strip_prefix(src).expect("under src");
        let mut module: Module = rel.iter().map(|s| s.to_string_lossy().into()).collect();
        if ["mod.rs", "lib.rs", "main.rs"].contains(&file_name(&path).as_str()) {
            module.pop();
        }
        modules.push((path, module));
    }
    // Folders are modules too; a path resolves to its longest known prefix.
    let mut known = BTreeSet::new();
    for (_, module) in &modules {
        known.extend((0..=module.len()).map(|k| module[..k].to_vec()));
    }
    let mut graph = Graph::new();
    for (path, from) in &modules {
        for (line, mut to) in references(from, &read(path)) {
            while !known.contains(&to) {
                to.pop();
            }
            let common = from.iter().zip(&to).take_while(|(a, b)| a == b).count();
            if common >= from.len().min(to.len()) || (!deep && common > 0) {
                continue; // the same module, its parent or its child, or one top-level module
            }
            let (from, to) = (from[..=common].join("/"), to[..=common].join("/"));
            let sites = graph.entry(from).or_default().entry(to).or_default();
            sites.insert((shown(path), line));
        }
    }
    graph
}

/// The modules a file's code names, with their lines: every `crate::`, `super::` and `self::`
/// path and its prefixes, each path of a `use` tree, made absolute from where it appears
/// (inside `mod tests { … }`, `super::` is the file's own module).
fn references(file_module: &[String], code: &str) -> Vec<(usize, Module)> {
    let tokens = tokens(code);
    let tok = |k: usize| tokens.get(k).map_or("", |t| t.1);
    let ident = |t: &str| t.starts_with(|c: char| c.is_alphanumeric() || c == '_');
    let (mut found, mut inline, mut depth, mut k) = (Vec::new(), Vec::new(), 0, 0);
    while k < tokens.len() {
        let head = tok(k);
        if head == "mod" && tok(k + 2) == "{" {
            inline.push((tok(k + 1), depth));
        } else if head == "{" || head == "}" {
            depth += if head == "{" { 1 } else { -1 };
            inline.retain(|&(_, d)| d < depth);
        }
        let starts = ["crate", "super", "self"].contains(&head) && tok(k + 1) == "::";
        if !starts || tok(k.wrapping_sub(1)) == "::" {
            k += 1;
            continue;
        }
        let mut path = file_module.to_vec(); // `self`; `super` and `crate` change it below
        path.extend(inline.iter().map(|(name, _)| name.to_string()));
        let mut groups = Vec::new(); // where each open `{` began: a `,` goes back there
        loop {
            let t = tok(k);
            match t {
                "crate" => path.clear(),
                "super" => drop(path.pop()),
                "self" | "::" | "*" => {}
                "as" => k += 1,
                "{" => groups.push(path.len()),
                "}" if !groups.is_empty() => drop(groups.pop()),
                "," if !groups.is_empty() => path.truncate(groups[groups.len() - 1]),
                _ if ident(t) => path.push(t.to_string()),
                _ => break,
            }
            if ident(t) {
                found.push((tokens[k].0, path.clone()));
            }
            k += 1;
            if groups.is_empty() && t != "::" && tok(k) != "::" {
                break;
            }
        }
    }
    found
}

/// Rust source as tokens with their lines: identifiers, `::`, and single punctuation;
/// comments, string, raw string and character literals skipped.
fn tokens(code: &str) -> Vec<(usize, &str)> {
    let b = code.as_bytes();
    let ident = |c: &u8| c.is_ascii_alphanumeric() || *c == b'_' || *c >= 0x80;
    let (mut out, mut line, mut i) = (Vec::new(), 1, 0);
    while i < b.len() {
        let skip = literal_end(code, i);
        let word = b[i..].iter().position(|c| !ident(c)).unwrap_or(b.len() - i);
        let len = match skip {
            Some(end) => end.min(b.len()) - i,
            None if word > 0 => word,
            None => 1 + usize::from(code[i..].starts_with("::")),
        };
        let text = &code[i..i + len];
        if skip.is_none() && !text.trim().is_empty() {
            out.push((line, text));
        }
        line += text.matches('\n').count();
        i += len;
    }
    out
}

/// Where the comment, string or character literal starting at `i` ends, if one starts there
/// (`'a` without a closing quote is a lifetime).
fn literal_end(code: &str, i: usize) -> Option<usize> {
    let rest = &code[i..];
    let end = |body: &str, close: &str| {
        let found = body.find(close);
        found.map_or(code.len(), |n| code.len() - body.len() + n + close.len())
    };
    if let Some(body) = rest.strip_prefix("//") {
        return Some(end(body, "\n"));
    } else if let Some(body) = rest.strip_prefix("/*") {
        return Some(end(body, "*/"));
    } else if let Some(body) = rest.strip_prefix('"') {
        let escaped = |n: usize| (n - body[..n].trim_end_matches('\\').len()) % 2 == 1;
        let close = body.match_indices('"').find(|&(n, _)| !escaped(n));
        return Some(close.map_or(code.len(), |(n, _)| i + n + 2));
    }
    let prefixed = rest.strip_prefix(['b', 'c']).unwrap_or(rest);
    if let Some(raw) = prefixed.strip_prefix('r') {
        let body = raw.trim_start_matches('#');
        let close = format!("\"{}", &raw[..raw.len() - body.len()]);
        return Some(end(body.strip_prefix('"')?, &close));
    }
    let body = rest.strip_prefix('\'')?;
    let len = match body.strip_prefix('\\') {
        Some(escaped) => 2 + escaped.get(1..)?.find('\'')?,
        None => body.chars().next()?.len_utf8(),
    };
    body[len..].starts_with('\'').then_some(i + len + 2)
}

/// The strongly connected components of more than one member (Kosaraju), sorted.
fn strongly_connected(graph: &Graph) -> Vec<Vec<String>> {
    let (mut forth, mut back) = (Edges::new(), Edges::new());
    for (from, to) in graph {
        for to in to.keys() {
            forth.entry(from).or_default().push(to);
            back.entry(to).or_default().push(from);
        }
    }
    let (mut order, mut seen) = (Vec::new(), BTreeSet::new());
    for v in graph.keys() {
        visit(v, &forth, &mut seen, &mut order);
    }
    let (mut cycles, mut seen) = (Vec::new(), BTreeSet::new());
    for v in order.into_iter().rev() {
        let mut members = Vec::new();
        visit(v, &back, &mut seen, &mut members);
        members.sort_unstable();
        if members.len() > 1 {
            cycles.push(members.into_iter().map(str::to_string).collect());
        }
    }
    cycles.sort_unstable();
    cycles
}

/// A graph's edges by name, for [`strongly_connected`].
type Edges<'a> = BTreeMap<&'a str, Vec<&'a str>>;

/// Depth first from `v` through the nodes not yet `seen`, appending each as it is finished.
fn visit<'a>(v: &'a str, edges: &Edges<'a>, seen: &mut BTreeSet<&'a str>, out: &mut Vec<&'a str>) {
    if seen.insert(v) {
        for w in edges.get(v).into_iter().flatten() {
            visit(w, edges, seen, out);
        }
        out.push(v);
    }
}

/// Whether the design notes have section `number`: a heading `## N.`, or `### N.M`.
fn has_section(design: &str, number: &str) -> bool {
    let level = "#".repeat(2 + number.matches('.').count());
    let dot = if number.contains('.') { "" } else { "." };
    let heading = format!("{level} {number}{dot}");
    let digit = |r: &str| r.starts_with(|c: char| c.is_ascii_digit());
    let heads = |l: &str| l.strip_prefix(heading.as_str()).is_some_and(|r| !digit(r));
    design.lines().any(heads)
}

/// The citations `design.md §N` and `§N.M` in a text (the name in any case, the `§` perhaps
/// on the next line of a comment), with their lines.
fn citations(text: &str) -> Vec<(usize, String)> {
    let lower = text.to_ascii_lowercase();
    let mut found = Vec::new();
    for (at, name) in lower.match_indices("design.md") {
        let mut newline = false;
        let rest = text[at + name.len()..].trim_start_matches(|c: char| {
            newline |= c == '\n';
            c.is_whitespace() || (newline && matches!(c, '/' | '!' | '*'))
        });
        let rest = rest.strip_prefix('§').unwrap_or_default();
        let end = rest.find(|c: char| !c.is_ascii_digit() && c != '.');
        let number = rest[..end.unwrap_or(rest.len())].trim_end_matches('.');
        let word = lower[..at].ends_with(|c: char| c.is_alphanumeric() || c == '_');
        if !word && !number.is_empty() && !number.starts_with('.') {
            found.push((lower[..at].matches('\n').count() + 1, number.to_string()));
        }
    }
    found
}

/// The paths in the first column of the `## Layout` table of a README, with their lines:
/// each in backticks (several to a cell, `` `a`, `b` ``), and `{a,b}` alternatives expanded.
fn layout_table(readme: &str) -> Vec<(usize, String)> {
    let mut lines = readme.lines().enumerate();
    lines.find(|(_, l)| l.trim_end() == "## Layout");
    let mut paths = Vec::new();
    for (n, line) in lines.take_while(|(_, l)| !l.starts_with("## ") && !l.starts_with("# ")) {
        let row = line.trim().strip_prefix('|').unwrap_or_default();
        let cell = row.split('|').next().unwrap_or_default();
        for quoted in cell.split('`').skip(1).step_by(2) {
            let (head, rest) = quoted.split_once('{').unwrap_or((quoted, "}"));
            let (alternatives, tail) = rest.split_once('}').unwrap_or((rest, ""));
            for alternative in alternatives.split(',') {
                paths.push((n + 1, format!("{head}{}{tail}", alternative.trim())));
            }
        }
    }
    paths
}

/// The `.rs` files in `dir` and below, hidden folders and `target/` skipped.
fn rs_files(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    for path in entries(dir) {
        let name = file_name(&path);
        if path.is_dir() && !name.starts_with('.') && name != "target" {
            found.extend(rs_files(&path));
        } else if path.is_file() && name.ends_with(".rs") {
            found.push(path);
        }
    }
    found
}

/// The entries of a folder, sorted.
fn entries(dir: &Path) -> Vec<PathBuf> {
    let read = fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let mut paths: Vec<PathBuf> = read.map(|e| e.expect("a folder entry").path()).collect();
    paths.sort();
    paths
}

/// A file's text.
fn read(path: &Path) -> String {
    fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The last component of a path.
fn file_name(path: &Path) -> String {
    let name = path.file_name().unwrap_or_default();
    name.to_string_lossy().into()
}

/// A path as the messages show it: relative to the workspace root.
fn shown(path: &Path) -> String {
    format!("{}", path.strip_prefix(ROOT).unwrap_or(path).display())
}
