//! The live view (`metarender::render::tev`) against a small receiver written from tev's
//! protocol (tev's README, "Over the Network", and `IpcPacket::set*` in its `src/Ipc.cpp`),
//! not from the sender's code: `[u32 length, these 4 bytes included][u8 type][payload]`,
//! little endian, NUL-terminated strings.

use std::collections::BTreeMap;
use std::io::Read;
use std::net::{TcpListener, TcpStream};
use std::sync::mpsc;
use std::thread;
use std::time::Duration;

use glam::Vec3;
use metarender::render::film::{Aovs, Film};
use metarender::render::tev::{Display, DisplayError, LiveView, MAX_PACKET_VALUES};

use crate::common::{Dir, Rng, assert_error, metarender, repo};

/// One image as the receiver rebuilt it.
#[derive(Debug, Default)]
struct Image {
    width: usize,
    height: usize,
    /// Channel name → values, row-major (NaN where never written).
    channels: BTreeMap<String, Vec<f32>>,
    /// How often each pixel of each channel was written.
    writes: BTreeMap<String, Vec<u32>>,
}

/// What the receiver saw on one connection.
#[derive(Debug, Default)]
struct Received {
    images: BTreeMap<String, Image>,
    /// Packet types in order.
    types: Vec<u8>,
    /// The longest packet, in bytes.
    longest: usize,
}

/// Reads a packet's payload field by field.
struct Fields<'a> {
    bytes: &'a [u8],
}

impl Fields<'_> {
    fn take(&mut self, n: usize) -> &[u8] {
        assert!(self.bytes.len() >= n, "packet too short");
        let (head, tail) = self.bytes.split_at(n);
        self.bytes = tail;
        head
    }
    fn u8(&mut self) -> u8 {
        self.take(1)[0]
    }
    fn i32(&mut self) -> i32 {
        i32::from_le_bytes(self.take(4).try_into().unwrap())
    }
    fn f32(&mut self) -> f32 {
        f32::from_le_bytes(self.take(4).try_into().unwrap())
    }
    fn string(&mut self) -> String {
        let end = self.bytes.iter().position(|&b| b == 0).expect("NUL");
        let s = String::from_utf8(self.take(end).to_vec()).expect("UTF-8");
        self.take(1);
        s
    }
}

/// Reads packets until the sender closes the connection (at a packet boundary), or until
/// `stop_after` packets have been read (then it closes its end).
fn receive(mut stream: TcpStream, stop_after: Option<usize>) -> Received {
    let mut got = Received::default();
    loop {
        if stop_after == Some(got.types.len()) {
            return got;
        }
        let mut len = [0u8; 4];
        match stream.read_exact(&mut len) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return got,
            Err(e) => panic!("receive: {e}"),
        }
        let len = u32::from_le_bytes(len) as usize;
        assert!(len >= 6, "length {len}");
        got.longest = got.longest.max(len);
        let mut payload = vec![0u8; len - 4];
        stream.read_exact(&mut payload).expect("a whole packet");
        let mut f = Fields { bytes: &payload };
        let kind = f.u8();
        got.types.push(kind);
        match kind {
            // CreateImage: grab focus, name, width, height, channel count, channel names.
            4 => {
                assert_eq!(f.u8(), 1, "CreateImage grabs the focus");
                let name = f.string();
                let (width, height) = (f.i32() as usize, f.i32() as usize);
                let n = f.i32();
                let mut image = Image {
                    width,
                    height,
                    ..Image::default()
                };
                for _ in 0..n {
                    let c = f.string();
                    image
                        .channels
                        .insert(c.clone(), vec![f32::NAN; width * height]);
                    image.writes.insert(c, vec![0; width * height]);
                }
                got.images.insert(name, image);
            }
            // UpdateImage: grab focus, name, channel, x, y, width, height, values by rows.
            3 => {
                assert_eq!(f.u8(), 0, "UpdateImage leaves the focus");
                let name = f.string();
                let channel = f.string();
                let (x, y, w, h) = (f.i32(), f.i32(), f.i32(), f.i32());
                let image = got.images.get_mut(&name).expect("an image created first");
                assert!(x >= 0 && y >= 0 && w > 0 && h > 0);
                let (x, y, w, h) = (x as usize, y as usize, w as usize, h as usize);
                assert!(x + w <= image.width && y + h <= image.height);
                let values = image.channels.get_mut(&channel).expect("a created channel");
                let writes = image.writes.get_mut(&channel).unwrap();
                for row in y..y + h {
                    for col in x..x + w {
                        values[row * image.width + col] = f.f32();
                        writes[row * image.width + col] += 1;
                    }
                }
            }
            k => panic!("unexpected packet type {k}"),
        }
        assert!(f.bytes.is_empty(), "{} bytes left in packet", f.bytes.len());
    }
}

