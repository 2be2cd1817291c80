//! The multilayer perceptron: flat parameters, batched forward and backward over features × batch columns.
//!
//! Layer `l` computes `Y_l = act_l(W_l X_l + b_l 1ᵀ)` with `X_l` of shape `in × B` (one sample per column).
//! Backward, with `Δ_l = ∂L/∂(W_l X_l + b)`:  `∂L/∂W_l = Δ_l X_lᵀ`, `∂L/∂b_l = Δ_l 1`, `∂L/∂X_l = W_lᵀ Δ_l`.
//!
//! All parameters live in one contiguous vector, layer after layer, each weight stored row-major
//! `out × in` (PyTorch's `nn.Linear.weight` layout) followed by its bias, so that Adam, Polyak
//! averaging, copying and saving each work on one slice.

use super::activation::Activation;
use super::gemm::matmul;
use super::init::{fill_uniform, linear_init_bound};
use crate::real::Real;
use faer::{Accum, MatMut, MatRef, Par};
use rand::Rng;
use std::ops::Range;

/// A fully connected network with one activation for the hidden layers and one for the output.
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp<T: Real = f32> {
    sizes: Vec<usize>,
    hidden: Activation,
    output: Activation,
    params: Vec<T>,
    offsets: Vec<usize>,
}

/// The activations of one forward pass, kept for the backward pass, plus its scratch.
///
/// Reused across calls: buffers grow to the largest batch seen and are never shrunk.
#[derive(Clone, Debug, Default)]
pub struct MlpCache<T: Real = f32> {
    batch: usize,
    acts: Vec<Vec<T>>,
    delta: Vec<T>,
    delta_next: Vec<T>,
}

impl<T: Real> MlpCache<T> {
    /// An empty cache; the first forward pass sizes it.
    pub fn new() -> Self {
        Self { batch: 0, acts: Vec::new(), delta: Vec::new(), delta_next: Vec::new() }
    }

    /// The network output of the last forward pass, `out × B`.
    pub fn output(&self) -> MatRef<'_, T> {
        let last = self.acts.last().expect("no forward pass has been run on this cache");
        let rows = last.len() / self.batch.max(1);
        MatRef::from_column_major_slice(last, rows, self.batch)
    }

    /// The network output of the last forward pass as a contiguous column-major slice.
    pub fn output_slice(&self) -> &[T] {
        self.acts.last().expect("no forward pass has been run on this cache")
    }

    fn prepare(&mut self, sizes: &[usize], batch: usize) {
        self.batch = batch;
        self.acts.resize_with(sizes.len(), Vec::new);
        for (a, &n) in self.acts.iter_mut().zip(sizes) {
            a.resize(n * batch, T::zero_impl());
        }
    }
}

/// Two reusable buffers for the forward-only path ([`Mlp::infer`]) of target networks.
#[derive(Clone, Debug, Default)]
pub struct InferScratch<T: Real = f32> {
    input: Vec<T>,
    a: Vec<T>,
    b: Vec<T>,
}

impl<T: Real> InferScratch<T> {
    /// Empty scratch; grows on first use.
    pub fn new() -> Self {
        Self { input: Vec::new(), a: Vec::new(), b: Vec::new() }
    }
}

impl<T: Real> Mlp<T> {
    /// A network with layer widths `sizes` (input first, output last), initialised as PyTorch's
    /// `nn.Linear` does: every weight and bias from `U(−1/√fan_in, 1/√fan_in)`.
    ///
    /// # Panics
    /// If `sizes` has fewer than two entries or any width is zero.
    #[track_caller]
    pub fn new(sizes: &[usize], hidden: Activation, output: Activation, rng: &mut impl Rng) -> Self {
        let mut mlp = Self::zeros(sizes, hidden, output);
        for l in 0..mlp.num_layers() {
            let bound = linear_init_bound(sizes[l]);
            let (w, b) = mlp.layer_ranges(l);
            fill_uniform(&mut mlp.params[w], bound, rng);
            fill_uniform(&mut mlp.params[b], bound, rng);
        }
        mlp
    }

