//! A live view: streams the film to a running [tev] image viewer over its TCP protocol, as
//! pbrt-v4 does with `--display-server` (`src/pbrt/util/display.cpp`).
//!
//! # The protocol
//!
//! [tev-ipc] (tev's `include/tev/Ipc.h` and `src/Ipc.cpp`, `IpcPacket::set*`): each packet is
//! `[u32 total length in bytes, counting these 4][u8 type][payload]`, integers and floats
//! little endian, strings UTF-8 ended by a NUL byte, booleans one byte (0 or 1). Two packet
//! types are used, the two that pbrt-v4 sends and that every tev since 2018 accepts (today's
//! tev still does, beside its newer variants):
//!
//! - `CreateImage` (type 4): grab focus, image name, width (i32), height (i32), channel count
//!   (i32), then each channel's name. tev replaces an image of the same name, so rendering
//!   the same output again reuses its tab.
//! - `UpdateImage` (type 3, one channel per packet): grab focus, image name, channel name, x,
//!   y, width, height (i32 each), then width × height f32 values, row by row. tev's
//!   multi-channel variants (type 5, and 6 with per-channel offsets and strides) save a few
//!   header bytes per packet but nothing on the viewer's side, which updates one channel at a
//!   time whichever variant it receives (`handleIpcPacket` in tev's `src/main.cpp`).
//!
//! `CloseImage` is not sent: the view stays open after the render, showing its last pass.
//!
//! # Failures
//!
//! A viewer that is not there, or that goes away, is a [`DisplayError`]; [`LiveView`] turns it
//! into one warning and drops the connection, so that the render goes on without a view.
//! Every write has a timeout ([`WRITE_TIMEOUT`]), so that a viewer that stops reading cannot
//! hold the render up for longer than that.
//!
//! [tev]: https://github.com/Tom94/tev
//! [tev-ipc]: T. Müller, tev's README, "Over the Network", and `src/Ipc.cpp`.

use std::io::Write;
use std::net::{TcpStream, ToSocketAddrs};
use std::time::Duration;

use glam::Vec3;

use crate::render::film::Film;

/// The packet types of [tev-ipc] that are sent (tev's `IpcPacket::EType`).
#[derive(Debug, Clone, Copy)]
#[repr(u8)]
enum PacketType {
    UpdateImage = 3,
    CreateImage = 4,
}

/// The most float values in one `UpdateImage` packet: 1 MiB of pixel data (tev's receive
/// buffer starts at 1 MiB and grows for larger packets; pbrt-v4 sends 64 KiB tiles).
pub const MAX_PACKET_VALUES: usize = (1 << 20) / 4;

/// How long one write may make no progress before the viewer counts as gone (pbrt-v4 sets
/// the same `SO_SNDTIMEO` on Linux).
pub const WRITE_TIMEOUT: Duration = Duration::from_secs(3);

/// How long connecting may take.
pub const CONNECT_TIMEOUT: Duration = Duration::from_secs(3);

/// The live view could not be set up, or stopped working.
#[derive(Debug, thiserror::Error)]
pub enum DisplayError {
    /// The address is not `HOST:PORT`.
    #[error("--display \"{given}\": {reason}")]
    Address {
        /// The address as given.
        given: String,
        /// What is wrong with it.
        reason: String,
    },
    /// No viewer could be reached at the address.
    #[error("cannot connect to the tev viewer at {addr}: {source}")]
    Connect {
        /// The address as given.
        addr: String,
        /// Why.
        source: std::io::Error,
    },
    /// The viewer went away, or stopped reading for longer than [`WRITE_TIMEOUT`].
    #[error("the tev viewer at {addr} stopped receiving: {source}")]
    Send {
        /// The address as given.
        addr: String,
        /// Why.
        source: std::io::Error,
    },
    /// The film cannot be described in tev's packets, or is not the one the image was created
    /// for.
    #[error("tev viewer at {addr}: {reason}")]
    Film {
        /// The address as given.
        addr: String,
        /// What does not fit.
        reason: String,
    },
}

