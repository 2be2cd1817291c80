//! Shared proptest strategies and helpers: all randomness of the tests comes from these.
#![allow(dead_code)]

use learn::nn::{Activation, Mlp};
use learn::rng::{seeded, SeededRng};
use proptest::prelude::*;
use rand::Rng;

/// Layer sizes of a small network: input, 1–3 hidden layers, output.
pub fn layer_sizes(max_width: usize) -> impl Strategy<Value = Vec<usize>> {
    (1usize..=3).prop_flat_map(move |hidden| proptest::collection::vec(1usize..=max_width, hidden + 2))
}

/// A seed for the generator that fills weights and inputs.
pub fn seed() -> impl Strategy<Value = u64> {
    any::<u64>()
}

/// A hidden activation.
pub fn hidden_activation() -> impl Strategy<Value = Activation> {
    prop_oneof![Just(Activation::Relu), Just(Activation::Tanh)]
}

/// A random network in `f64` with weights scaled up so that activations are far from trivial.
pub fn random_mlp_f64(sizes: &[usize], hidden: Activation, output: Activation, rng: &mut SeededRng) -> Mlp<f64> {
    let mut mlp = Mlp::<f64>::new(sizes, hidden, output, rng);
    for p in mlp.params_mut() {
        *p *= 1.5;
    }
    mlp
}

/// `n` values from `U(-scale, scale)`.
pub fn uniform_vec(n: usize, scale: f64, rng: &mut SeededRng) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(-scale..scale)).collect()
}

/// A generator from a proptest-drawn seed.
pub fn rng(seed: u64) -> SeededRng {
    seeded(seed)
}

/// `|a − b| ≤ rel · max(|a|, |b|) + abs`.
pub fn close(a: f64, b: f64, rel: f64, abs: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + abs
}