    /// A network of the given shape with every parameter zero.
    ///
    /// # Panics
    /// If `sizes` has fewer than two entries or any width is zero.
    #[track_caller]
    pub fn zeros(sizes: &[usize], hidden: Activation, output: Activation) -> Self {
        assert!(sizes.len() >= 2, "an MLP needs an input and an output size, got {sizes:?}");
        assert!(sizes.iter().all(|&s| s > 0), "MLP layer sizes must be positive, got {sizes:?}");
        let mut offsets = Vec::with_capacity(sizes.len());
        let mut n = 0;
        for w in sizes.windows(2) {
            offsets.push(n);
            n += w[0] * w[1] + w[1];
        }
        offsets.push(n);
        Self { sizes: sizes.to_vec(), hidden, output, params: vec![T::zero_impl(); n], offsets }
    }

    /// Layer widths, input first.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }
    /// Width of the input.
    pub fn input_dim(&self) -> usize {
        self.sizes[0]
    }
    /// Width of the output.
    pub fn output_dim(&self) -> usize {
        *self.sizes.last().unwrap()
    }
    /// Number of linear layers.
    pub fn num_layers(&self) -> usize {
        self.sizes.len() - 1
    }
    /// Activation of the hidden layers.
    pub fn hidden_activation(&self) -> Activation {
        self.hidden
    }
    /// Activation of the output layer.
    pub fn output_activation(&self) -> Activation {
        self.output
    }
    /// All parameters, layer by layer (weight row-major `out × in`, then bias).
    pub fn params(&self) -> &[T] {
        &self.params
    }
    /// All parameters, mutable.
    pub fn params_mut(&mut self) -> &mut [T] {
        &mut self.params
    }
    /// Total number of parameters.
    pub fn num_params(&self) -> usize {
        self.params.len()
    }

    /// Index ranges of layer `l`'s weight and bias inside [`Mlp::params`].
    pub fn layer_ranges(&self, l: usize) -> (Range<usize>, Range<usize>) {
        let (i, o) = (self.sizes[l], self.sizes[l + 1]);
        let start = self.offsets[l];
        (start..start + i * o, start + i * o..start + i * o + o)
    }