/// Splits `HOST:PORT` (the host may be a name, an IPv4 address or a bracketed IPv6 address
/// such as `[::1]`) into the host, without brackets, and the port.
///
/// # Errors
/// The reason, without the address (clap and [`DisplayError::Address`] add it).
pub fn parse_address(addr: &str) -> Result<(&str, u16), String> {
    let expected = "expected HOST:PORT, such as 127.0.0.1:14158 (tev's default)";
    let (host, port) = addr.rsplit_once(':').ok_or(expected)?;
    let host = host
        .strip_prefix('[')
        .and_then(|h| h.strip_suffix(']'))
        .unwrap_or(host);
    if host.is_empty() {
        return Err(format!("{expected}; the host is missing"));
    }
    match port.parse::<u16>() {
        Ok(p) if p != 0 => Ok((host, p)),
        _ => Err(format!("{expected}; the port must be 1 to 65535")),
    }
}

/// One channel of the film as tev receives it: its name and where its values are.
struct Channel<'a> {
    name: &'static str,
    values: Values<'a>,
}

/// Where one channel's values are in a [`Film`].
enum Values<'a> {
    /// Component `.1` of each pixel of `.0`.
    Component(&'a [Vec3], usize),
    /// One value per pixel.
    Scalar(&'a [f32]),
}

/// The film's channels, named as [`Film::encode_exr`] names them: `R`, `G`, `B`, then
/// `albedo.R/G/B`, `normal.X/Y/Z` and `Z` when the film has them (tev groups the names by
/// their prefix into layers, as it does an EXR's).
fn channels(film: &Film) -> Vec<Channel<'_>> {
    fn rgb<'a>(names: [&'static str; 3], data: &'a [Vec3]) -> impl Iterator<Item = Channel<'a>> {
        (0..3).map(move |c| Channel {
            name: names[c],
            values: Values::Component(data, c),
        })
    }
    let mut out: Vec<Channel<'_>> = rgb(["R", "G", "B"], &film.pixels).collect();
    if let Some(a) = &film.albedo {
        out.extend(rgb(["albedo.R", "albedo.G", "albedo.B"], a));
    }
    if let Some(n) = &film.normal {
        out.extend(rgb(["normal.X", "normal.Y", "normal.Z"], n));
    }
    if let Some(z) = &film.depth {
        out.push(Channel {
            name: "Z",
            values: Values::Scalar(z),
        });
    }
    out
}

/// The names of the channels that [`Display`] sends for `film`, in the order sent.
pub fn channel_names(film: &Film) -> Vec<&'static str> {
    channels(film).iter().map(|c| c.name).collect()
}

impl Values<'_> {
    /// Appends the values of pixels `range` as little-endian f32 to `out`.
    fn put(&self, range: std::ops::Range<usize>, out: &mut Vec<u8>) {
        match *self {
            Values::Component(data, c) => {
                for p in &data[range] {
                    out.extend_from_slice(&p[c].to_le_bytes());
                }
            }
            Values::Scalar(data) => {
                for v in &data[range] {
                    out.extend_from_slice(&v.to_le_bytes());
                }
            }
        }
    }
}

/// Starts a packet of type `kind` in `out` (cleared): a length to be filled in by [`end`],
/// the type, and the grab-focus flag that every packet sent here has next.
fn begin(out: &mut Vec<u8>, kind: PacketType, grab_focus: bool) {
    out.clear();
    out.extend_from_slice(&[0; 4]);
    out.push(kind as u8);
    out.push(u8::from(grab_focus));
}

/// Appends `s` NUL-terminated (callers check that it has no NUL of its own).
fn put_str(out: &mut Vec<u8>, s: &str) {
    debug_assert!(!s.contains('\0'));
    out.extend_from_slice(s.as_bytes());
    out.push(0);
}