/// A receiver on 127.0.0.1 in a thread: its address, and what it saw.
fn receiver(stop_after: Option<usize>) -> (String, thread::JoinHandle<Received>) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap().to_string();
    let handle = thread::spawn(move || receive(listener.accept().unwrap().0, stop_after));
    (addr, handle)
}

/// A `width` × `height` film with every AOV, each value distinct and arbitrary (random bits,
/// finite), so that a swapped channel, pixel or component shows.
fn film(width: u32, height: u32, seed: u64) -> Film {
    let mut f = Film::with_aovs(
        width,
        height,
        Aovs {
            albedo: true,
            normal: true,
            depth: true,
        },
    );
    let mut rng = Rng(seed);
    let mut next = || {
        let x = f32::from_bits((rng.next_f64() * 4_294_967_296.0) as u32);
        if x.is_finite() { x } else { 0.5 }
    };
    let mut v3 = |v: &mut Vec<Vec3>| {
        v.iter_mut()
            .for_each(|p| *p = Vec3::new(next(), next(), next()))
    };
    v3(&mut f.pixels);
    v3(f.albedo.as_mut().unwrap());
    v3(f.normal.as_mut().unwrap());
    f.depth
        .as_mut()
        .unwrap()
        .iter_mut()
        .for_each(|z| *z = next());
    f
}

