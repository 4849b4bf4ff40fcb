//! The long version (`metarender --version`): the program's version and those of the two
//! ray-tracing libraries, with the instruction set Embree runs on, since throughput and bug
//! reports depend on all three.

use crate::accel::embree::{Device, isa};

/// The text after `metarender ` in `--version`:
///
/// ```text
/// 0.1.0
/// Embree 4.3.3 (avx2)
/// obvhs 0.4.0
/// ```
///
/// Embree's version is the loaded library's (`RTC_DEVICE_PROPERTY_VERSION` of a device made for
/// the purpose), not the headers' at build time; obvhs's is the one Cargo.lock resolved (it is
/// compiled in). When no Embree device can be made, its line says why.
pub fn long_version() -> String {
    let embree = match Device::new() {
        Ok(device) => format!("Embree {} ({})", dotted(device.version()), isa()),
        Err(e) => format!("Embree: {e}"),
    };
    format!(
        "{}\n{embree}\nobvhs {}",
        env!("CARGO_PKG_VERSION"),
        env!("METARENDER_OBVHS_VERSION")
    )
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
mod tests {
    use super::dotted;

    #[test]
    fn dotted_splits_embree_version_numbers() {
        assert_eq!(dotted(40303), "4.3.3");
        assert_eq!(dotted(40400), "4.4.0");
        assert_eq!(dotted(41012), "4.10.12");
    }
}