/// Appends `v` little endian.
fn put_i32(out: &mut Vec<u8>, v: i32) {
    out.extend_from_slice(&v.to_le_bytes());
}

/// Writes the total length, these 4 bytes included, at the start of the packet.
fn end(out: &mut [u8]) {
    // Packets are at most a few MiB: `MAX_PACKET_VALUES` floats and short names.
    let len = u32::try_from(out.len()).unwrap_or(u32::MAX);
    out[..4].copy_from_slice(&len.to_le_bytes());
}

/// `CreateImage` (type 4) for a `width` × `height` image called `name` with `channels`,
/// taking the focus (as pbrt-v4's does).
fn create_image(out: &mut Vec<u8>, name: &str, (width, height): (i32, i32), channels: &[&str]) {
    begin(out, PacketType::CreateImage, true);
    put_str(out, name);
    put_i32(out, width);
    put_i32(out, height);
    // At most 10 channels.
    put_i32(out, channels.len() as i32);
    for c in channels {
        put_str(out, c);
    }
    end(out);
}

/// A rectangle of pixels: x, y, width, height.
type Rect = (i32, i32, i32, i32);

/// `UpdateImage` (type 3) of `channel` of image `name` over `rect`, whose values `put`
/// appends row by row; without taking the focus, so that the user may look at other images
/// while the render goes on.
fn update_image(
    out: &mut Vec<u8>,
    name: &str,
    channel: &str,
    (x, y, w, h): Rect,
    put: impl FnOnce(&mut Vec<u8>),
) {
    begin(out, PacketType::UpdateImage, false);
    put_str(out, name);
    put_str(out, channel);
    for v in [x, y, w, h] {
        put_i32(out, v);
    }
    put(out);
    end(out);
}

/// The tiles that cover a `width` × `height` image, each of at most [`MAX_PACKET_VALUES`]
/// pixels: bands of whole rows, or pieces of one row when a row alone is longer.
fn tiles(width: u32, height: u32) -> impl Iterator<Item = (u32, u32, u32, u32)> {
    let max = MAX_PACKET_VALUES as u32;
    let tile_w = width.clamp(1, max);
    let tile_h = (max / tile_w).clamp(1, height.max(1));
    (0..height).step_by(tile_h as usize).flat_map(move |y| {
        let h = tile_h.min(height - y);
        (0..width)
            .step_by(tile_w as usize)
            .map(move |x| (x, y, tile_w.min(width - x), h))
    })
}

/// A connection to a tev viewer showing one image.
#[derive(Debug)]
pub struct Display {
    stream: TcpStream,
    /// The address as given, for messages.
    addr: String,
    /// The image's name in the viewer.
    name: String,
    /// The image's size.
    size: (u32, u32),
    /// The channel names the image was created with.
    channels: Vec<&'static str>,
    /// One packet, reused.
    packet: Vec<u8>,
}

impl Display {
    /// Connects to the viewer at `addr` (`HOST:PORT`) and creates an image called `name`
    /// with `film`'s size and channels (black until [`Display::show`]); writes time out after
    /// [`WRITE_TIMEOUT`].
    ///
    /// # Errors
    /// A bad address, a name with a NUL byte, a film larger than tev's i32 sizes, or a viewer
    /// that cannot be reached.
    pub fn connect(addr: &str, name: &str, film: &Film) -> Result<Display, DisplayError> {
        Display::connect_with_timeout(addr, name, film, WRITE_TIMEOUT)
    }

