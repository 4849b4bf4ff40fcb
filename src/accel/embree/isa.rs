//! The instruction set Embree's kernels run with.

/// The instruction set Embree uses on this CPU, in Embree's names of its targets: `sse2`,
/// `sse4.2`, `avx`, `avx2` or `avx512` (`neon` on ARM).
///
/// Embree 4 has no device property for it (`rtcore_device.h` lists the version, packet widths,
/// geometry types and tasking system): at device creation it runs the widest of the targets it
/// was compiled for whose features the CPU and the OS support. This is that choice, with the
/// feature sets of Embree's `common/sys/sysinfo.h` (`SSE42` adds POPCNT, `AVX2` needs FMA3,
/// BMI1, BMI2, LZCNT and F16C, `AVX512` the F, DQ, CD, BW and VL subsets). The library that the
/// set-up script installs is compiled for all five targets (its kernels' namespaces
/// `sse2::` … `avx512::`); for a build of Embree compiled for fewer, it is an upper bound.
pub fn isa() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::is_x86_feature_detected as has;
        let sse42 = has!("sse4.2") && has!("popcnt");
        let avx = sse42 && has!("avx");
        let avx2 = avx
            && has!("f16c")
            && has!("avx2")
            && has!("fma")
            && has!("bmi1")
            && has!("bmi2")
            && has!("lzcnt");
        let avx512 = avx2
            && has!("avx512f")
            && has!("avx512dq")
            && has!("avx512cd")
            && has!("avx512bw")
            && has!("avx512vl");
        [
            (avx512, "avx512"),
            (avx2, "avx2"),
            (avx, "avx"),
            (sse42, "sse4.2"),
        ]
        .into_iter()
        .find_map(|(yes, name)| yes.then_some(name))
        .unwrap_or("sse2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        "neon"
    }
}
