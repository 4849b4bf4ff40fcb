//! Every error names the file and the 1-based line and says precisely what is wrong, also deep
//! inside a large file; what is not a regular file is refused before it is read.

use std::io::Write;
use std::path::Path;

use metarender_meshio::{MeshError, load_mtl, load_obj, load_ply, parse_obj};

fn err(text: &str) -> String {
    parse_obj(Path::new("m.obj"), text.as_bytes())
        .unwrap_err()
        .to_string()
}

const TRI: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

#[test]
fn errors_name_the_line_and_the_problem() {
    let cases = [
        (
            format!("{TRI}f 1/1 2/1 3/1\n"),
            "m.obj:4: face refers to texture coordinate 1, but the file has none",
        ),
        (
            format!("{TRI}vt 0 0\nf 1/1 2/2 3/1\n"),
            "m.obj:5: face refers to texture coordinate 2, but the file has only 1 texture coordinate",
        ),
        (
            format!("{TRI}vn 0 0 1\nvn 0 0 1\nf 1//1 2//3 3//1\n"),
            "m.obj:6: face refers to normal 3, but the file has only 2 normals",
        ),
        (
            format!("{TRI}f 1 2 7\n"),
            "m.obj:4: face refers to vertex 7, but the file has only 3 vertices",
        ),
        (
            format!("v 0 0 0\nf -1 -2 -3\n{TRI}"),
            "m.obj:2: face refers to vertex -2, but only 1 vertex precedes this line",
        ),
        (
            format!("{TRI}f 0 1 2\n"),
            "m.obj:4: face refers to vertex 0 (indices start at 1, or count back from -1)",
        ),
        (
            format!("{TRI}f 1 2 x\n"),
            "m.obj:4: malformed face index `x` (expected v, v/vt, v//vn or v/vt/vn)",
        ),
        (
            format!("{TRI}f 1/2/3/4 2 3\n"),
            "m.obj:4: malformed face index `1/2/3/4` (expected v, v/vt, v//vn or v/vt/vn)",
        ),
        (
            format!("{TRI}f 1 2\n"),
            "m.obj:4: face has 2 vertices; a face needs at least 3",
        ),
        (
            "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n".into(),
            "m.obj:2: vertex value `nan` is not a finite number",
        ),
        (
            "v 0 0 0\nv 1 inf 0\n".into(),
            "m.obj:2: vertex value `inf` is not a finite number",
        ),
        (
            "v 0 0 1e39\n".into(),
            "m.obj:1: vertex value `1e39` is not a finite number",
        ),
        (
            format!("{TRI}vn 0 NaN 1\n"),
            "m.obj:4: normal value `NaN` is not a finite number",
        ),
        (
            format!("{TRI}vt 0.5 -inf\n"),
            "m.obj:4: texture coordinate value `-inf` is not a finite number",
        ),
        (
            "v 0 0 0\nv 1 zero 0\n".into(),
            "m.obj:2: malformed number `zero` in a vertex",
        ),
        (
            "v 0 0\n".into(),
            "m.obj:1: `v` takes 3 coordinates, 4 with a weight or 6 with a colour, found 2",
        ),
        ("v 0 0 0 0\n".into(), "m.obj:1: vertex weight w is 0"),
        (
            format!("{TRI}vn 0 1\n"),
            "m.obj:4: `vn` takes 3 values, found 2",
        ),
        (
            format!("{TRI}vt\n"),
            "m.obj:4: `vt` takes 1 to 3 values (u [v [w]]), found 0",
        ),
        (
            format!("{TRI}mtllib\nf 1 2 3\n"),
            "m.obj:4: `mtllib` needs a name",
        ),
        (
            format!("{TRI}\nf 1 2 \\\n 3 \\\n 9\n"),
            "m.obj:5: face refers to vertex 9, but the file has only 3 vertices",
        ),
        (
            "v 0 0 0\r\nv 1 0 0\r\n\r\nf 1 2 3\r\n".into(),
            "m.obj:4: face refers to vertex 3, but the file has only 2 vertices",
        ),
        (TRI.into(), "m.obj: no triangles"),
        // Of two errors, the first in the file.
        (
            format!("{TRI}f 1 2 9\nv 0 0 nan\n"),
            "m.obj:4: face refers to vertex 9, but the file has only 4 vertices",
        ),
    ];
    for (text, want) in &cases {
        assert_eq!(&err(text), want, "{text:?}");
    }
    eprintln!("{} error cases", cases.len());
}

