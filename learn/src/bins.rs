//! The discretisation grid of the decomposed policies: `N` bins on `[-1, 1]` per action dimension.
//!
//! Bin `n` maps to its centre `c_n = −1 + (2n + 1)/N` (`docs/ALGORITHMS.md#d1`: centres, not end
//! points), each bin covering a slice of width `2/N` (appendix A.4).

use crate::error::{Error, Result};

/// `N` equal bins on `[-1, 1]` with their centres.
#[derive(Clone, Debug, PartialEq)]
pub struct BinGrid {
    centres: Vec<f32>,
}

impl BinGrid {
    /// A grid of `n` bins; `n` must be at least 2.
    pub fn new(n: usize) -> Result<Self> {
        if n < 2 {
            return Err(Error::Config(format!("a bin grid needs at least 2 bins, got {n}")));
        }
        Ok(Self { centres: (0..n).map(|k| Self::centre_of(k, n) as f32).collect() })
    }

    /// `c_k = −1 + (2k + 1)/N`, in f64.
    pub fn centre_of(k: usize, n: usize) -> f64 {
        -1.0 + (2 * k + 1) as f64 / n as f64
    }

    /// Number of bins `N`.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// Always false: a grid has at least two bins.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// All centres, ascending.
    pub fn centres(&self) -> &[f32] {
        &self.centres
    }

    /// The centre of bin `k`.
    pub fn value(&self, k: usize) -> f32 {
        self.centres[k]
    }

    /// The bin containing `x ∈ [-1, 1]` (the upper end belongs to the last bin).
    pub fn index_of(&self, x: f32) -> usize {
        let n = self.len();
        let k = ((x as f64 + 1.0) * n as f64 / 2.0).floor();
        (k.max(0.0) as usize).min(n - 1)
    }
}
