//! Speed of the learning core: MLP forward, forward+backward and the decomposed critic evaluation
//! (fast rank-one path against the plain `B·M·N`-row evaluation), as GFLOP/s beside faer's GEMM
//! peak measured in the same run, and the cost of `expf` before and after a faer product (the
//! dirty-upper-register penalty that `learn`'s product wrapper removes).
//! Run: `cargo bench --bench mlp [-- --threads 2]`.

use faer::{Accum, Mat, MatRef, Par};
use learn::nn::{
    critic_on_coordinate_variants, critic_on_coordinate_variants_plain, Activation, InferScratch, Mlp, MlpCache, VariantScratch,
};
use learn::rng::seeded;
use rand::Rng;
use std::time::Instant;

/// Median seconds of `reps` calls after one warm-up call.
fn time(reps: usize, f: impl FnMut()) -> f64 {
    quantile_time(reps, 0.5, f)
}

/// The `q`-quantile of the seconds of `reps` calls after one warm-up call.
fn quantile_time(reps: usize, q: f64, mut f: impl FnMut()) -> f64 {
    f();
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[((reps - 1) as f64 * q) as usize]
}

/// Nanoseconds per `f32::exp` call (baseline-SSE code), over a million calls.
fn expf_ns() -> f64 {
    let start = Instant::now();
    let mut acc = 0.0f32;
    for i in 0..1_000_000 {
        acc += std::hint::black_box(-(i as f32) * 1e-6).exp();
    }
    std::hint::black_box(acc);
    start.elapsed().as_secs_f64() * 1e3
}

/// The trained Ant critic of `learn/tests/data` with its 64 recorded states and actions.
fn trained_ant_critic() -> (Mlp<f32>, Vec<f32>, Vec<f32>, usize) {
    let (s_dim, m, batch) = (105, 8, 64);
    let mut critic = Mlp::<f32>::zeros(&[s_dim + m, 256, 256, 1], Activation::Relu, Activation::Identity);
    let (mut states, mut actions) = (vec![0.0f32; batch * s_dim], vec![0.0f32; batch * m]);
    let mut targets = critic.tensors_mut("q1");
    targets.push(("states".into(), vec![batch, s_dim], &mut states));
    targets.push(("actions".into(), vec![batch, m], &mut actions));
    let path = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/learn/tests/data/ant_sac_q1.safetensors"));
    learn::tensor_io::load_tensors(path, &mut targets).expect("the trained critic's file");
    (critic, states, actions, batch)
}

fn random(n: usize, rng: &mut impl Rng) -> Vec<f32> {
    (0..n).map(|_| rng.random_range(-1.0f32..1.0)).collect()
}

