//! The one matrix product of the crate: faer's `matmul`, split over threads in blocks of the
//! output, followed by clearing the wide vector registers' upper halves.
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
///
/// With several threads, a product of at least [`SPLIT_MIN_MACS`] multiply-adds is cut into one
/// block of `dst` per thread (along its longer side), each a sequential product on rayon's pool:
/// the networks' products (256 × 256 × 256 at the paper's sizes) are too small for faer's own
/// parallel blocking to pay, and the blocks need no reduction: each element is the same sequence
/// of multiply-adds as in the sequential product (tested to the bit).
#[track_caller]
pub fn matmul<T: Real>(dst: MatMut<'_, T>, accum: Accum, lhs: MatRef<'_, T>, rhs: MatRef<'_, T>, alpha: T, par: Par) {
    let threads = match par {
        Par::Seq => 1,
        Par::Rayon(n) => n.get(),
    };
    if threads >= 2 && dst.nrows().saturating_mul(dst.ncols()).saturating_mul(lhs.ncols()) >= SPLIT_MIN_MACS {
        split_product(dst, accum, lhs, rhs, alpha, threads);
    } else {
        sequential_product(dst, accum, lhs, rhs, alpha);
    }
}

/// The smallest product (in multiply-adds) worth splitting over threads: about 20 µs of work a
/// thread, against a few microseconds to hand a block to another thread.
pub const SPLIT_MIN_MACS: usize = 1 << 22;

/// The product as `parts` blocks of `dst`, split in halves recursively.
fn split_product<T: Real>(dst: MatMut<'_, T>, accum: Accum, lhs: MatRef<'_, T>, rhs: MatRef<'_, T>, alpha: T, parts: usize) {
    if parts < 2 {
        return sequential_product(dst, accum, lhs, rhs, alpha);
    }
    let first = parts / 2;
    if dst.ncols() >= dst.nrows() {
        let mid = dst.ncols() * first / parts;
        let (d0, d1) = dst.split_at_col_mut(mid);
        let (r0, r1) = rhs.split_at_col(mid);
        rayon::join(|| split_product(d0, accum, lhs, r0, alpha, first), || split_product(d1, accum, lhs, r1, alpha, parts - first));
    } else {
        let mid = dst.nrows() * first / parts;
        let (d0, d1) = dst.split_at_row_mut(mid);
        let (l0, l1) = lhs.split_at_row(mid);
        rayon::join(|| split_product(d0, accum, l0, rhs, alpha, first), || split_product(d1, accum, l1, rhs, alpha, parts - first));
    }
}

fn sequential_product<T: Real>(dst: MatMut<'_, T>, accum: Accum, lhs: MatRef<'_, T>, rhs: MatRef<'_, T>, alpha: T) {
    faer::linalg::matmul::matmul(dst, accum, lhs, rhs, alpha, Par::Seq);
    // On the thread that ran the product: its upper register state is what needs clearing.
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

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    /// A product split over threads (along columns, along rows where `dst` is tall, over uneven
    /// numbers of blocks) gives the sequential product's bits: each block is the same sequence of
    /// multiply-adds per element.
    #[test]
    fn split_products_equal_the_sequential_one() {
        let shapes = [(256, 256, 256), (512, 64, 128), (96, 300, 200), (2048, 48, 64)];
        for ((rows, inner, cols), threads) in shapes.into_iter().flat_map(|shape| [2, 3, 4].map(|t| (shape, t))) {
            assert!(rows * inner * cols >= SPLIT_MIN_MACS, "{rows}×{inner}×{cols} would not be split");
            let lhs = Mat::<f32>::from_fn(rows, inner, |i, j| ((i * 7 + j * 13) % 29) as f32 / 29.0 - 0.5);
            let rhs = Mat::<f32>::from_fn(inner, cols, |i, j| ((i * 11 + j * 5) % 31) as f32 / 31.0 - 0.5);
            let product = |par| {
                let mut dst = Mat::<f32>::from_fn(rows, cols, |i, j| (i + j) as f32 / 1000.0);
                matmul(dst.as_mut(), Accum::Add, lhs.as_ref(), rhs.as_ref(), 0.5, par);
                dst
            };
            let (seq, split) = (product(Par::Seq), product(Par::rayon(threads)));
            let differing = (0..cols)
                .flat_map(|j| (0..rows).map(move |i| (i, j)))
                .filter(|&(i, j)| seq[(i, j)].to_bits() != split[(i, j)].to_bits())
                .count();
            assert_eq!(differing, 0, "{rows}×{inner}×{cols} over {threads} threads: {differing} values differ from the sequential product");
        }
    }
}
