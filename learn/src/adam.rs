//! Adam (Kingma & Ba 2015) over a flat parameter slice, with PyTorch's defaults and update form.
//!
//! `m ← β₁m + (1−β₁)g`, `v ← β₂v + (1−β₂)g²`, `θ ← θ − lr · (m/(1−β₁ᵗ)) / (√(v/(1−β₂ᵗ)) + ε)`.

use crate::error::{Error, Result};
use crate::real::Real;
use crate::vector_isa::VectorIsa;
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
        let norm2 = squared_norm(grads);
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
        let step = MomentStep { scale, beta1, beta2, eps, step_size: lr / bc1, bc2_sqrt: bc2.sqrt() };
        match crate::vector_isa::widest() {
            // SAFETY: `widest` reported the features each variant is compiled with.
            #[cfg(target_arch = "x86_64")]
            VectorIsa::Avx512 => unsafe { step.apply_avx512(params, grads, &mut self.m, &mut self.v) },
            #[cfg(target_arch = "x86_64")]
            VectorIsa::Avx2Fma => unsafe { step.apply_avx2(params, grads, &mut self.m, &mut self.v) },
            _ => step.apply(params, grads, &mut self.m, &mut self.v),
        }
        Ok(())
    }
}

/// `Σ g²` in f64, over 8 interleaved partial sums (a fixed order; one running sum would wait
/// on each addition).
fn squared_norm<T: Real>(grads: &[T]) -> f64 {
    let mut acc = [0.0f64; 8];
    let chunks = grads.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for (a, g) in acc.iter_mut().zip(c) {
            let g = g.to_f64();
            *a += g * g;
        }
    }
    let mut total: f64 = acc.iter().sum();
    for g in rest {
        total += g.to_f64() * g.to_f64();
    }
    total
}

/// The per-element Adam update with its constants.
struct MomentStep {
    scale: f64,
    beta1: f64,
    beta2: f64,
    eps: f64,
    step_size: f64,
    bc2_sqrt: f64,
}

impl MomentStep {
    /// Moments are kept in f32 as PyTorch does; the arithmetic is done in f64.
    #[inline(always)]
    fn apply<T: Real>(&self, params: &mut [T], grads: &[T], m: &mut [f32], v: &mut [f32]) {
        for ((p, &g), (m, v)) in params.iter_mut().zip(grads).zip(m.iter_mut().zip(v.iter_mut())) {
            let g = g.to_f64() * self.scale;
            let m_new = self.beta1 * *m as f64 + (1.0 - self.beta1) * g;
            let v_new = self.beta2 * *v as f64 + (1.0 - self.beta2) * g * g;
            *m = m_new as f32;
            *v = v_new as f32;
            let denom = (*v as f64).sqrt() / self.bc2_sqrt + self.eps;
            *p = T::from_f64(p.to_f64() - self.step_size * *m as f64 / denom);
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2,fma")]
    unsafe fn apply_avx512<T: Real>(&self, params: &mut [T], grads: &[T], m: &mut [f32], v: &mut [f32]) {
        self.apply(params, grads, m, v)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn apply_avx2<T: Real>(&self, params: &mut [T], grads: &[T], m: &mut [f32], v: &mut [f32]) {
        self.apply(params, grads, m, v)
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
    /// (the bounds are part of the method, `docs/ALGORITHMS.md#d5`: `log α` clipped to `[-10, 2]`).
    pub fn step(&mut self, grad: f64) -> Result<()> {
        let mut v = [self.value];
        self.adam.step(&mut v, &[grad])?;
        self.value = v[0].clamp(self.min, self.max);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The AVX variants of the element-wise update compute the same IEEE operations as the
    /// baseline loop: bit-identical parameters and moments.
    #[test]
    fn vector_variants_match_the_baseline_bit_for_bit() {
        let n = 1037;
        let grads: Vec<f32> = (0..n).map(|i| ((i * 7919 % 1000) as f32 - 500.0) * 1e-3).collect();
        let start: Vec<f32> = (0..n).map(|i| ((i * 104_729 % 997) as f32 - 498.0) * 1e-2).collect();
        let step = MomentStep { scale: 0.7, beta1: 0.9, beta2: 0.999, eps: 1e-8, step_size: 1e-3 / 0.1, bc2_sqrt: 0.001f64.sqrt() };
        type Update<'a> = &'a dyn Fn(&mut [f32], &mut [f32], &mut [f32]);
        let run = |variant: Update| {
            let (mut p, mut m, mut v) = (start.clone(), vec![0.01f32; n], vec![0.02f32; n]);
            for _ in 0..3 {
                variant(&mut p, &mut m, &mut v);
            }
            (p, m, v)
        };
        let baseline = run(&|p, m, v| step.apply(p, &grads, m, v));
        #[cfg(target_arch = "x86_64")]
        {
            let isa = crate::vector_isa::widest();
            if isa == VectorIsa::Avx512 {
                // SAFETY: the CPU has AVX-512F (checked).
                assert_eq!(run(&|p, m, v| unsafe { step.apply_avx512(p, &grads, m, v) }), baseline);
            }
            if isa != VectorIsa::Baseline {
                // SAFETY: the CPU has AVX2 and FMA (AVX-512F implies them).
                assert_eq!(run(&|p, m, v| unsafe { step.apply_avx2(p, &grads, m, v) }), baseline);
            }
        }
        assert!(baseline.0.iter().zip(&start).all(|(a, b)| a != b), "every parameter moved");
    }
}
