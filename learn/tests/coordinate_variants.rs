//! The rank-one critic fast path on single-coordinate action variants equals the plain evaluation
//! of all `B·M·N` joint actions within f32 rounding.

mod common;

use common::*;
use faer::{MatRef, Par};
use learn::nn::{critic_on_coordinate_variants, critic_on_coordinate_variants_plain, Activation, InferScratch, Mlp, VariantScratch};
use learn::vector_isa::{supports, VectorIsa};
use proptest::prelude::*;

fn f32s(v: Vec<f64>) -> Vec<f32> {
    v.into_iter().map(|x| x as f32).collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn fast_path_equals_plain(s_dim in 1usize..12, m in 1usize..7, n in 2usize..12, hidden in proptest::collection::vec(1usize..40, 1..3),
                              batch in 1usize..9, act in hidden_activation(), seed in seed()) {
        let mut r = rng(seed);
        let mut sizes = vec![s_dim + m];
        sizes.extend(&hidden);
        sizes.push(1);
        let critic = Mlp::<f32>::new(&sizes, act, Activation::Identity, &mut r);
        let states = f32s(uniform_vec(s_dim * batch, 3.0, &mut r));
        let actions = f32s(uniform_vec(m * batch, 1.0, &mut r));
        let bins: Vec<f32> = (0..n).map(|k| -1.0 + (2 * k + 1) as f32 / n as f32).collect();
        let (sv, av) = (MatRef::from_column_major_slice(&states, s_dim, batch), MatRef::from_column_major_slice(&actions, m, batch));
        let (worst, at) = worst_difference(&critic, sv, av, &bins);
        prop_assert!(worst <= 1e-5, "row {at}: fast and plain differ by {worst:e} of the values' scale");
    }
}

/// Scratches for every vector code this CPU runs (AVX-512, AVX2, baseline).
fn every_isa() -> Vec<VariantScratch<f32>> {
    [VectorIsa::Avx512, VectorIsa::Avx2Fma, VectorIsa::Baseline]
        .into_iter()
        .filter(|&isa| supports(isa))
        .map(VariantScratch::with_isa)
        .collect()
}

/// The largest difference between the fast path (every vector code this CPU runs, the baseline
/// code of CPUs without AVX2 included) and the plain evaluation, relative to the values' scale
/// (at least 1), and the row where it is.
fn worst_difference(critic: &Mlp<f32>, sv: MatRef<'_, f32>, av: MatRef<'_, f32>, bins: &[f32]) -> (f32, usize) {
    let rows = sv.ncols() * av.nrows() * bins.len();
    let mut plain = vec![0.0f32; rows];
    critic_on_coordinate_variants_plain(critic, sv, av, bins, &mut plain, &mut InferScratch::new(), &mut Vec::new(), Par::Seq);
    let scale = plain.iter().fold(1.0f32, |a, b| a.max(b.abs()));
    let mut worst = (0.0f32, 0);
    for mut scratch in every_isa() {
        let mut fast = vec![0.0f32; rows];
        critic_on_coordinate_variants(critic, sv, av, bins, &mut fast, &mut scratch, Par::Seq);
        for (k, (a, b)) in fast.iter().zip(&plain).enumerate() {
            let d = (a - b).abs() / scale;
            if d > worst.0 {
                worst = (d, k);
            }
        }
    }
    worst
}