    /// Layer `l`'s weight as an `out × in` matrix view.
    pub fn weight(&self, l: usize) -> MatRef<'_, T> {
        let (w, _) = self.layer_ranges(l);
        MatRef::from_row_major_slice(&self.params[w], self.sizes[l + 1], self.sizes[l])
    }

    /// Layer `l`'s bias.
    pub fn bias(&self, l: usize) -> &[T] {
        let (_, b) = self.layer_ranges(l);
        &self.params[b]
    }

    /// The same network with its parameters converted to another scalar type.
    pub fn cast<U: Real>(&self) -> Mlp<U> {
        Mlp {
            sizes: self.sizes.clone(),
            hidden: self.hidden,
            output: self.output,
            params: self.params.iter().map(|&p| U::from_f64(p.to_f64())).collect(),
            offsets: self.offsets.clone(),
        }
    }

    fn activation_of(&self, l: usize) -> Activation {
        if l + 1 == self.num_layers() {
            self.output
        } else {
            self.hidden
        }
    }

    /// Computes layer `l` on `x` (`in × batch`, column-major, contiguous) into `out`
    /// (`out × batch`); applies the layer's activation when `activate`.
    pub(crate) fn apply_layer(&self, l: usize, x: &[T], batch: usize, out: &mut [T], activate: bool, par: Par) {
        let (i, o) = (self.sizes[l], self.sizes[l + 1]);
        debug_assert_eq!(x.len(), i * batch);
        debug_assert_eq!(out.len(), o * batch);
        let bias = self.bias(l);
        if o == 1 {
            // A 1 × B product destination is slow in faer: a dot product per column instead.
            let (w, _) = self.layer_ranges(l);
            let w = &self.params[w];
            for (y, col) in out.iter_mut().zip(x.chunks_exact(i)) {
                *y = bias[0] + dot(w, col);
            }
        } else {
            let x = MatRef::from_column_major_slice(x, i, batch);
            let dst = MatMut::from_column_major_slice_mut(out, o, batch);
            matmul(dst, Accum::Replace, self.weight(l), x, T::one_impl(), par);
            for col in out.chunks_exact_mut(o) {
                for (y, &b) in col.iter_mut().zip(bias) {
                    *y += b;
                }
            }
        }
        if activate {
            self.activation_of(l).apply(out);
        }
    }

    /// Batched forward pass keeping every layer's activation in `cache` for [`Mlp::backward`].
    /// Returns the output, `out × B`.
    ///
    /// # Panics
    /// If `input` does not have [`Mlp::input_dim`] rows.
    #[track_caller]
    pub fn forward<'c>(&self, input: MatRef<'_, T>, cache: &'c mut MlpCache<T>, par: Par) -> MatRef<'c, T> {
        assert_eq!(input.nrows(), self.input_dim(), "MLP input has {} rows, expected {}", input.nrows(), self.input_dim());
        let batch = input.ncols();
        cache.prepare(&self.sizes, batch);
        copy_to_column_major(input, &mut cache.acts[0]);
        for l in 0..self.num_layers() {
            let (head, tail) = cache.acts.split_at_mut(l + 1);
            self.apply_layer(l, &head[l], batch, &mut tail[0], true, par);
        }
        cache.output()
    }

    /// Forward pass that keeps nothing for a backward pass (target networks, acting).
    /// Returns the output, `out × B`, valid until the scratch is reused.
    ///
    /// # Panics
    /// If `input` does not have [`Mlp::input_dim`] rows.
    #[track_caller]
    pub fn infer<'s>(&self, input: MatRef<'_, T>, scratch: &'s mut InferScratch<T>, par: Par) -> MatRef<'s, T> {
        assert_eq!(input.nrows(), self.input_dim(), "MLP input has {} rows, expected {}", input.nrows(), self.input_dim());
        let batch = input.ncols();
        scratch.input.resize(input.nrows() * batch, T::zero_impl());
        copy_to_column_major(input, &mut scratch.input);
        let InferScratch { input: x0, a, b } = scratch;
        for l in 0..self.num_layers() {
            let (src, dst): (&[T], &mut Vec<T>) = match l {
                0 => (&x0[..], &mut *a),
                l if l % 2 == 1 => (&a[..], &mut *b),
                _ => (&b[..], &mut *a),
            };
            dst.resize(self.sizes[l + 1] * batch, T::zero_impl());
            self.apply_layer(l, src, batch, dst, true, par);
        }
        let out = if self.num_layers() % 2 == 1 { &scratch.a } else { &scratch.b };
        MatRef::from_column_major_slice(out, self.output_dim(), batch)
    }

    /// Backward pass through the activations of the last [`Mlp::forward`] on `cache`.
    ///
    /// `grad_output` is `∂L/∂Y` of the network output (`out × B`). The parameter gradient is
    /// **added** to `grads` (laid out as [`Mlp::params`]); `∂L/∂X` of the input is written to
    /// `grad_input` when given (the actor losses need `∂Q/∂a`).
    ///
    /// # Panics
    /// If the shapes do not match the cached forward pass or `grads` has the wrong length.
    #[track_caller]
    pub fn backward(
        &self,
        cache: &mut MlpCache<T>,
        grad_output: MatRef<'_, T>,
        grads: &mut [T],
        grad_input: Option<MatMut<'_, T>>,
        par: Par,
    ) {
        assert_eq!(grads.len(), self.num_params(), "gradient buffer has {} entries, expected {}", grads.len(), self.num_params());
        self.backward_impl(cache, grad_output, Some(grads), grad_input, par);
    }

    /// `∂L/∂X` only, skipping the parameter gradients (the actor losses need `∂Q/∂a` of a critic
    /// that they must not train): a third less work than [`Mlp::backward`].
    ///
    /// # Panics
    /// If the shapes do not match the cached forward pass.
    #[track_caller]
    pub fn backward_to_input(&self, cache: &mut MlpCache<T>, grad_output: MatRef<'_, T>, grad_input: MatMut<'_, T>, par: Par) {
        self.backward_impl(cache, grad_output, None, Some(grad_input), par);
    }

    #[track_caller]
    fn backward_impl(
        &self,
        cache: &mut MlpCache<T>,
        grad_output: MatRef<'_, T>,
        mut grads: Option<&mut [T]>,
        grad_input: Option<MatMut<'_, T>>,
        par: Par,
    ) {
        let batch = cache.batch;
        assert_eq!(
            (grad_output.nrows(), grad_output.ncols()),
            (self.output_dim(), batch),
            "output gradient shape does not match the cached forward pass"
        );
        let MlpCache { acts, delta, delta_next, .. } = cache;
        delta.resize(self.output_dim() * batch, T::zero_impl());
        copy_to_column_major(grad_output, delta);
        self.output.backprop(&acts[self.num_layers()], delta);
        let mut grad_input = grad_input;
        for l in (0..self.num_layers()).rev() {
            let (i, o) = (self.sizes[l], self.sizes[l + 1]);
            let (wr, br) = self.layer_ranges(l);
            let x = MatRef::from_column_major_slice(&acts[l], i, batch);
            let d = MatRef::from_column_major_slice(&delta[..], o, batch);
            if let Some(grads) = grads.as_deref_mut() {
                // ∂L/∂W (row-major out × in is column-major in × out) += X Δᵀ
                let gw = MatMut::from_column_major_slice_mut(&mut grads[wr.clone()], i, o);
                matmul(gw, Accum::Add, x, d.transpose(), T::one_impl(), par);
                let gb = &mut grads[br];
                for col in delta.chunks_exact(o) {
                    for (g, &v) in gb.iter_mut().zip(col) {
                        *g += v;
                    }
                }
            }
            if l == 0 && grad_input.is_none() {
                break;
            }
            // ∂L/∂X = Wᵀ Δ; Wᵀ is the row-major weight read column-major.
            delta_next.resize(i * batch, T::zero_impl());
            let wt = MatRef::from_column_major_slice(&self.params[wr], i, o);
            let dst = MatMut::from_column_major_slice_mut(&mut delta_next[..], i, batch);
            matmul(dst, Accum::Replace, wt, d, T::one_impl(), par);
            if l > 0 {
                self.hidden.backprop(&acts[l], delta_next);
                std::mem::swap(delta, delta_next);
            } else if let Some(gi) = grad_input.as_mut() {
                assert_eq!((gi.nrows(), gi.ncols()), (i, batch), "input gradient has the wrong shape");
                let src = MatRef::from_column_major_slice(&delta_next[..], i, batch);
                gi.copy_from(src);
            }
        }
    }
}

/// `Σ a_k b_k` with eight independent accumulators, so the compiler can vectorise it.
#[inline]
pub(crate) fn dot<T: Real>(a: &[T], b: &[T]) -> T {
    debug_assert_eq!(a.len(), b.len());
    let mut acc = [T::zero_impl(); 8];
    let (ac, ar) = a.split_at(a.len() / 8 * 8);
    let (bc, br) = b.split_at(ac.len());
    for (x, y) in ac.chunks_exact(8).zip(bc.chunks_exact(8)) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut s = ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
    for (&x, &y) in ar.iter().zip(br) {
        s += x * y;
    }
    s
}

/// Copies any-stride `src` into the contiguous column-major `dst`.
pub(crate) fn copy_to_column_major<T: Real>(src: MatRef<'_, T>, dst: &mut [T]) {
    let (r, c) = (src.nrows(), src.ncols());
    debug_assert_eq!(dst.len(), r * c);
    for j in 0..c {
        let col = &mut dst[j * r..(j + 1) * r];
        for (i, v) in col.iter_mut().enumerate() {
            *v = src[(i, j)];
        }
    }
}