/// The channels of `film`'s EXR (by name, as `Film::encode_exr` names them), row-major: the
/// oracle for what the viewer must show.
fn exr_channels(film: &Film) -> BTreeMap<String, Vec<f32>> {
    let dir = Dir::new();
    let path = dir.path("f.exr");
    film.encode_exr(std::fs::File::create(&path).unwrap(), |_| String::new())
        .unwrap();
    let image = exr::prelude::read_all_flat_layers_from_file(&path).expect("read EXR");
    image.layer_data[0]
        .channel_data
        .list
        .iter()
        .map(|c| (c.name.to_string(), c.sample_data.values_as_f32().collect()))
        .collect()
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// The receiver rebuilds the image the EXR holds, bit for bit, in every channel (named as
/// the EXR names them), each pixel written once per `show`, in packets of at most 1 MiB of
/// values; a second `show` replaces the first.
#[test]
fn tev_receiver_gets_the_whole_image() {
    // 600x500 = 300,000 pixels: two bands per channel.
    let (first, second) = (film(600, 500, 1), film(600, 500, 2));
    let (addr, handle) = receiver(None);
    let mut display = Display::connect(&addr, "shot.exr", &first).unwrap();
    display.show(&first).unwrap();
    display.show(&second).unwrap();
    drop(display);
    let got = handle.join().unwrap();

    assert_eq!(got.types[0], 4, "CreateImage first");
    assert_eq!(got.types.iter().filter(|&&t| t == 4).count(), 1);
    // 10 channels × 2 bands × 2 shows.
    assert_eq!(got.types.len(), 1 + 10 * 2 * 2);
    assert!(got.longest <= MAX_PACKET_VALUES * 4 + 64, "{}", got.longest);
    let image = &got.images["shot.exr"];
    assert_eq!((image.width, image.height), (600, 500));
    let expected = exr_channels(&second);
    assert_eq!(
        image.channels.keys().collect::<Vec<_>>(),
        expected.keys().collect::<Vec<_>>()
    );
    for (name, values) in &expected {
        assert!(
            bits(&image.channels[name]) == bits(values),
            "channel {name} differs"
        );
        assert!(
            image.writes[name].iter().all(|&n| n == 2),
            "channel {name}: a pixel not written once per show"
        );
    }
}

/// A row longer than one packet is sent in pieces, and still arrives whole.
#[test]
fn tev_long_rows_are_split() {
    let width = MAX_PACKET_VALUES as u32 + 5;
    let mut f = Film::new(width, 2);
    for (i, p) in f.pixels.iter_mut().enumerate() {
        *p = Vec3::new(i as f32, -(i as f32), 0.25 * i as f32);
    }
    let (addr, handle) = receiver(None);
    let mut display = Display::connect(&addr, "wide", &f).unwrap();
    display.show(&f).unwrap();
    drop(display);
    let got = handle.join().unwrap();
    // 3 channels × 2 rows × 2 pieces.
    assert_eq!(got.types.len(), 1 + 12);
    let image = &got.images["wide"];
    for (name, values) in exr_channels(&f) {
        assert!(
            bits(&image.channels[&name]) == bits(&values),
            "channel {name} differs"
        );
    }
}

/// A port where nothing listens: an error value, and a `LiveView` that shows nothing.
#[test]
fn tev_missing_viewer_is_an_error() {
    let addr = {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        listener.local_addr().unwrap().to_string()
    };
    let f = Film::new(4, 3);
    let e = Display::connect(&addr, "x", &f).unwrap_err();
    assert!(matches!(e, DisplayError::Connect { .. }), "{e}");
    assert!(e.to_string().contains(&addr), "{e}");
    let mut view = LiveView::connect(&addr, "x", &f);
    assert!(!view.is_live());
    view.show(&f);
    let e = Display::connect("localhost", "x", &f).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("--display \"localhost\": expected HOST:PORT"),
        "{e}"
    );
}

/// Runs `f` in a thread and gives its result, or panics if it takes more than a minute (a
/// guard against a hang, far above the write timeout; not a speed assertion).
fn within_a_minute<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    thread::spawn(move || tx.send(f()));
    rx.recv_timeout(Duration::from_secs(60)).expect("blocked")
}

/// A viewer that closes after the first packets: `show` returns an error, and `LiveView`
/// stops.
#[test]
fn tev_viewer_that_goes_away_is_an_error() {
    let f = film(512, 512, 3);
    let (addr, handle) = receiver(Some(3));
    let mut view = LiveView::connect(&addr, "gone", &f);
    assert!(view.is_live());
    let stopped = within_a_minute(move || {
        // The kernel's buffers may take a few MB before the reset arrives.
        for _ in 0..50 {
            view.show(&f);
            if !view.is_live() {
                return true;
            }
        }
        false
    });
    assert!(stopped, "show never failed");
    handle.join().unwrap();
}

/// A viewer that stays connected but stops reading: `show` fails after the write timeout
/// instead of blocking the render.
#[test]
fn tev_viewer_that_stops_reading_times_out() {
    let f = film(512, 512, 4);
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap().to_string();
    let mut display =
        Display::connect_with_timeout(&addr, "stalled", &f, Duration::from_millis(200)).unwrap();
    // Accepted, never read; kept open until the end of the test.
    let (_stalled, _) = listener.accept().unwrap();
    let result = within_a_minute(move || (0..50).find_map(|_| display.show(&f).err()));
    let e = result.expect("show never failed");
    assert!(matches!(e, DisplayError::Send { .. }), "{e}");
}

