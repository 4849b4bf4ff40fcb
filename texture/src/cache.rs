//! [`TextureCache`]: every texture a scene uses, decoded once, in parallel.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

use rayon::prelude::*;

use crate::decode::decode;
use crate::encoding::Encoding;
use crate::error::TextureError;
use crate::texture::Texture;
use crate::wrap::Wrap;

/// What identifies a texture in the cache: the same file read with another encoding or wrap
/// mode is another texture.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct TextureKey {
    /// The file, as [`resolve`](crate::resolve()) found it.
    pub path: PathBuf,
    /// How its colour channels are read.
    pub encoding: Encoding,
    /// Its wrap mode.
    pub wrap: Wrap,
}

/// Decoded textures by key. Failures are not cached, so a later [`load`](Self::load) tries
/// again.
#[derive(Debug, Default)]
pub struct TextureCache {
    textures: HashMap<TextureKey, Arc<Texture>>,
}

impl TextureCache {
    /// The texture of every key, in the order of `keys`.
    ///
    /// Keys not yet cached are decoded in parallel (rayon), each distinct key once however
    /// often it appears; successes are cached, failures returned for every key that asked.
    pub fn load(&mut self, keys: &[TextureKey]) -> Vec<Result<Arc<Texture>, TextureError>> {
        // Each key's index among the distinct keys, and the distinct keys not yet cached.
        let mut distinct: HashMap<&TextureKey, usize> = HashMap::new();
        let mut order: Vec<&TextureKey> = Vec::new();
        let slots: Vec<usize> = keys
            .iter()
            .map(|key| {
                *distinct.entry(key).or_insert_with(|| {
                    order.push(key);
                    order.len() - 1
                })
            })
            .collect();
        let results: Vec<Result<Arc<Texture>, TextureError>> = order
            .par_iter()
            .map(|key| match self.textures.get(*key) {
                Some(texture) => Ok(Arc::clone(texture)),
                None => decode(&key.path, key.encoding, key.wrap).map(Arc::new),
            })
            .collect();
        for (key, result) in order.iter().zip(&results) {
            if let Ok(texture) = result {
                self.textures
                    .entry((*key).clone())
                    .or_insert_with(|| Arc::clone(texture));
            }
        }
        slots
            .into_iter()
            .filter_map(|slot| results.get(slot).cloned())
            .collect()
    }

    /// Bytes the samples of all cached textures take.
    pub fn bytes(&self) -> usize {
        self.textures.values().map(|t| t.bytes()).sum()
    }

    /// Number of cached textures.
    pub fn len(&self) -> usize {
        self.textures.len()
    }

    /// Whether no texture is cached.
    pub fn is_empty(&self) -> bool {
        self.textures.is_empty()
    }

    /// The cached texture of `key`, if it was loaded.
    pub fn get(&self, key: &TextureKey) -> Option<Arc<Texture>> {
        self.textures.get(key).cloned()
    }
}