fn main() {
    let threads: usize =
        std::env::args().skip_while(|a| a != "--threads").nth(1).map(|t| t.parse().expect("--threads takes a number")).unwrap_or(1);
    let par = if threads == 1 { Par::Seq } else { Par::rayon(threads) };
    let mut rng = seeded(0);
    let batch = 256;

    let before_products = expf_ns();
    // faer GEMM peak: the fastest run of several f32 shapes that the networks use.
    let mut peak = 0.0f64;
    for (m, k, n) in [(256, 256, 256), (256, 376, 256), (256, 256, 1024), (256, 256, 4096), (512, 512, 512)] {
        let a = Mat::<f32>::from_fn(m, k, |i, j| ((i * 7 + j) % 13) as f32 * 0.1);
        let b = Mat::<f32>::from_fn(k, n, |i, j| ((i + 3 * j) % 11) as f32 * 0.1);
        let mut c = Mat::<f32>::zeros(m, n);
        let s = quantile_time(60, 0.0, || faer::linalg::matmul::matmul(c.as_mut(), Accum::Replace, a.as_ref(), b.as_ref(), 1.0, par));
        peak = peak.max(2.0 * (m * k * n) as f64 / s / 1e9);
    }
    println!("threads: {threads}; faer f32 GEMM peak: {peak:.1} GFLOP/s\n");
    // The peak loop called faer directly, which leaves the upper vector registers dirty; a
    // network pass goes through learn's product wrapper, which clears them.
    let after_faer = expf_ns();
    let probe = Mlp::<f32>::new(&[17, 256, 256, 6], Activation::Relu, Activation::Identity, &mut rng);
    let probe_x = random(17 * batch, &mut rng);
    probe.infer(MatRef::from_column_major_slice(&probe_x, 17, batch), &mut InferScratch::new(), par);
    let after_learn = expf_ns();
    println!("expf: {before_products:.1} ns before any product, {after_faer:.1} ns after faer's `matmul`, {after_learn:.1} ns after learn's product\n");
    println!("| network | forward GFLOP/s | % peak | forward+backward GFLOP/s | % peak |");
    println!("| --- | ---: | ---: | ---: | ---: |");
    for input in [17usize, 376] {
        for output in [1usize, 6, 120] {
            let sizes = [input, 256, 256, output];
            let net = Mlp::<f32>::new(&sizes, Activation::Relu, Activation::Identity, &mut rng);
            let x = random(input * batch, &mut rng);
            let g = random(output * batch, &mut rng);
            let xv = MatRef::from_column_major_slice(&x, input, batch);
            let gv = MatRef::from_column_major_slice(&g, output, batch);
            let fwd_flops: f64 = sizes.windows(2).map(|w| 2.0 * (w[0] * w[1] * batch) as f64).sum();
            let mut cache = MlpCache::new();
            let mut grads = vec![0.0f32; net.num_params()];
            let mut gx = Mat::<f32>::zeros(input, batch);
            let tf = time(50, || {
                net.forward(xv, &mut cache, par);
            });
            let tb = time(50, || {
                net.forward(xv, &mut cache, par);
                net.backward(&mut cache, gv, &mut grads, Some(gx.as_mut()), par);
            });
            let (gf, gb) = (fwd_flops / tf / 1e9, 3.0 * fwd_flops / tb / 1e9);
            println!("| {input}-256-256-{output} | {gf:.1} | {:.0}% | {gb:.1} | {:.0}% |", 100.0 * gf / peak, 100.0 * gb / peak);
        }
    }

    println!("\n| decomposed critic (B = 256, N = 20; the trained critic B = 64) | plain ms | fast ms | speed-up | fast, plain-equivalent GFLOP/s |");
    println!("| --- | ---: | ---: | ---: | ---: |");
    let trained = trained_ant_critic();
    for (task, s_dim, m) in [("Hopper", 11usize, 3usize), ("Walker2d", 17, 6), ("Humanoid", 348, 17), ("Ant, trained", 105, 8)] {
        let n = 20;
        let (critic, states, actions, batch) = if task == "Ant, trained" {
            trained.clone()
        } else {
            let critic = Mlp::<f32>::new(&[s_dim + m, 256, 256, 1], Activation::Relu, Activation::Identity, &mut rng);
            (critic, random(s_dim * batch, &mut rng), random(m * batch, &mut rng), batch)
        };
        let bins: Vec<f32> = (0..n).map(|k| -1.0 + (2 * k + 1) as f32 / n as f32).collect();
        let sv = MatRef::from_column_major_slice(&states, s_dim, batch);
        let av = MatRef::from_column_major_slice(&actions, m, batch);
        let mut out = vec![0.0f32; batch * m * n];
        let (mut vs, mut is, mut inputs) = (VariantScratch::new(), InferScratch::new(), Vec::new());
        let reps = if m > 10 { 5 } else { 15 };
        let tp = time(reps, || critic_on_coordinate_variants_plain(&critic, sv, av, &bins, &mut out, &mut is, &mut inputs, par));
        let tfast = time(reps, || critic_on_coordinate_variants(&critic, sv, av, &bins, &mut out, &mut vs, par));
        let rows = (batch * m * n) as f64;
        let flops = rows * 2.0 * ((s_dim + m) * 256 + 256 * 256 + 256) as f64;
        println!(
            "| {task} (input {s_dim}+{m}, M·N = {}) | {:.1} | {:.1} | {:.2}× | {:.1} |",
            m * n,
            tp * 1e3,
            tfast * 1e3,
            tp / tfast,
            flops / tfast / 1e9
        );
    }
}
