//! Entropy of the decomposed discrete policies, with the probability transfer of appendix A.4.
//!
//! A per-dimension distribution `p` over `N` bins of width `2/N` is read as a piecewise-constant
//! density of height `p_n · N/2` on `[-1, 1]`. Its (differential) entropy is
//!
//! ```text
//! H_m = −Σ_n p_n log(p_n · N/2) = H_discrete(p) − log(N/2)        (eq. 27, with the factor N/2)
//! ```
//!
//! `docs/ALGORITHMS.md#d2`: eq. 27 prints `2/N`; the appendix's own numbers need `N/2` and true
//! (not negated) entropies. With the transfer switched off, `H_m = H_discrete` (D4).

use crate::real::Real;

/// `log(N/2)` when the transfer is on, else 0: the offset between discrete and transferred entropy.
pub fn transfer_offset(n_bins: usize, transfer: bool) -> f64 {
    if transfer {
        (n_bins as f64 / 2.0).ln()
    } else {
        0.0
    }
}

/// `H_discrete(p) = −Σ p_n log p_n` of one distribution, from its log-probabilities.
pub fn discrete_entropy<T: Real>(probs: &[T], log_probs: &[T]) -> f64 {
    -probs.iter().zip(log_probs).map(|(p, lp)| p.to_f64() * lp.to_f64()).sum::<f64>()
}

/// The expected per-dimension entropy `E_{π_m}[H_m]` (eq. 27) of one distribution.
pub fn expected_entropy<T: Real>(probs: &[T], log_probs: &[T], transfer: bool) -> f64 {
    discrete_entropy(probs, log_probs) - transfer_offset(probs.len(), transfer)
}

/// The entropy term of one sampled bin: `−log(p_n · N/2)` (eq. 25a with the transfer), from `log p_n`.
pub fn sampled_entropy(log_prob: f64, n_bins: usize, transfer: bool) -> f64 {
    -log_prob - transfer_offset(n_bins, transfer)
}
