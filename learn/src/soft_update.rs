//! Polyak averaging of target parameters and plain copies.

use crate::real::Real;

/// `target ← τ·online + (1 − τ)·target`, element-wise.
///
/// # Panics
/// If the lengths differ or `τ ∉ [0, 1]`.
#[track_caller]
pub fn soft_update<T: Real>(target: &mut [T], online: &[T], tau: f64) {
    assert_eq!(target.len(), online.len(), "target and online networks differ in size");
    assert!((0.0..=1.0).contains(&tau), "τ = {tau} is outside [0, 1]");
    let t = T::from_f64(tau);
    let keep = T::from_f64(1.0 - tau);
    for (x, &y) in target.iter_mut().zip(online) {
        *x = t * y + keep * *x;
    }
}

/// `target ← online`.
///
/// # Panics
/// If the lengths differ.
#[track_caller]
pub fn hard_update<T: Real>(target: &mut [T], online: &[T]) {
    target.copy_from_slice(online);
}