/// Large batches go through several chunks; the fast path still agrees, with two threads too.
#[test]
fn fast_path_equals_plain_across_chunks_and_threads() {
    let mut r = rng(3);
    let (s_dim, m, n, batch) = (17, 6, 20, 40);
    let critic = Mlp::<f32>::new(&[s_dim + m, 64, 64, 1], Activation::Relu, Activation::Identity, &mut r);
    let states = f32s(uniform_vec(s_dim * batch, 3.0, &mut r));
    let actions = f32s(uniform_vec(m * batch, 1.0, &mut r));
    let bins: Vec<f32> = (0..n).map(|k| -1.0 + (2 * k + 1) as f32 / n as f32).collect();
    let (sv, av) = (MatRef::from_column_major_slice(&states, s_dim, batch), MatRef::from_column_major_slice(&actions, m, batch));
    let mut plain = vec![0.0f32; batch * m * n];
    critic_on_coordinate_variants_plain(&critic, sv, av, &bins, &mut plain, &mut InferScratch::new(), &mut Vec::new(), Par::Seq);
    for par in [Par::Seq, Par::rayon(2)] {
        let mut fast = vec![0.0f32; batch * m * n];
        critic_on_coordinate_variants(&critic, sv, av, &bins, &mut fast, &mut VariantScratch::new(), par);
        for (a, b) in fast.iter().zip(&plain) {
            assert!((a - b).abs() <= 1e-5 * b.abs().max(1.0), "fast {a} vs plain {b}");
        }
    }
}

/// AVX-512 holds two lane blocks per pass where AVX2 holds one, but both add the units into the
/// partial sums in the same order: their values are the same bits, for widths that are and are
/// not whole passes of either.
#[test]
fn avx2_and_avx512_give_the_same_bits() {
    if !supports(VectorIsa::Avx512) {
        eprintln!("this CPU has no AVX-512: AVX2 and AVX-512 not compared");
        return;
    }
    let mut r = rng(5);
    let (s_dim, m, n, batch) = (11, 5, 20, 24);
    for h2 in [24, 32, 64, 96, 256] {
        let critic = Mlp::<f32>::new(&[s_dim + m, 48, h2, 1], Activation::Relu, Activation::Identity, &mut r);
        let states = f32s(uniform_vec(s_dim * batch, 3.0, &mut r));
        let actions = f32s(uniform_vec(m * batch, 1.0, &mut r));
        let bins: Vec<f32> = (0..n).map(|k| -1.0 + (2 * k + 1) as f32 / n as f32).collect();
        let (sv, av) = (MatRef::from_column_major_slice(&states, s_dim, batch), MatRef::from_column_major_slice(&actions, m, batch));
        let values = |isa| {
            let mut out = vec![0.0f32; batch * m * n];
            critic_on_coordinate_variants(&critic, sv, av, &bins, &mut out, &mut VariantScratch::with_isa(isa), Par::Seq);
            out
        };
        let (wide, narrow) = (values(VectorIsa::Avx512), values(VectorIsa::Avx2Fma));
        let differing = wide.iter().zip(&narrow).filter(|(a, b)| a.to_bits() != b.to_bits()).count();
        assert_eq!(differing, 0, "second layer of {h2}: {differing} of {} values differ between AVX-512 and AVX2", wide.len());
    }
}

/// The sweep's edge cases: units whose pre-activation is exactly zero at a bin (and at the base
/// action), units and action columns with zero weights, bins on both sides of the base action and
/// base actions on a bin or outside the bins; the fast path still equals the plain evaluation.
#[test]
fn fast_path_equals_plain_at_exact_switches_and_zero_weights() {
    let mut r = rng(11);
    let (s_dim, m, n, batch, h) = (3, 4, 8, 6, 24);
    let mut critic = Mlp::<f32>::new(&[s_dim + m, h, h, 1], Activation::Relu, Activation::Identity, &mut r);
    let bins: Vec<f32> = (0..n).map(|k| -1.0 + (2 * k + 1) as f32 / n as f32).collect();
    let (w_range, b_range) = critic.layer_ranges(0);
    let in_dim = s_dim + m;
    let params = critic.params_mut();
    for unit in 0..h {
        let row = w_range.start + unit * in_dim;
        match unit % 4 {
            // Pre-activation b + 1·a₀ with the states zero: exactly 0 at a₀ = −b, a bin.
            0 => {
                params[row..row + in_dim].fill(0.0);
                params[row + s_dim] = 1.0;
                params[b_range.start + unit] = -bins[unit % n];
            }
            // A unit that no action moves.
            1 => params[row + s_dim..row + in_dim].fill(0.0),
            _ => {}
        }
    }
    // Action dimension 2 moves no unit at all.
    for unit in 0..h {
        params[w_range.start + unit * in_dim + s_dim + 2] = 0.0;
    }
    let states = vec![0.0f32; s_dim * batch];
    // Base actions on a bin, between bins, below and above every bin, and at 0.
    let actions: Vec<f32> = (0..m * batch).map(|k| [bins[2], 0.0, -1.0, 1.0, bins[5] + 0.01, -0.3][k % 6]).collect();
    let (sv, av) = (MatRef::from_column_major_slice(&states, s_dim, batch), MatRef::from_column_major_slice(&actions, m, batch));
    let (worst, at) = worst_difference(&critic, sv, av, &bins);
    assert!(worst <= 1e-6, "row {at}: fast and plain differ by {worst:e} of the values' scale");
}

