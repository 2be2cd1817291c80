//! The one matrix product of the crate: faer's `matmul`, followed by clearing the wide vector
//! registers' upper halves.
//!
//! faer's kernels use AVX/AVX-512 and return with the upper register state dirty. The rest of the
//! crate is compiled for baseline x86-64 (SSE), and on current Intel cores every SSE instruction
//! executed in that state pays a merge penalty: `expf` measured ~5 ns per call before the first
//! product and ~170 ns after it (`cargo bench --bench mlp` prints both), which made the softmax
//! heads a quarter of an SD2PC update.
//! `vzeroupper` after each product restores full speed; it changes no values.

use crate::real::Real;
use faer::{Accum, MatMut, MatRef, Par};

/// `dst ← alpha·lhs·rhs` (`Accum::Replace`) or `dst += alpha·lhs·rhs` (`Accum::Add`).
#[track_caller]
pub fn matmul<T: Real>(dst: MatMut<'_, T>, accum: Accum, lhs: MatRef<'_, T>, rhs: MatRef<'_, T>, alpha: T, par: Par) {
    faer::linalg::matmul::matmul(dst, accum, lhs, rhs, alpha, par);
    clear_upper_vector_state();
}

/// Issues `vzeroupper` where the CPU has AVX (a no-op elsewhere).
#[inline]
fn clear_upper_vector_state() {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the instruction exists on this CPU (checked above) and only clears bits that
        // no live value of this function's callers occupies across the call.
        unsafe { zero_upper() }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn zero_upper() {
    std::arch::x86_64::_mm256_zeroupper();
}
