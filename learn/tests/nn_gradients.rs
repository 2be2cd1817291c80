//! Every analytic gradient of the MLP and its heads (weights, biases, inputs) equals a central
//! finite difference in f64 within 1e-4 relative, on random sizes, inputs and weights.

mod common;

use common::*;
use faer::{MatMut, MatRef, Par};
use learn::nn::{log_softmax_groups_backward, softmax_groups, softmax_groups_backward, Activation, InferScratch, Mlp, MlpCache};
use proptest::prelude::*;

const H: f64 = 1e-6;
const REL: f64 = 1e-4;
const ABS: f64 = 1e-7;

/// How the network output is turned into the scalar loss `L = Σ G ⊙ head(Y)`.
#[derive(Clone, Copy, Debug)]
enum Head {
    Plain,
    Softmax(usize),
    LogSoftmax(usize),
}

fn loss(mlp: &Mlp<f64>, x: &[f64], batch: usize, g: &[f64], head: Head) -> f64 {
    let mut s = InferScratch::new();
    let y = mlp.infer(MatRef::from_column_major_slice(x, mlp.input_dim(), batch), &mut s, Par::Seq);
    let y: Vec<f64> = (0..batch).flat_map(|j| (0..mlp.output_dim()).map(move |i| (i, j))).map(|ij| y[ij]).collect();
    let h = apply_head(&y, head);
    h.iter().zip(g).map(|(a, b)| a * b).sum()
}

fn apply_head(y: &[f64], head: Head) -> Vec<f64> {
    match head {
        Head::Plain => y.to_vec(),
        Head::Softmax(n) | Head::LogSoftmax(n) => {
            let (mut p, mut lp) = (vec![0.0; y.len()], vec![0.0; y.len()]);
            softmax_groups(y, n, &mut p, &mut lp);
            if matches!(head, Head::Softmax(_)) {
                p
            } else {
                lp
            }
        }
    }
}

