//! Image textures for metarender, after pbrt-v4's image textures (§10.4) and texture
//! filtering (§10.1): decoding, sRGB, MIP pyramids, wrap modes, trilinear lookup and a cache.
//!
//! - [`resolve()`]: a texture path as an MTL file writes it (`\` separators, quotes, wrong case)
//!   to the file on disk;
//! - [`decode()`]: PNG, JPEG, TGA, BMP, Radiance HDR ([`image`] crate) and OpenEXR ([`exr`]
//!   crate) into a [`Texture`], its MIP pyramid built;
//! - [`TextureCache`]: every [`TextureKey`] of a scene decoded once, in parallel;
//! - [`placeholder()`]: a magenta/black checkerboard for a texture that failed to load.
//!
//! # Conventions
//!
//! - Texture coordinates (u, v) have u = 0 at the left and **v = 0 at the BOTTOM** row of the
//!   image (the OBJ / OpenGL convention), so [`Texture::lookup`] at `(u, v)` reads image
//!   column `u * width` and image row `(1 - v) * height`, counting rows from the top.
//!   Texel `(i, j)` (column `i`, row `j` from the top) has its centre at
//!   `u = (i + 0.5) / width`, `v = 1 - (j + 0.5) / height`. [`Texture::texel`] takes row
//!   indices from the top, as image files store them.
//! - Every value returned is **linear**. [`Encoding::Srgb`] files are decoded with the exact
//!   IEC 61966-2-1 curve ([`encoding::srgb_to_linear`]; a 256-entry table for 8-bit data);
//!   alpha is always linear; HDR and EXR are linear whatever is asked.
//! - Filter footprints are in (u, v) units, 1 being the whole texture;
//!   [`Texture::level_for`] maps one to a continuous MIP level,
//!   `log2(footprint * max(width, height))`.
//! - The wrap mode ([`Wrap`], default [`Wrap::Repeat`]) applies to every texel index a lookup
//!   reads, at every level.
//!
//! # Memory
//!
//! A texture keeps its source's channel count and sample size ([`SampleFormat`]); the
//! pyramid adds about a third:
//!
//! | source | stored per texel |
//! | --- | --- |
//! | 8-bit grey / grey + alpha | 1 / 2 bytes |
//! | 8-bit RGB / RGBA | 3 / 4 bytes (RGB is not padded to RGBA) |
//! | 16-bit PNG (any of the four) | 1–4 `f32`, linear (sRGB decoded at load) |
//! | Radiance HDR | 3 `f32` |
//! | OpenEXR | 3 `f32` (no A channel) or 4 |
//! | [`Texture::from_rgba`] | 3 `f32` (every alpha 1) or 4 |
//!
//! 8-bit colour maps stay sRGB-encoded in memory and are decoded at lookup through the table;
//! their smaller levels are filtered in linear space and re-encoded. Each level halves
//! the one above (rounding down) by an exact box filter, so odd sides weigh their source
//! texels by overlap (5 -> 2 texels: 0.4, 0.4, 0.2), down to 1x1.
//!
//! # Errors
//!
//! Nothing here panics on bad input: a missing or unreadable file, an unsupported or corrupt
//! image, a zero-size image or one over [`MAX_SIDE`] texels a side is a [`TextureError`]
//! whose message is one line, `PATH: cause`.
//!
//! ```no_run
//! use metarender_texture::{Encoding, TextureCache, TextureKey, Wrap, placeholder, resolve};
//! let dir = std::path::Path::new("scene");
//! let path = resolve(dir, r"Textures\Brick.png").unwrap_or_default();
//! let mut cache = TextureCache::default();
//! let key = TextureKey { path, encoding: Encoding::Srgb, wrap: Wrap::Repeat };
//! let texture = cache.load(&[key]).pop().and_then(Result::ok).unwrap_or_else(placeholder);
//! let colour = texture.lookup(glam::Vec2::new(0.3, 0.7), 1.0 / 512.0);
//! # let _ = colour;
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod cache;
pub mod decode;
pub mod encoding;
pub mod error;
mod level;
mod mipmap;
pub mod resolve;
pub mod texture;
pub mod wrap;

pub use cache::{TextureCache, TextureKey};
pub use decode::decode;
pub use encoding::Encoding;
pub use error::TextureError;
pub use level::SampleFormat;
pub use resolve::resolve;
pub use texture::{Texture, placeholder};
pub use wrap::Wrap;

/// The largest width or height, in texels, a texture may have.
pub const MAX_SIDE: u32 = 32768;
