//! A trained network: the online MLP, an optional Polyak-averaged target copy, its Adam and buffers.

use crate::adam::{Adam, AdamConfig};
use crate::error::{Error, Result};
use crate::nn::{Activation, InferScratch, Mlp, MlpCache};
use crate::soft_update::soft_update;
use crate::tensor_io::{TensorMut, TensorRef};
use faer::{MatMut, MatRef, Par};
use rand::Rng;

/// An MLP with its optimiser and (optionally) a target network, initialised as a copy.
#[derive(Clone, Debug)]
pub struct TrainedNet {
    /// The online network.
    pub net: Mlp,
    /// The target network `θ'`, where the algorithm has one.
    pub target: Option<Mlp>,
    adam: Adam,
    cache: MlpCache,
    infer: InferScratch,
    grads: Vec<f32>,
    out: Vec<f32>,
}

impl TrainedNet {
    /// A network `sizes` with ReLU hidden layers and the given output activation.
    pub fn new(sizes: &[usize], output: Activation, with_target: bool, adam: AdamConfig, rng: &mut impl Rng) -> Self {
        let net = Mlp::new(sizes, Activation::Relu, output, rng);
        let n = net.num_params();
        Self {
            target: with_target.then(|| net.clone()),
            net,
            adam: Adam::new(n, adam),
            cache: MlpCache::new(),
            infer: InferScratch::new(),
            grads: vec![0.0; n],
            out: Vec::new(),
        }
    }

    fn view<'a>(&self, x: &'a [f32]) -> MatRef<'a, f32> {
        let d = self.net.input_dim();
        assert_eq!(x.len() % d, 0, "input length {} is not a multiple of the input width {d}", x.len());
        MatRef::from_column_major_slice(x, d, x.len() / d)
    }

    /// Forward pass keeping activations for [`TrainedNet::step`]; returns the output (`out × B`).
    pub fn forward(&mut self, x: &[f32], par: Par) -> &[f32] {
        let v = self.view(x);
        self.net.forward(v, &mut self.cache, par);
        self.cache.output_slice()
    }

    /// Online forward pass without a backward pass (acting).
    pub fn infer(&mut self, x: &[f32], par: Par) -> &[f32] {
        let v = self.view(x);
        copy_out(self.net.infer(v, &mut self.infer, par), &mut self.out);
        &self.out
    }

    /// Target forward pass.
    ///
    /// # Panics
    /// If the network has no target.
    pub fn infer_target(&mut self, x: &[f32], par: Par) -> &[f32] {
        let v = self.view(x);
        let target = self.target.as_ref().expect("this network has no target copy");
        copy_out(target.infer(v, &mut self.infer, par), &mut self.out);
        &self.out
    }

    /// Backward from the last [`TrainedNet::forward`] with `∂J/∂output`, then one Adam step.
    /// `grad_input`, when given, receives `∂J/∂input`. `what` names the loss in errors.
    pub fn step(&mut self, grad_output: &[f32], grad_input: Option<&mut [f32]>, par: Par, what: &str) -> Result<()> {
        self.backward(grad_output, grad_input, par);
        self.adam.step(self.net.params_mut(), &self.grads).map_err(|_| Error::NonFinite { what: format!("{what} gradient") })
    }

    fn backward(&mut self, grad_output: &[f32], grad_input: Option<&mut [f32]>, par: Par) {
        let batch = self.cache.output_slice().len() / self.net.output_dim();
        let g = MatRef::from_column_major_slice(grad_output, self.net.output_dim(), batch);
        self.grads.fill(0.0);
        let gi = grad_input.map(|s| MatMut::from_column_major_slice_mut(s, self.net.input_dim(), batch));
        self.net.backward(&mut self.cache, g, &mut self.grads, gi, par);
    }

    /// `∂J/∂input` from the last [`TrainedNet::forward`], without parameter gradients or a step
    /// (`∂Q/∂a` for the actor losses).
    pub fn input_gradient(&mut self, grad_output: &[f32], grad_input: &mut [f32], par: Par) {
        let batch = self.cache.output_slice().len() / self.net.output_dim();
        let g = MatRef::from_column_major_slice(grad_output, self.net.output_dim(), batch);
        let gi = MatMut::from_column_major_slice_mut(grad_input, self.net.input_dim(), batch);
        self.net.backward_to_input(&mut self.cache, g, gi, par);
    }

    /// `θ' ← τ θ + (1 − τ) θ'`.
    ///
    /// # Panics
    /// If the network has no target.
    pub fn soft_update(&mut self, tau: f64) {
        let target = self.target.as_mut().expect("this network has no target copy");
        soft_update(target.params_mut(), self.net.params(), tau);
    }

    /// Adam's step count.
    pub fn adam_steps(&self) -> u64 {
        self.adam.steps()
    }

    /// Restores Adam's step count.
    pub fn set_adam_steps(&mut self, t: u64) {
        self.adam.set_steps(t);
    }

    /// Network, target and optimiser tensors, named under `prefix`.
    pub fn tensors(&self, prefix: &str) -> Vec<TensorRef<'_>> {
        let mut out = self.net.tensors(prefix);
        if let Some(t) = &self.target {
            out.extend(t.tensors(&format!("{prefix}_target")));
        }
        out.extend(self.adam.tensors(&format!("{prefix}_adam")));
        out
    }

    /// Load destinations matching [`TrainedNet::tensors`].
    pub fn tensors_mut(&mut self, prefix: &str) -> Vec<TensorMut<'_>> {
        let mut out = self.net.tensors_mut(prefix);
        if let Some(t) = &mut self.target {
            out.extend(t.tensors_mut(&format!("{prefix}_target")));
        }
        out.extend(self.adam.tensors_mut(&format!("{prefix}_adam")));
        out
    }
}

fn copy_out(m: MatRef<'_, f32>, out: &mut Vec<f32>) {
    out.clear();
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            out.push(m[(i, j)]);
        }
    }
}
