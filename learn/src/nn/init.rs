//! Parameter initialisation as PyTorch's `nn.Linear` default.
//!
//! `nn.Linear.reset_parameters` uses Kaiming-uniform with `a = √5`, which works out to
//! `U(−1/√fan_in, 1/√fan_in)` for the weights, and the same bound for the biases.

use crate::real::Real;
use rand::Rng;

/// The bound `1/√fan_in` of PyTorch's default `nn.Linear` initialisation.
pub fn linear_init_bound(fan_in: usize) -> f64 {
    assert!(fan_in > 0, "a linear layer needs at least one input");
    1.0 / (fan_in as f64).sqrt()
}

/// Fills `values` with independent draws from `U(−bound, bound)`.
pub fn fill_uniform<T: Real>(values: &mut [T], bound: f64, rng: &mut impl Rng) {
    for v in values {
        *v = T::from_f64(rng.random_range(-bound..bound));
    }
}
