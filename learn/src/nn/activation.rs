//! Element-wise activations and their derivatives, expressed through the activation's output.

use crate::real::Real;
use serde::{Deserialize, Serialize};

/// An element-wise nonlinearity applied after a linear layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    /// `y = x` (plain heads).
    Identity,
    /// `y = max(x, 0)` (hidden layers, the paper's choice).
    Relu,
    /// `y = tanh(x)` (squashed deterministic actors).
    Tanh,
}

impl Activation {
    /// Applies the activation in place.
    #[inline]
    pub fn apply<T: Real>(self, values: &mut [T]) {
        match self {
            Activation::Identity => {}
            Activation::Relu => {
                let zero = T::zero_impl();
                // A select, not a branch: signs are random and mispredictions cost more than the
                // arithmetic. `v < 0` (rather than `!(v > 0)`) lets a NaN through to be caught.
                for v in values {
                    *v = if *v < zero { zero } else { *v };
                }
            }
            Activation::Tanh => {
                for v in values {
                    *v = v.tanh_();
                }
            }
        }
    }

    /// Multiplies `grad` by `dy/dx`, written in terms of the output `y` (both ReLU and tanh allow it,
    /// so the pre-activations need not be kept).
    #[inline]
    pub fn backprop<T: Real>(self, output: &[T], grad: &mut [T]) {
        debug_assert_eq!(output.len(), grad.len());
        match self {
            Activation::Identity => {}
            Activation::Relu => {
                let zero = T::zero_impl();
                for (g, &y) in grad.iter_mut().zip(output) {
                    *g = if y > zero { *g } else { zero };
                }
            }
            Activation::Tanh => {
                let one = T::one_impl();
                for (g, &y) in grad.iter_mut().zip(output) {
                    *g *= one - y * y;
                }
            }
        }
    }
}
