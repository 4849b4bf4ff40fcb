//! The flavour of BVH a back-end builds: what to trade between build time, memory and
//! traversal speed. A scene's `[render] bvh` and a mesh's own `bvh` name one.

use std::str::FromStr;

/// The flavour of BVH to build: what to trade between build time, memory and traversal speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum BvhFlavor {
    /// Fastest build (Embree's low quality; obvhs's `fastest_build` preset).
    Fast,
    /// The default balance (Embree's medium quality; obvhs's `medium_build`).
    #[default]
    Balanced,
    /// Least memory (Embree's compact scene flag; obvhs's `medium_build`, whose nodes are
    /// compressed already).
    Compact,
}

impl BvhFlavor {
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

impl FromStr for BvhFlavor {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        BvhFlavor::ALL
            .into_iter()
            .find(|k| k.as_str() == s)
            .ok_or_else(|| format!("unknown bvh {s:?} (known: fast, balanced, compact)"))
    }
}