    /// [`Display::connect`] with writes that time out after `timeout`.
    ///
    /// # Errors
    /// As [`Display::connect`].
    pub fn connect_with_timeout(
        addr: &str,
        name: &str,
        film: &Film,
        timeout: Duration,
    ) -> Result<Display, DisplayError> {
        let (host, port) = parse_address(addr).map_err(|reason| DisplayError::Address {
            given: addr.to_string(),
            reason,
        })?;
        let bad_film = |reason: String| DisplayError::Film {
            addr: addr.to_string(),
            reason,
        };
        if name.contains('\0') {
            return Err(bad_film(format!("image name {name:?} contains a NUL byte")));
        }
        let size = match (i32::try_from(film.width), i32::try_from(film.height)) {
            (Ok(w), Ok(h)) => (w, h),
            _ => {
                return Err(bad_film(format!(
                    "a {}x{} image is larger than tev's sizes (i32)",
                    film.width, film.height
                )));
            }
        };
        let connect_error = |source| DisplayError::Connect {
            addr: addr.to_string(),
            source,
        };
        let mut last = std::io::Error::new(
            std::io::ErrorKind::NotFound,
            "the host name resolves to no address",
        );
        let mut stream = None;
        for a in (host, port).to_socket_addrs().map_err(connect_error)? {
            match TcpStream::connect_timeout(&a, CONNECT_TIMEOUT) {
                Ok(s) => {
                    stream = Some(s);
                    break;
                }
                Err(e) => last = e,
            }
        }
        let stream = stream.ok_or_else(|| connect_error(last))?;
        stream
            .set_write_timeout(Some(timeout))
            .and_then(|()| stream.set_nodelay(true))
            .map_err(connect_error)?;
        let mut display = Display {
            stream,
            addr: addr.to_string(),
            name: name.to_string(),
            size: (film.width, film.height),
            channels: channel_names(film),
            packet: Vec::new(),
        };
        create_image(&mut display.packet, name, size, &display.channels);
        display.send()?;
        Ok(display)
    }

    /// Sends the whole of `film` (the running means of the passes so far), one
    /// `UpdateImage` packet per channel and [`tiles`] tile.
    ///
    /// # Errors
    /// A film of another size or channels than the image was created with, or a viewer that
    /// went away or stopped reading.
    pub fn show(&mut self, film: &Film) -> Result<(), DisplayError> {
        let channels = channels(film);
        if (film.width, film.height) != self.size
            || channels
                .iter()
                .map(|c| c.name)
                .ne(self.channels.iter().copied())
        {
            return Err(DisplayError::Film {
                addr: self.addr.clone(),
                reason: format!(
                    "the film ({}x{}, channels {}) is not the image created ({}x{}, channels {})",
                    film.width,
                    film.height,
                    channel_names(film).join(","),
                    self.size.0,
                    self.size.1,
                    self.channels.join(",")
                ),
            });
        }
        let width = film.width as usize;
        for (x, y, w, h) in tiles(film.width, film.height) {
            // Sizes fit i32: checked in `connect`.
            let rect = (x as i32, y as i32, w as i32, h as i32);
            for c in &channels {
                update_image(&mut self.packet, &self.name, c.name, rect, |out| {
                    for row in y..y + h {
                        let start = row as usize * width + x as usize;
                        c.values.put(start..start + w as usize, out);
                    }
                });
                self.send()?;
            }
        }
        Ok(())
    }

    /// Writes the packet built in `self.packet`.
    fn send(&mut self) -> Result<(), DisplayError> {
        self.stream
            .write_all(&self.packet)
            .map_err(|source| DisplayError::Send {
                addr: self.addr.clone(),
                source,
            })
    }
}

/// An optional live view that never stops the render: the first failure (connecting, or a
/// viewer that goes away) is one warning on stderr, after which the view is dropped and
/// [`LiveView::show`] does nothing.
#[derive(Debug, Default)]
pub struct LiveView {
    display: Option<Display>,
}

impl LiveView {
    /// Connects to the viewer at `addr` as [`Display::connect`] does; a failure is one
    /// warning, and a view that shows nothing.
    pub fn connect(addr: &str, name: &str, film: &Film) -> LiveView {
        LiveView {
            display: Display::connect(addr, name, film)
                .map_err(|e| warn(&e))
                .ok(),
        }
    }

