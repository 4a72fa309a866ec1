//! Which instruction-set path the CPU kernels take on this machine. The
//! Wilson-θ step and the CPU transform pick their AVX2+FMA or scalar loops
//! by the same rule, and the two paths agree to rounding, not bit for bit:
//! shards merged into one study record it, so results from different
//! paths are never mixed silently.

/// True when the AVX2+FMA kernels run here (x86-64 with both features).
pub fn avx2_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The kernels' path, as recorded in shard records: `avx2+fma` or `scalar`.
pub fn kernel_path() -> &'static str {
    if avx2_fma() {
        "avx2+fma"
    } else {
        "scalar"
    }
}