fn check(sizes: Vec<usize>, hidden: Activation, output: Activation, head: Head, batch: usize, seed: u64) -> Result<(), TestCaseError> {
    let mut r = rng(seed);
    let mut mlp = random_mlp_f64(&sizes, hidden, output, &mut r);
    let (din, dout) = (mlp.input_dim(), mlp.output_dim());
    let x = uniform_vec(din * batch, 1.0, &mut r);
    let g = uniform_vec(dout * batch, 1.0, &mut r);

    // Analytic.
    let mut cache = MlpCache::new();
    let y: Vec<f64> = {
        let y = mlp.forward(MatRef::from_column_major_slice(&x, din, batch), &mut cache, Par::Seq);
        (0..batch).flat_map(|j| (0..dout).map(move |i| (i, j))).map(|ij| y[ij]).collect()
    };
    let grad_y = match head {
        Head::Plain => g.clone(),
        Head::Softmax(n) | Head::LogSoftmax(n) => {
            let (mut p, mut lp) = (vec![0.0; y.len()], vec![0.0; y.len()]);
            softmax_groups(&y, n, &mut p, &mut lp);
            let mut dz = vec![0.0; y.len()];
            if matches!(head, Head::Softmax(_)) {
                softmax_groups_backward(&p, &g, n, &mut dz);
            } else {
                log_softmax_groups_backward(&p, &g, n, &mut dz);
            }
            dz
        }
    };
    let mut grads = vec![0.0; mlp.num_params()];
    let mut gx = vec![0.0; din * batch];
    mlp.backward(
        &mut cache,
        MatRef::from_column_major_slice(&grad_y, dout, batch),
        &mut grads,
        Some(MatMut::from_column_major_slice_mut(&mut gx, din, batch)),
        Par::Seq,
    );

    // Finite differences on every parameter and every input.
    for k in 0..mlp.num_params() {
        let p0 = mlp.params()[k];
        mlp.params_mut()[k] = p0 + H;
        let lp = loss(&mlp, &x, batch, &g, head);
        mlp.params_mut()[k] = p0 - H;
        let lm = loss(&mlp, &x, batch, &g, head);
        mlp.params_mut()[k] = p0;
        let fd = (lp - lm) / (2.0 * H);
        prop_assert!(close(grads[k], fd, REL, ABS), "param {k}: analytic {} vs fd {fd} ({sizes:?}, {head:?})", grads[k]);
    }
    let mut xp = x.clone();
    for k in 0..x.len() {
        xp[k] = x[k] + H;
        let lp = loss(&mlp, &xp, batch, &g, head);
        xp[k] = x[k] - H;
        let lm = loss(&mlp, &xp, batch, &g, head);
        xp[k] = x[k];
        let fd = (lp - lm) / (2.0 * H);
        prop_assert!(close(gx[k], fd, REL, ABS), "input {k}: analytic {} vs fd {fd} ({sizes:?}, {head:?})", gx[k]);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn plain_head_gradients(sizes in layer_sizes(7), hidden in hidden_activation(), batch in 1usize..5, seed in seed()) {
        check(sizes, hidden, Activation::Identity, Head::Plain, batch, seed)?;
    }

    #[test]
    fn tanh_head_gradients(sizes in layer_sizes(7), hidden in hidden_activation(), batch in 1usize..5, seed in seed()) {
        check(sizes, hidden, Activation::Tanh, Head::Plain, batch, seed)?;
    }

    #[test]
    fn softmax_head_gradients(mut sizes in layer_sizes(6), m in 1usize..4, n in 2usize..5, hidden in hidden_activation(), batch in 1usize..4, seed in seed()) {
        *sizes.last_mut().unwrap() = m * n;
        check(sizes, hidden, Activation::Identity, Head::Softmax(n), batch, seed)?;
    }

    #[test]
    fn log_softmax_head_gradients(mut sizes in layer_sizes(6), m in 1usize..4, n in 2usize..5, hidden in hidden_activation(), batch in 1usize..4, seed in seed()) {
        *sizes.last_mut().unwrap() = m * n;
        check(sizes, hidden, Activation::Identity, Head::LogSoftmax(n), batch, seed)?;
    }

    /// Rows of the decomposed head sum to one and stay finite for logits up to ±1e4.
    #[test]
    fn softmax_rows_sum_to_one(m in 1usize..6, n in 2usize..40, seed in seed(), scale in prop_oneof![Just(1.0), Just(100.0), Just(1e4)]) {
        let mut r = rng(seed);
        let z: Vec<f32> = uniform_vec(m * n, scale, &mut r).into_iter().map(|v| v as f32).collect();
        let (mut p, mut lp) = (vec![0.0f32; z.len()], vec![0.0f32; z.len()]);
        softmax_groups(&z, n, &mut p, &mut lp);
        for (row, lrow) in p.chunks(n).zip(lp.chunks(n)) {
            let s: f64 = row.iter().map(|&v| v as f64).sum();
            prop_assert!((s - 1.0).abs() < 1e-5, "row sums to {s}");
            prop_assert!(lrow.iter().all(|v| v.is_finite() && *v <= 0.0), "log-probabilities {lrow:?}");
            prop_assert!(row.iter().all(|v| (0.0..=1.0).contains(v)));
        }
    }
}

/// The f32 network gives the f64 network's outputs within f32 rounding, and `forward` equals `infer`.
#[test]
fn f32_forward_matches_f64_and_infer() {
    let mut r = rng(7);
    let mlp = Mlp::<f32>::new(&[17, 64, 64, 6], Activation::Relu, Activation::Tanh, &mut r);
    let x: Vec<f32> = uniform_vec(17 * 33, 2.0, &mut r).into_iter().map(|v| v as f32).collect();
    let x64: Vec<f64> = x.iter().map(|&v| v as f64).collect();
    let mut cache = MlpCache::new();
    let mut s = InferScratch::new();
    let mut s64 = InferScratch::new();
    let y = mlp.forward(MatRef::from_column_major_slice(&x, 17, 33), &mut cache, Par::Seq);
    let yi = mlp.infer(MatRef::from_column_major_slice(&x, 17, 33), &mut s, Par::Seq);
    let m64 = mlp.cast::<f64>();
    let y64 = m64.infer(MatRef::from_column_major_slice(&x64, 17, 33), &mut s64, Par::Seq);
    for j in 0..33 {
        for i in 0..6 {
            assert_eq!(y[(i, j)].to_bits(), yi[(i, j)].to_bits());
            assert!((y[(i, j)] as f64 - y64[(i, j)]).abs() < 1e-5);
        }
    }
}

/// The input-only backward pass gives exactly the input gradient of the full one.
#[test]
fn input_only_backward_matches_full_backward() {
    let mut r = rng(8);
    let mlp = Mlp::<f32>::new(&[9, 32, 32, 1], Activation::Relu, Activation::Identity, &mut r);
    let x: Vec<f32> = uniform_vec(9 * 16, 1.0, &mut r).into_iter().map(|v| v as f32).collect();
    let g = vec![1.0f32; 16];
    let mut cache = MlpCache::new();
    let (mut full, mut only) = (vec![0.0f32; 9 * 16], vec![0.0f32; 9 * 16]);
    let mut grads = vec![0.0f32; mlp.num_params()];
    mlp.forward(MatRef::from_column_major_slice(&x, 9, 16), &mut cache, Par::Seq);
    mlp.backward(
        &mut cache,
        MatRef::from_column_major_slice(&g, 1, 16),
        &mut grads,
        Some(MatMut::from_column_major_slice_mut(&mut full, 9, 16)),
        Par::Seq,
    );
    mlp.backward_to_input(
        &mut cache,
        MatRef::from_column_major_slice(&g, 1, 16),
        MatMut::from_column_major_slice_mut(&mut only, 9, 16),
        Par::Seq,
    );
    assert_eq!(full.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), only.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
    assert!(full.iter().any(|&v| v != 0.0));
}

/// Initialisation as PyTorch's `nn.Linear`: every weight and bias in ±1/√fan_in, uniformly
/// (variance bound²/3 within 5%).
#[test]
fn pytorch_linear_initialisation() {
    let mut r = rng(12);
    let mlp = Mlp::<f32>::new(&[100, 400, 3], Activation::Relu, Activation::Identity, &mut r);
    for (l, fan_in) in [(0usize, 100f64), (1, 400.0)] {
        let bound = 1.0 / fan_in.sqrt();
        let (w, b) = mlp.layer_ranges(l);
        for range in [w, b] {
            let v = &mlp.params()[range];
            assert!(v.iter().all(|&x| (x as f64).abs() <= bound));
            if v.len() > 1000 {
                let var = v.iter().map(|&x| (x as f64).powi(2)).sum::<f64>() / v.len() as f64;
                assert!((var / (bound * bound / 3.0) - 1.0).abs() < 0.05, "layer {l}: variance {var}");
            }
        }
    }
}
