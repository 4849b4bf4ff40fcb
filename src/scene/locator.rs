//! Errors located in one scene file, and its arrays of typed tables read with their positions.
//!
//! A [`Locator`] turns a span of the scene text (with `--set` overrides applied) into a
//! [`SceneError`] at the file's line and column, or naming the override that wrote it; its
//! readers split `[[materials]]`, `[[lights]]` and `[[objects]]` into tables by `type` and
//! deserialize each into the section of its kind, so that every error points into the file.

use std::ops::Range;
use std::path::Path;

use toml::Spanned;
use toml::de::{DeTable, DeValue, ValueDeserializer};

use super::error::SceneError;
use super::overrides::Resolved;

/// Errors located in one scene file.
pub struct Locator<'a> {
    /// The file.
    pub path: &'a Path,
    /// Its text with the overrides applied, and where each part came from.
    pub source: &'a Resolved,
}

impl Locator<'_> {
    /// An error at `span` (or at no position for an empty span, i.e. a default value).
    pub fn error(&self, span: Range<usize>, message: impl Into<String>) -> SceneError {
        self.source.error(self.path, span, message)
    }

    /// The tables of the array `key` (`objects`, `materials`, `lights`), each with its
    /// `type`, keeping their positions in the file; `known` lists the types, for the message
    /// of a table without one.
    ///
    /// # Errors
    /// [`SceneError`] when a table has no string `type`.
    pub fn tables(
        &self,
        key: &str,
        known: &str,
    ) -> Result<Vec<(String, Spanned<DeValue<'_>>)>, SceneError> {
        let doc = DeTable::parse(&self.source.text)
            .map_err(|e| self.error(e.span().unwrap_or(0..0), e.message()))?;
        let Some(objects) = doc.get_ref().get(key) else {
            return Ok(Vec::new());
        };
        let Some(array) = objects.get_ref().as_array() else {
            return Err(self.error(
                objects.span(),
                format!("`{key}` must be an array of tables ([[{key}]])"),
            ));
        };
        array
            .iter()
            .map(|o| {
                let kind = o.get_ref().get("type").and_then(|t| t.get_ref().as_str());
                match kind {
                    Some(k) => Ok((k.to_owned(), o.clone())),
                    None => {
                        Err(self.error(o.span(), format!("{key}: table has no `type` ({known})")))
                    }
                }
            })
            .collect()
    }

    /// Deserializes one `[[objects]]` table into `T`, locating errors in the file.
    ///
    /// # Errors
    /// [`SceneError`] for unknown keys or wrong types.
    pub fn object<T: serde::de::DeserializeOwned>(
        &self,
        table: &Spanned<DeValue<'_>>,
    ) -> Result<T, SceneError> {
        self.object_with(table, T::deserialize)
    }

    /// Deserializes one table with `read`, locating errors in the file as [`Locator::object`]
    /// does.
    ///
    /// # Errors
    /// [`SceneError`] for whatever `read` refuses.
    pub fn object_with<'a, T>(
        &self,
        table: &Spanned<DeValue<'a>>,
        read: impl FnOnce(ValueDeserializer<'a>) -> Result<T, toml::de::Error>,
    ) -> Result<T, SceneError> {
        read(ValueDeserializer::from(table.clone())).map_err(|e| {
            self.error(
                e.span().unwrap_or(table.span()),
                e.message().trim_end().replace('\n', "; "),
            )
        })
    }
}