/// `metarender render SCENE` on the shipped Killeroo scene, small, with every AOV, and
/// `extra` arguments.
fn render(dir: &Dir, extra: &[&str]) -> std::process::Output {
    let scene = repo().join("scenes/killeroo.toml");
    let mut args = vec![
        "render",
        scene.to_str().unwrap(),
        "-o",
        "out.exr",
        "--spp",
        "1",
        "--set",
        "render.width=40",
        "--set",
        "render.height=30",
        "--set",
        r#"render.aovs=["albedo","normal","depth"]"#,
    ];
    args.extend_from_slice(extra);
    metarender(&dir.path(""), &args)
}

/// `render --display`: the viewer shows the image that was written, every channel, bit for
/// bit, under the output's name.
#[test]
fn tev_render_display_shows_the_written_image() {
    let dir = Dir::new();
    let (addr, handle) = receiver(None);
    let out = render(&dir, &["--display", &addr]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(!stderr.contains("warning"), "{stderr}");
    let got = handle.join().unwrap();
    let image = &got.images["out.exr"];
    let exr = exr::prelude::read_all_flat_layers_from_file(dir.path("out.exr")).unwrap();
    let channels = &exr.layer_data[0].channel_data.list;
    assert_eq!(channels.len(), 10);
    assert_eq!(image.channels.len(), 10);
    for c in channels {
        let name = c.name.to_string();
        let values: Vec<f32> = c.sample_data.values_as_f32().collect();
        assert!(
            bits(&image.channels[&name]) == bits(&values),
            "channel {name} differs"
        );
    }
}

/// `render --display` with no viewer there: one warning naming the address, and the render
/// is written as without the flag.
#[test]
fn tev_render_without_viewer_warns_once_and_renders() {
    let addr = {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        listener.local_addr().unwrap().to_string()
    };
    let dir = Dir::new();
    let out = render(&dir, &["--display", &addr]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let warnings: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("warning:"))
        .collect();
    assert_eq!(warnings.len(), 1, "{stderr}");
    assert!(
        warnings[0].contains(&addr) && warnings[0].contains("without the live view"),
        "{stderr}"
    );
    assert_eq!(dir.files(), ["out.exr", "out.png"]);
}

/// A `--display` value that is not HOST:PORT is refused before anything is loaded.
#[test]
fn tev_render_bad_display_address_is_refused() {
    let dir = Dir::new();
    for bad in ["14158", "host:0", ":1"] {
        let out = render(&dir, &["--display", bad]);
        assert_error(&out, &["--display", "expected HOST:PORT"]);
    }
    assert!(dir.files().is_empty());
}

/// Not a check: measures `show` on a 1920x1080 film with every AOV (10 channels, 83 MB a
/// frame) to a receiver on 127.0.0.1 that reads and discards. Run with
/// `cargo test --locked --test it tev_show_throughput -- --ignored --nocapture`.
#[test]
#[ignore = "a measurement for docs/benchmarks.md"]
fn tev_show_throughput() {
    let f = film(1920, 1080, 5);
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap().to_string();
    let sink = thread::spawn(move || {
        let mut s = listener.accept().unwrap().0;
        std::io::copy(&mut s, &mut std::io::sink()).unwrap()
    });
    let mut display = Display::connect(&addr, "bench", &f).unwrap();
    let frames = 20;
    let started = std::time::Instant::now();
    for _ in 0..frames {
        display.show(&f).unwrap();
    }
    let secs = started.elapsed().as_secs_f64();
    drop(display);
    let bytes = sink.join().unwrap() as f64;
    println!(
        "tev show 1920x1080, 10 channels: {:.1} ms/frame, {:.0} MB/s ({:.1} MB/frame)",
        1e3 * secs / f64::from(frames),
        bytes / secs / 1e6,
        bytes / f64::from(frames) / 1e6
    );
}
