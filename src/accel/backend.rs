//! The choice of back-end: [`AccelKind`] names them, [`Accelerator`] holds the one built and
//! dispatches every query to it with a `match` (static dispatch, no `dyn` per ray).

use std::fmt;
use std::str::FromStr;
use std::sync::Arc;

use super::{Accel, BuildError, BuildStats, Coherence, QueryError, ShadowRay, embree, obvhs};
use crate::geometry::{BuildList, BvhFlavor, CustomPrimitives, Hit, Ray, SceneGeometry};

/// The back-ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum AccelKind {
    /// Embree 4.
    #[default]
    Embree,
    /// obvhs 0.4 (CWBVH).
    Obvhs,
}

impl AccelKind {
    /// Every back-end, in the order `bench` runs them.
    pub const ALL: [AccelKind; 2] = [AccelKind::Embree, AccelKind::Obvhs];

    /// The name used on the command line and in `[render] accel`.
    pub fn as_str(self) -> &'static str {
        match self {
            AccelKind::Embree => "embree",
            AccelKind::Obvhs => "obvhs",
        }
    }
}

impl fmt::Display for AccelKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for AccelKind {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        AccelKind::ALL
            .into_iter()
            .find(|k| k.as_str() == s)
            .ok_or_else(|| {
                let known: Vec<&str> = AccelKind::ALL.iter().map(|k| k.as_str()).collect();
                format!("unknown accelerator {s:?} (known: {})", known.join(", "))
            })
    }
}

/// A built back-end: the renderer's one handle on ray queries.
pub enum Accelerator {
    /// Embree 4.
    Embree(embree::EmbreeAccel),
    /// obvhs.
    Obvhs(obvhs::ObvhsAccel),
}

impl Accelerator {
    /// Builds the `kind` back-end over the surfaces of `geometry` and the custom primitives
    /// `custom` (the metamaterial volumes), if any, as a BVH of `flavor`: lowers them into a
    /// [`BuildList`], which the back-end builds.
    ///
    /// # Errors
    /// [`BuildError`] for a quad with a non-finite corner, or when the back-end cannot start
    /// or rejects the geometry.
    pub fn build(
        kind: AccelKind,
        geometry: &SceneGeometry,
        custom: Option<Arc<dyn CustomPrimitives>>,
        flavor: BvhFlavor,
    ) -> Result<Accelerator, BuildError> {
        let list = BuildList::new(geometry, custom, flavor).map_err(|e| BuildError {
            backend: kind.as_str(),
            message: e.to_string(),
        })?;
        Accelerator::from_list(kind, &list)
    }

    /// Builds the `kind` back-end over `list`.
    ///
    /// # Errors
    /// [`BuildError`] when the back-end cannot start or rejects the geometry.
    pub fn from_list(kind: AccelKind, list: &BuildList) -> Result<Accelerator, BuildError> {
        match kind {
            AccelKind::Embree => embree::EmbreeAccel::build(list).map(Accelerator::Embree),
            AccelKind::Obvhs => obvhs::ObvhsAccel::build(list).map(Accelerator::Obvhs),
        }
    }

    /// Which back-end this is.
    pub fn kind(&self) -> AccelKind {
        match self {
            Accelerator::Embree(_) => AccelKind::Embree,
            Accelerator::Obvhs(_) => AccelKind::Obvhs,
        }
    }

    /// How the build went.
    pub fn build_stats(&self) -> BuildStats {
        match self {
            Accelerator::Embree(a) => a.build_stats(),
            Accelerator::Obvhs(a) => a.build_stats(),
        }
    }
}

impl Accel for Accelerator {
    #[inline]
    fn intersect(&self, ray: &Ray) -> Result<Option<Hit>, QueryError> {
        match self {
            Accelerator::Embree(a) => a.intersect(ray),
            Accelerator::Obvhs(a) => a.intersect(ray),
        }
    }

    #[inline]
    fn occluded(&self, ray: &Ray) -> Result<bool, QueryError> {
        match self {
            Accelerator::Embree(a) => a.occluded(ray),
            Accelerator::Obvhs(a) => a.occluded(ray),
        }
    }

    #[inline]
    fn occluded_except(&self, ray: &Ray, skip: u32) -> Result<bool, QueryError> {
        match self {
            Accelerator::Embree(a) => a.occluded_except(ray, skip),
            Accelerator::Obvhs(a) => a.occluded_except(ray, skip),
        }
    }

    #[inline]
    fn intersect_surfaces(&self, ray: &Ray) -> Result<Option<Hit>, QueryError> {
        match self {
            Accelerator::Embree(a) => a.intersect_surfaces(ray),
            Accelerator::Obvhs(a) => a.intersect_surfaces(ray),
        }
    }

    fn packet_width(&self) -> usize {
        match self {
            Accelerator::Embree(a) => a.packet_width(),
            Accelerator::Obvhs(a) => a.packet_width(),
        }
    }

    #[inline]
    fn intersect_packet(
        &self,
        rays: &[Ray],
        out: &mut [Option<Hit>],
        coherence: Coherence,
    ) -> Result<(), QueryError> {
        match self {
            Accelerator::Embree(a) => a.intersect_packet(rays, out, coherence),
            Accelerator::Obvhs(a) => a.intersect_packet(rays, out, coherence),
        }
    }

    #[inline]
    fn occluded_packet(&self, rays: &[ShadowRay], out: &mut [bool]) -> Result<(), QueryError> {
        match self {
            Accelerator::Embree(a) => a.occluded_packet(rays, out),
            Accelerator::Obvhs(a) => a.occluded_packet(rays, out),
        }
    }
}

/// Prepares the calling thread for tracing rays: flush-to-zero and denormals-are-zero, as
/// Embree recommends for every render thread (harmless for the other back-ends).
pub fn prepare_thread() {
    embree::set_flush_denormals();
}

/// One line per back-end library with its version, for `metarender --version`:
/// `Embree 4.4.0 (avx2)` (the loaded library's version, `RTC_DEVICE_PROPERTY_VERSION` of a
/// device made for the purpose, not the headers' at build time, and the instruction set its
/// kernels run on) and `obvhs 0.4.0` (the version Cargo.lock resolved: it is compiled in).
/// When no Embree device can be made, its line says why.
pub fn library_versions() -> String {
    let embree = match embree::Device::new() {
        Ok(device) => format!("Embree {} ({})", dotted(device.version()), embree::isa()),
        Err(e) => format!("Embree: {e}"),
    };
    format!("{embree}\nobvhs {}", env!("METARENDER_OBVHS_VERSION"))
}

/// `MAJOR.MINOR.PATCH` of Embree's version number MAJOR·10000 + MINOR·100 + PATCH (the
/// encoding of `RTC_VERSION` in `rtcore_config.h`).
fn dotted(version: isize) -> String {
    format!(
        "{}.{}.{}",
        version / 10000,
        version / 100 % 100,
        version % 100
    )
}

#[cfg(test)]
mod version_tests {
    use super::dotted;

    #[test]
    fn dotted_splits_embree_version_numbers() {
        assert_eq!(dotted(40303), "4.3.3");
        assert_eq!(dotted(40400), "4.4.0");
        assert_eq!(dotted(41012), "4.10.12");
    }
}