/// A critic from a real run and 64 of the states it was trained on (Ant-v5, SAC seed 0, native,
/// step 100 000 of `~/runs/grid/ant-sac-seed0`, binary of commit 636605f: its `q1` and the last
/// 64 observations and actions of its replay buffer), 23.3 of whose 256 first-layer units switch
/// across a dimension's bins on average: the fast path equals the plain evaluation, at the actions
/// the buffer holds and at bin centres.
#[test]
fn fast_path_equals_plain_on_a_trained_critic() {
    use learn::tensor_io::load_tensors;
    let path = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/ant_sac_q1.safetensors"));
    let (s_dim, m, batch, n) = (105, 8, 64, 20);
    let mut critic = Mlp::<f32>::zeros(&[s_dim + m, 256, 256, 1], Activation::Relu, Activation::Identity);
    let (mut states, mut actions) = (vec![0.0f32; batch * s_dim], vec![0.0f32; batch * m]);
    let mut targets = critic.tensors_mut("q1");
    targets.push(("states".into(), vec![batch, s_dim], &mut states));
    targets.push(("actions".into(), vec![batch, m], &mut actions));
    load_tensors(path, &mut targets).expect("the trained critic's file");
    let bins: Vec<f32> = (0..n).map(|k| -1.0 + (2 * k + 1) as f32 / n as f32).collect();
    let sv = MatRef::from_column_major_slice(&states, s_dim, batch);
    // Units switching across a dimension's bins, on average over (state, dimension).
    let (w, b) = (critic.weight(0), critic.bias(0));
    let mut switching = 0usize;
    for j in 0..batch {
        for dim in 0..m {
            for o in 0..256 {
                let z = |a: f32| {
                    let mut z = b[o];
                    for i in 0..s_dim {
                        z += w[(o, i)] * states[j * s_dim + i];
                    }
                    for i in 0..m {
                        z += w[(o, s_dim + i)] * if i == dim { a } else { actions[j * m + i] };
                    }
                    z
                };
                switching += ((z(bins[0]) > 0.0) != (z(bins[n - 1]) > 0.0)) as usize;
            }
        }
    }
    let mean_switching = switching as f64 / (batch * m) as f64;
    println!("trained Ant critic: {mean_switching:.1} of 256 first-layer units switch across a dimension's {n} bins");
    assert!((20.0..27.0).contains(&mean_switching), "the recorded critic switches 23.3 units, not {mean_switching:.1}");
    let on_bins: Vec<f32> = actions.iter().map(|&a| bins[(((a + 1.0) / 2.0 * n as f32) as usize).min(n - 1)]).collect();
    for base in [&actions, &on_bins] {
        let av = MatRef::from_column_major_slice(base, m, batch);
        let (worst, at) = worst_difference(&critic, sv, av, &bins);
        println!("worst difference {worst:e} of the values' scale");
        assert!(worst <= 1e-6, "row {at}: fast and plain differ by {worst:e} of the values' scale");
    }
}
