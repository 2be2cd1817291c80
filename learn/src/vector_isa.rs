//! Which vector extension the hot element-wise kernels run with, chosen at run time.
//!
//! The crate is compiled for baseline x86-64 so the binary runs anywhere; the few loops that
//! dominate an update (the coordinate-variant sweep, Adam) are compiled a second and third time
//! with `#[target_feature]` and dispatched on [`widest`]. The variants compute the same IEEE
//! operations (fused multiply-adds only where a kernel asks for them), so a run is reproducible
//! on one machine.

/// A vector instruction set the kernels have a variant for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VectorIsa {
    /// AVX-512F (with AVX2 and FMA).
    Avx512,
    /// AVX2 with FMA.
    Avx2Fma,
    /// Baseline x86-64 (SSE2), or any other architecture.
    Baseline,
}

/// The widest of [`VectorIsa`] this CPU supports.
pub fn widest() -> VectorIsa {
    [VectorIsa::Avx512, VectorIsa::Avx2Fma].into_iter().find(|&isa| supports(isa)).unwrap_or(VectorIsa::Baseline)
}

/// Whether this CPU has every feature `isa`'s variants are compiled with (the AVX-512 ones enable
/// AVX2 and FMA too).
pub fn supports(isa: VectorIsa) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        let avx2_fma = std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma");
        match isa {
            VectorIsa::Baseline => true,
            VectorIsa::Avx2Fma => avx2_fma,
            VectorIsa::Avx512 => avx2_fma && std::arch::is_x86_feature_detected!("avx512f"),
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        isa == VectorIsa::Baseline
    }
}
