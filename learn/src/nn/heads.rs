//! Output heads: the row-wise softmax of a decomposed `M × N` output and its gradients.
//!
//! A decomposed head outputs `M·N` values per sample, read as an `M × N` matrix stored row after
//! row (Figure 7 of the paper): entry `(m, n)` of sample `b` is element `b·M·N + m·N + n` of the
//! column-major `M·N × B` output. The plain head is the identity output activation and the
//! tanh-squashed head the tanh output activation of [`super::Mlp`].
//!
//! Log-probabilities are computed as `z − max − log Σ exp(z − max)`, so logits up to ±1e4 stay finite.

use crate::real::Real;

/// Per group of `group` consecutive logits: `probs = softmax`, `log_probs = log softmax`.
///
/// # Panics
/// If the lengths differ or are not a multiple of `group`.
#[track_caller]
pub fn softmax_groups<T: Real>(logits: &[T], group: usize, probs: &mut [T], log_probs: &mut [T]) {
    assert!(group > 0 && logits.len() % group == 0, "{} logits do not split into groups of {group}", logits.len());
    assert_eq!(probs.len(), logits.len(), "probability buffer length");
    assert_eq!(log_probs.len(), logits.len(), "log-probability buffer length");
    for ((z, p), lp) in logits.chunks_exact(group).zip(probs.chunks_exact_mut(group)).zip(log_probs.chunks_exact_mut(group)) {
        let max = z.iter().copied().fold(z[0], |a, b| if b > a { b } else { a });
        let mut sum = T::zero_impl();
        for (&zi, pi) in z.iter().zip(p.iter_mut()) {
            *pi = (zi - max).exp_();
            sum += *pi;
        }
        let log_sum = sum.ln_();
        for ((&zi, pi), li) in z.iter().zip(p.iter_mut()).zip(lp.iter_mut()) {
            *li = zi - max - log_sum;
            *pi = li.exp_();
        }
    }
}

/// Gradient through the softmax: `∂L/∂z = p ⊙ (g − ⟨p, g⟩)` per group, with `g = ∂L/∂p`.
///
/// # Panics
/// If the lengths differ or are not a multiple of `group`.
#[track_caller]
pub fn softmax_groups_backward<T: Real>(probs: &[T], grad_probs: &[T], group: usize, grad_logits: &mut [T]) {
    assert!(group > 0 && probs.len() % group == 0 && probs.len() == grad_probs.len() && probs.len() == grad_logits.len());
    for ((p, g), dz) in probs.chunks_exact(group).zip(grad_probs.chunks_exact(group)).zip(grad_logits.chunks_exact_mut(group)) {
        let mut inner = T::zero_impl();
        for (&pi, &gi) in p.iter().zip(g) {
            inner += pi * gi;
        }
        for ((&pi, &gi), d) in p.iter().zip(g).zip(dz.iter_mut()) {
            *d = pi * (gi - inner);
        }
    }
}

/// Gradient through the log-softmax: `∂L/∂z = g − p · Σ g` per group, with `g = ∂L/∂(log p)`.
///
/// # Panics
/// If the lengths differ or are not a multiple of `group`.
#[track_caller]
pub fn log_softmax_groups_backward<T: Real>(probs: &[T], grad_log_probs: &[T], group: usize, grad_logits: &mut [T]) {
    assert!(group > 0 && probs.len() % group == 0 && probs.len() == grad_log_probs.len() && probs.len() == grad_logits.len());
    for ((p, g), dz) in probs.chunks_exact(group).zip(grad_log_probs.chunks_exact(group)).zip(grad_logits.chunks_exact_mut(group)) {
        let mut total = T::zero_impl();
        for &gi in g {
            total += gi;
        }
        for ((&pi, &gi), d) in p.iter().zip(g).zip(dz.iter_mut()) {
            *d = gi - pi * total;
        }
    }
}