#[test]
fn non_regular_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo.obj");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success());
    let mut paths = vec![
        (Path::new("/dev/zero").to_owned(), "a character device"),
        (dir.path().to_owned(), "a directory"),
    ];
    // The FIFO holds a sentinel line, written through a read-write handle (which opens without
    // a peer on Linux): a loader that opened and read it would take those bytes.
    const SENTINEL: &[u8] = b"v 0 0 0\n";
    let holder = made.then(|| {
        let mut f = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open(&fifo)
            .unwrap();
        f.write_all(SENTINEL).unwrap();
        f
    });
    if made {
        paths.push((fifo, "a FIFO"));
    }
    for (path, kind) in &paths {
        for result in [
            load_obj(path).map(drop),
            load_mtl(path).map(drop),
            load_ply(path).map(drop),
        ] {
            let e = result.unwrap_err();
            assert!(matches!(e, MeshError::NotRegularFile { .. }), "{e}");
            assert_eq!(
                e.to_string(),
                format!("{}: is {kind}, not a regular file", path.display())
            );
        }
    }
    if let Some(mut f) = holder {
        // Refused before reading: the sentinel is still there. A second copy written now makes
        // the one read below return at once, whatever the loaders took.
        f.write_all(SENTINEL).unwrap();
        let mut buf = [0u8; 64];
        let n = std::io::Read::read(&mut f, &mut buf).unwrap();
        assert_eq!(&buf[..n], SENTINEL.repeat(2), "the loaders read the FIFO");
    }
    let e = load_obj(&dir.path().join("missing.obj")).unwrap_err();
    assert!(
        e.to_string()
            .ends_with("missing.obj: No such file or directory (os error 2)"),
        "{e}"
    );
    let empty = dir.path().join("empty.obj");
    std::fs::write(&empty, "").unwrap();
    assert_eq!(
        load_obj(&empty).unwrap_err().to_string(),
        format!("{}: no triangles", empty.display())
    );
}

/// Writes a file of about `bytes` bytes (blocks of three vertices and a face, some continued
/// over two lines) with one bad face (a texture coordinate that does not exist) at about
/// `bad_fraction` of the way; returns the bad line's number and the number of triangles before.
fn big_file(path: &Path, bytes: u64, bad_fraction: f64) -> u64 {
    let block = "v 0.125 -1.5 2.25\nv 3.5 4.75 -5.125\nv 6.5 7.25 8.75\nf -3 -2 -1\n";
    let continued = "v 0.125 -1.5 2.25\nv 3.5 4.75 -5.125\nv 6.5 7.25 8.75\nf -3 \\\r\n-2 -1\n";
    let blocks = bytes / block.len() as u64;
    let bad_at = (blocks as f64 * bad_fraction) as u64;
    let mut out = std::io::BufWriter::with_capacity(1 << 20, std::fs::File::create(path).unwrap());
    let mut line = 1;
    let mut bad_line = 0;
    for b in 0..blocks {
        if b == bad_at {
            bad_line = line;
            out.write_all(b"f 1/1 2/1 3/1\n").unwrap();
            line += 1;
        }
        let text = if b % 1000 == 999 { continued } else { block };
        out.write_all(text.as_bytes()).unwrap();
        line += text.matches('\n').count() as u64;
    }
    out.flush().unwrap();
    bad_line
}

#[test]
fn a_bad_line_deep_in_a_large_file_is_found() {
    // ~64 MB by default; METARENDER_MESHIO_LONG=1 makes it 1 GB.
    let long = std::env::var_os("METARENDER_MESHIO_LONG").is_some();
    let bytes = if long { 1 << 30 } else { 64 << 20 };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.obj");
    let bad_line = big_file(&path, bytes, 0.8);
    let size = std::fs::metadata(&path).unwrap().len();
    // Its speed (MB/s) is measured by benches/ingest-timing.sh (docs/benchmarks.md).
    let e = load_obj(&path).unwrap_err();
    eprintln!("{:.0} MB: bad line {bad_line}: {e}", size as f64 / 1e6);
    assert_eq!(
        e.to_string(),
        format!(
            "{}:{bad_line}: face refers to texture coordinate 1, but the file has none",
            path.display()
        )
    );
    // Without the bad line the same file parses, with all its triangles.
    let good = dir.path().join("good.obj");
    let text = std::fs::read(&path).unwrap();
    let bad = b"f 1/1 2/1 3/1\n";
    let at = text.windows(bad.len()).position(|w| w == bad).unwrap();
    std::fs::write(&good, [&text[..at], &text[at + bad.len()..]].concat()).unwrap();
    drop(text);
    let mesh = load_obj(&good).unwrap();
    assert_eq!(
        mesh.triangle_count() as u64 * 3,
        mesh.positions.len() as u64
    );
}

#[test]
fn of_errors_in_several_chunks_the_first_is_reported() {
    let block = "v 1 2 3\nv 4 5 6\nv 7 8 9\nf -3 -2 -1\n";
    let mut text = block.repeat(200_000);
    // Bad lines in three chunks (near the end, the middle, a third of the way): the earliest wins.
    for (fraction, bad) in [(0.9, "f 1 2 0\n"), (0.5, "vn 1 2\n"), (0.33, "v 1 2 nan\n")] {
        let at = (text.len() as f64 * fraction) as usize / block.len() * block.len();
        text.insert_str(at, bad);
    }
    let first = text.find("v 1 2 nan").unwrap();
    let line = text[..first].matches('\n').count() + 1;
    assert_eq!(
        err(&text),
        format!("m.obj:{line}: vertex value `nan` is not a finite number")
    );
}
