//! Adam (Kingma & Ba 2015) over a flat parameter slice, with PyTorch's defaults and update form.
//!
//! `m ← β₁m + (1−β₁)g`, `v ← β₂v + (1−β₂)g²`, `θ ← θ − lr · (m/(1−β₁ᵗ)) / (√(v/(1−β₂ᵗ)) + ε)`.

use crate::error::{Error, Result};
use crate::real::Real;
use serde::{Deserialize, Serialize};

/// Adam hyperparameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AdamConfig {
    /// Learning rate (default: 1e-3).
    pub lr: f64,
    /// First-moment decay β₁ (default: 0.9).
    pub beta1: f64,
    /// Second-moment decay β₂ (default: 0.999).
    pub beta2: f64,
    /// Denominator offset ε (default: 1e-8).
    pub eps: f64,
    /// Rescale the gradient to at most this global L2 norm before the step (default: none).
    pub max_grad_norm: Option<f64>,
}

impl Default for AdamConfig {
    fn default() -> Self {
        Self { lr: 1e-3, beta1: 0.9, beta2: 0.999, eps: 1e-8, max_grad_norm: None }
    }
}

impl AdamConfig {
    /// The defaults with learning rate `lr`.
    pub fn with_lr(lr: f64) -> Self {
        Self { lr, ..Self::default() }
    }
}

/// Adam's state for one parameter vector.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Adam {
    /// Hyperparameters.
    pub config: AdamConfig,
    m: Vec<f32>,
    v: Vec<f32>,
    t: u64,
}

impl Adam {
    /// Fresh moments for `n` parameters.
    pub fn new(n: usize, config: AdamConfig) -> Self {
        Self { config, m: vec![0.0; n], v: vec![0.0; n], t: 0 }
    }

    /// Number of steps taken.
    pub fn steps(&self) -> u64 {
        self.t
    }

    /// Sets the step count (restoring a checkpoint).
    pub fn set_steps(&mut self, t: u64) {
        self.t = t;
    }

    /// The first and second moments, for checkpoints, named `{prefix}.m` and `{prefix}.v`.
    pub fn tensors(&self, prefix: &str) -> Vec<crate::tensor_io::TensorRef<'_>> {
        vec![(format!("{prefix}.m"), vec![self.m.len()], &self.m[..]), (format!("{prefix}.v"), vec![self.v.len()], &self.v[..])]
    }

    /// Load destinations matching [`Adam::tensors`].
    pub fn tensors_mut(&mut self, prefix: &str) -> Vec<crate::tensor_io::TensorMut<'_>> {
        let n = self.m.len();
        vec![(format!("{prefix}.m"), vec![n], &mut self.m[..]), (format!("{prefix}.v"), vec![n], &mut self.v[..])]
    }

    /// One update of `params` with gradient `grads`.
    ///
    /// A non-finite gradient is an error and leaves parameters and moments untouched.
    ///
    /// # Panics
    /// If the lengths differ from the optimiser's.
    #[track_caller]
    pub fn step<T: Real>(&mut self, params: &mut [T], grads: &[T]) -> Result<()> {
        assert_eq!(params.len(), self.m.len(), "Adam was built for {} parameters, got {}", self.m.len(), params.len());
        assert_eq!(grads.len(), self.m.len(), "Adam was built for {} gradients, got {}", self.m.len(), grads.len());
        let mut norm2 = 0.0f64;
        for g in grads {
            let g = g.to_f64();
            norm2 += g * g;
        }
        if !norm2.is_finite() {
            return Err(Error::NonFinite { what: "gradient passed to Adam".into() });
        }
        let scale = match self.config.max_grad_norm {
            Some(max) if norm2.sqrt() > max => max / norm2.sqrt(),
            _ => 1.0,
        };
        self.t += 1;
        let AdamConfig { lr, beta1, beta2, eps, .. } = self.config;
        let bc1 = 1.0 - beta1.powi(self.t as i32);
        let bc2 = 1.0 - beta2.powi(self.t as i32);
        let step_size = lr / bc1;
        let bc2_sqrt = bc2.sqrt();
        for ((p, &g), (m, v)) in params.iter_mut().zip(grads).zip(self.m.iter_mut().zip(self.v.iter_mut())) {
            // Moments are kept in f32 as PyTorch does; the arithmetic is done in f64.
            let g = g.to_f64() * scale;
            let m_new = beta1 * *m as f64 + (1.0 - beta1) * g;
            let v_new = beta2 * *v as f64 + (1.0 - beta2) * g * g;
            *m = m_new as f32;
            *v = v_new as f32;
            let denom = (*v as f64).sqrt() / bc2_sqrt + eps;
            *p = T::from_f64(p.to_f64() - step_size * *m as f64 / denom);
        }
        Ok(())
    }
}

/// A scalar parameter with its own Adam and bounds: SAC's and SD2PC's temperature `log α`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoundedScalar {
    value: f64,
    /// Smallest allowed value.
    pub min: f64,
    /// Largest allowed value.
    pub max: f64,
    adam: Adam,
}

impl BoundedScalar {
    /// A scalar starting at `value`, kept inside `[min, max]` after every step.
    pub fn new(value: f64, min: f64, max: f64, config: AdamConfig) -> Result<Self> {
        if !(min <= value && value <= max) {
            return Err(Error::Config(format!("initial value {value} is outside its bounds [{min}, {max}]")));
        }
        Ok(Self { value, min, max, adam: Adam::new(1, config) })
    }

    /// The current value.
    pub fn value(&self) -> f64 {
        self.value
    }

    /// One Adam step with gradient `grad`, then the projection onto `[min, max]`
    /// (the bounds are part of the method, ALGORITHMS.md: `log α` clipped to `[-10, 2]`).
    pub fn step(&mut self, grad: f64) -> Result<()> {
        let mut v = [self.value];
        self.adam.step(&mut v, &[grad])?;
        self.value = v[0].clamp(self.min, self.max);
        Ok(())
    }
}
