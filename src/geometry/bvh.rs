//! The flavour of BVH a back-end builds: what to trade between build time, memory and
//! traversal speed. A scene's `[render] bvh` and a mesh's own `bvh` name one; the scene's
//! default, `"auto"`, picks one by the scene's size ([`BvhFlavor::auto`]).

use std::str::FromStr;

/// The flavour of BVH to build: what to trade between build time, memory and traversal speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum BvhFlavor {
    /// Fastest build, for a first frame or a preview: Embree's low quality (a Morton build of
    /// every mesh) with compact leaves; obvhs's `fastest_build` preset.
    Fast,
    /// The balance of build time and ray speed (Embree's medium quality; obvhs's
    /// `medium_build`).
    #[default]
    Balanced,
    /// Least memory (Embree's compact scene flag; obvhs's `medium_build`, whose nodes are
    /// compressed already).
    Compact,
}

/// Unique triangles from which `[render] bvh = "auto"` builds compact BVHs: 2²² (4.2M).
///
/// Below it a scene takes at most about 0.5 GB in the balanced flavour (Embree's build peaks at
/// about 123 B per triangle, buffers included) and gets its faster rays; from it on, the
/// compact flavour keeps the peak near 60 B per triangle (the ≤ 100 B target at 10M) and builds
/// in about half the time, for rays a few percent slower (docs/benchmarks.md, "The default
/// BVH").
pub const AUTO_COMPACT_FROM: usize = 1 << 22;

impl BvhFlavor {
    /// The flavour `"auto"` builds for a scene of `unique_triangles`: balanced below
    /// [`AUTO_COMPACT_FROM`], compact from it on.
    pub fn auto(unique_triangles: usize) -> BvhFlavor {
        if unique_triangles < AUTO_COMPACT_FROM {
            BvhFlavor::Balanced
        } else {
            BvhFlavor::Compact
        }
    }

    /// Every flavour.
    pub const ALL: [BvhFlavor; 3] = [BvhFlavor::Fast, BvhFlavor::Balanced, BvhFlavor::Compact];

    /// The name used in scene files.
    pub fn as_str(self) -> &'static str {
        match self {
            BvhFlavor::Fast => "fast",
            BvhFlavor::Balanced => "balanced",
            BvhFlavor::Compact => "compact",
        }
    }
}

/// The value of `[render] bvh`: `Ok(None)` for `"auto"` (the flavour then follows the scene's
/// size, [`BvhFlavor::auto`]), else the flavour named.
///
/// # Errors
/// An unknown name, with the known ones.
pub fn render_setting(s: &str) -> Result<Option<BvhFlavor>, String> {
    match s {
        "auto" => Ok(None),
        named => named
            .parse()
            .map(Some)
            .map_err(|_| format!("unknown bvh {named:?} (known: auto, fast, balanced, compact)")),
    }
}

impl FromStr for BvhFlavor {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        BvhFlavor::ALL
            .into_iter()
            .find(|k| k.as_str() == s)
            .ok_or_else(|| format!("unknown bvh {s:?} (known: fast, balanced, compact)"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_is_balanced_below_the_threshold_and_compact_from_it() {
        assert_eq!(BvhFlavor::auto(0), BvhFlavor::Balanced);
        assert_eq!(BvhFlavor::auto(AUTO_COMPACT_FROM - 1), BvhFlavor::Balanced);
        assert_eq!(BvhFlavor::auto(AUTO_COMPACT_FROM), BvhFlavor::Compact);
        assert_eq!(BvhFlavor::auto(100_000_000), BvhFlavor::Compact);
    }
}