    /// Sends `film` to the viewer, if there is one; a failure is one warning, and the end of
    /// the view.
    pub fn show(&mut self, film: &Film) {
        if let Some(d) = &mut self.display
            && let Err(e) = d.show(film)
        {
            warn(&e);
            self.display = None;
        }
    }

    /// Whether the view is still connected.
    pub fn is_live(&self) -> bool {
        self.display.is_some()
    }
}

/// The one warning of a [`LiveView`].
fn warn(e: &DisplayError) {
    crate::util::stdio::note(&format!(
        "warning: {}; the render goes on without the live view",
        crate::util::msg::one_line(&e.to_string())
    ));
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [tev-ipc]'s `setCreateImage`, written out by hand for image "a", 1x2, channel "R".
    #[test]
    fn create_image_bytes() {
        let mut out = Vec::new();
        create_image(&mut out, "a", (1, 2), &["R"]);
        #[rustfmt::skip]
        let expected: &[u8] = &[
            22, 0, 0, 0,  // total length, these 4 bytes included
            4,            // CreateImage
            1,            // grab focus
            b'a', 0,      // image name
            1, 0, 0, 0,   // width
            2, 0, 0, 0,   // height
            1, 0, 0, 0,   // channel count
            b'R', 0,      // channel name
        ];
        assert_eq!(out, expected);
    }

    /// [tev-ipc]'s single-channel `UpdateImage`, by hand: image "a", channel "G", the pixel
    /// at (1, 0) set to 1.0 (0x3f800000) and (2, 0) to -2.0 (0xc0000000).
    #[test]
    fn update_image_bytes() {
        let mut out = Vec::new();
        update_image(&mut out, "a", "G", (1, 0, 2, 1), |out| {
            out.extend_from_slice(&1.0f32.to_le_bytes());
            out.extend_from_slice(&(-2.0f32).to_le_bytes());
        });
        #[rustfmt::skip]
        let expected: &[u8] = &[
            34, 0, 0, 0,  // total length
            3,            // UpdateImage
            0,            // no grab focus
            b'a', 0,      // image name
            b'G', 0,      // channel name
            1, 0, 0, 0,   // x
            0, 0, 0, 0,   // y
            2, 0, 0, 0,   // width
            1, 0, 0, 0,   // height
            0, 0, 0x80, 0x3f,
            0, 0, 0, 0xc0,
        ];
        assert_eq!(out, expected);
    }

    /// The tiles cover each pixel once and hold at most `MAX_PACKET_VALUES` pixels.
    #[test]
    fn tiles_cover_the_image_once() {
        let max = MAX_PACKET_VALUES as u32;
        for (w, h) in [
            (1, 1),
            (7, 3),
            (1920, 1080),
            (max + 3, 2),
            (max, 1),
            (1, max + 1),
        ] {
            let mut count = vec![0u8; w as usize * h as usize];
            for (x, y, tw, th) in tiles(w, h) {
                assert!(tw * th <= max && tw > 0 && th > 0, "{w}x{h}: {tw}x{th}");
                for row in y..y + th {
                    for col in x..x + tw {
                        count[(row * w + col) as usize] += 1;
                    }
                }
            }
            assert!(count.iter().all(|&c| c == 1), "{w}x{h}");
        }
    }

    #[test]
    fn addresses() {
        assert_eq!(parse_address("127.0.0.1:14158"), Ok(("127.0.0.1", 14158)));
        assert_eq!(parse_address("[::1]:9"), Ok(("::1", 9)));
        assert_eq!(parse_address("viewer.local:1"), Ok(("viewer.local", 1)));
        for bad in ["14158", ":14158", "host:", "host:0", "host:65536", "host:x"] {
            let e = parse_address(bad).unwrap_err();
            assert!(e.starts_with("expected HOST:PORT"), "{bad}: {e}");
        }
    }
}
