//! Property tests of the loss math: every loss's gradient with respect to the network outputs
//! equals a finite difference of a straightforward reference implementation written here; the
//! critic targets equal their equations; entropy with probability transfer; the bin grid;
//! ε-Gaussian exploration statistics; QPC's β schedule.

mod common;

use common::*;
use learn::bins::BinGrid;
use learn::components::{BetaSchedule, BinExploration};
use learn::entropy::{discrete_entropy, expected_entropy, sampled_entropy};
use learn::losses::*;
use learn::nn::softmax_groups;
use proptest::prelude::*;
use rand::Rng;

const H: f64 = 1e-6;

/// Central finite-difference gradient of `f` at `x`.
fn fd(x: &[f64], f: impl Fn(&[f64]) -> f64) -> Vec<f64> {
    let mut xp = x.to_vec();
    (0..x.len())
        .map(|k| {
            xp[k] = x[k] + H;
            let a = f(&xp);
            xp[k] = x[k] - H;
            let b = f(&xp);
            xp[k] = x[k];
            (a - b) / (2.0 * H)
        })
        .collect()
}

fn assert_grad(analytic: &[f64], numeric: &[f64]) -> Result<(), TestCaseError> {
    for (k, (a, n)) in analytic.iter().zip(numeric).enumerate() {
        prop_assert!(close(*a, *n, 1e-4, 1e-7), "entry {k}: analytic {a} vs finite difference {n}");
    }
    Ok(())
}

/// Reference softmax of one row, straight from the definition.
fn ref_softmax(z: &[f64]) -> Vec<f64> {
    let s: f64 = z.iter().map(|v| v.exp()).sum();
    z.iter().map(|v| v.exp() / s).collect()
}

/// Reference eq. 24: (1/B) Σ_b Σ_m Σ_n π (α log π − (1/M) min(Q1, Q2)).
fn ref_eq24(logits: &[f64], q1: &[f64], q2: &[f64], alpha: f64, m: usize, n: usize) -> f64 {
    let b = logits.len() / (m * n);
    let mut total = 0.0;
    for r in 0..b * m {
        let p = ref_softmax(&logits[r * n..(r + 1) * n]);
        for k in 0..n {
            let q = q1[r * n + k].min(q2[r * n + k]);
            total += p[k] * (alpha * p[k].ln() - q / m as f64);
        }
    }
    total / b as f64
}

/// Reference eq. 30: (1/B)(1/M) Σ KL(π_m ‖ softmax(min Q / (αM))).
fn ref_eq30(logits: &[f64], q1: &[f64], q2: &[f64], alpha: f64, m: usize, n: usize) -> f64 {
    let b = logits.len() / (m * n);
    let mut total = 0.0;
    for r in 0..b * m {
        let p = ref_softmax(&logits[r * n..(r + 1) * n]);
        let z: Vec<f64> = (0..n).map(|k| q1[r * n + k].min(q2[r * n + k]) / (alpha * m as f64)).collect();
        let t = ref_softmax(&z);
        total += (0..n).map(|k| p[k] * (p[k].ln() - t[k].ln())).sum::<f64>();
    }
    total / (b * m) as f64
}

fn probs_of(logits: &[f64], n: usize) -> (Vec<f64>, Vec<f64>) {
    let (mut p, mut lp) = (vec![0.0; logits.len()], vec![0.0; logits.len()]);
    softmax_groups(logits, n, &mut p, &mut lp);
    (p, lp)
}

fn min2(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len()];
    elementwise_min(a, b, &mut out);
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn eq24_gradient(seed in seed(), m in 1usize..5, n in 2usize..8, b in 1usize..4, alpha in 0.01f64..2.0) {
        let mut r = rng(seed);
        let logits = uniform_vec(b * m * n, 3.0, &mut r);
        let (q1, q2) = (uniform_vec(b * m * n, 5.0, &mut r), uniform_vec(b * m * n, 5.0, &mut r));
        let (p, lp) = probs_of(&logits, n);
        let mut g = vec![0.0; logits.len()];
        let loss = sd2pc_policy_loss(&p, &lp, &min2(&q1, &q2), alpha, m, n, &mut g);
        prop_assert!(close(loss, ref_eq24(&logits, &q1, &q2, alpha, m, n), 1e-9, 1e-12));
        assert_grad(&g, &fd(&logits, |z| ref_eq24(z, &q1, &q2, alpha, m, n)))?;
    }

    #[test]
    fn eq30_gradient(seed in seed(), m in 1usize..5, n in 2usize..8, b in 1usize..4, alpha in 0.05f64..2.0) {
        let mut r = rng(seed);
        let logits = uniform_vec(b * m * n, 3.0, &mut r);
        let (q1, q2) = (uniform_vec(b * m * n, 5.0, &mut r), uniform_vec(b * m * n, 5.0, &mut r));
        let (p, lp) = probs_of(&logits, n);
        let mut g = vec![0.0; logits.len()];
        let loss = sd2pc_kl_policy_loss(&p, &lp, &min2(&q1, &q2), alpha, m, n, &mut g);
        prop_assert!(close(loss, ref_eq30(&logits, &q1, &q2, alpha, m, n), 1e-9, 1e-12));
        assert_grad(&g, &fd(&logits, |z| ref_eq30(z, &q1, &q2, alpha, m, n)))?;
    }

    #[test]
    fn temperature_gradient(log_alpha in -10.0f64..2.0, entropy in -5.0f64..5.0, target in -3.0f64..0.0) {
        let (j, g) = temperature_loss(log_alpha, entropy, target);
        let reference = |x: &[f64]| x[0].exp() * (entropy - target);
        prop_assert!(close(j, reference(&[log_alpha]), 1e-12, 1e-15));
        assert_grad(&[g], &fd(&[log_alpha], reference))?;
    }

    #[test]
    fn eq33_gradient(seed in seed(), m in 1usize..5, n in 2usize..8, b in 1usize..4) {
        let mut r = rng(seed);
        let qd = uniform_vec(b * m * n, 3.0, &mut r);
        let (q1, q2) = (uniform_vec(b * m * n, 5.0, &mut r), uniform_vec(b * m * n, 5.0, &mut r));
        let reference = |x: &[f64]| (0..x.len()).map(|i| (x[i] - q1[i].min(q2[i])).powi(2)).sum::<f64>() / b as f64;
        let mut g = vec![0.0; qd.len()];
        let loss = decomposed_q_loss(&qd, &min2(&q1, &q2), b, &mut g);
        prop_assert!(close(loss, reference(&qd), 1e-12, 1e-12));
        assert_grad(&g, &fd(&qd, reference))?;
    }

    #[test]
    fn critic_loss_gradient(seed in seed(), b in 1usize..10) {
        let mut r = rng(seed);
        let (q, y) = (uniform_vec(b, 5.0, &mut r), uniform_vec(b, 5.0, &mut r));
        let reference = |x: &[f64]| (0..b).map(|i| (x[i] - y[i]).powi(2)).sum::<f64>() / b as f64;
        let mut g = vec![0.0; b];
        let loss = critic_loss(&q, &y, &mut g);
        prop_assert!(close(loss, reference(&q), 1e-12, 1e-12));
        assert_grad(&g, &fd(&q, reference))?;
    }

    /// TD3 / DDPG / QPC actor loss through a known critic Q(a) = Σ w·a − a².
    #[test]
    fn deterministic_actor_gradient(seed in seed(), m in 1usize..5, b in 1usize..5) {
        let mut r = rng(seed);
        let a = uniform_vec(b * m, 1.0, &mut r);
        let w = uniform_vec(m, 2.0, &mut r);
        let q_of = |x: &[f64], i: usize| (0..m).map(|k| w[k] * x[i * m + k] - x[i * m + k].powi(2)).sum::<f64>();
        let reference = |x: &[f64]| -(0..b).map(|i| q_of(x, i)).sum::<f64>() / b as f64;
        let q: Vec<f64> = (0..b).map(|i| q_of(&a, i)).collect();
        let dq: Vec<f64> = (0..b * m).map(|j| w[j % m] - 2.0 * a[j]).collect();
        let mut g = vec![0.0; a.len()];
        let loss = deterministic_actor_loss(&q, &dq, &mut g);
        prop_assert!(close(loss, reference(&a), 1e-12, 1e-12));
        assert_grad(&g, &fd(&a, reference))?;
    }

    /// SAC's actor loss with respect to the mean and log-std outputs, through a known twin critic
    /// `min(Q1, Q2)` with `Q_j(a) = Σ w_j·a − c_j a²`.
    #[test]
    fn sac_actor_gradient(seed in seed(), m in 1usize..4, b in 1usize..4, alpha in 0.01f64..1.0) {
        let mut r = rng(seed);
        let mean = uniform_vec(b * m, 1.0, &mut r);
        let log_std = uniform_vec(b * m, 1.0, &mut r).into_iter().map(|v| v - 0.5).collect::<Vec<_>>();
        let eps = uniform_vec(b * m, 1.5, &mut r);
        let (w1, w2) = (uniform_vec(m, 2.0, &mut r), uniform_vec(m, 2.0, &mut r));
        let qj = |w: &[f64], c: f64, a: &[f64]| (0..m).map(|k| w[k] * a[k] - c * a[k] * a[k]).sum::<f64>();
        let reference = |mu: &[f64], ls: &[f64]| {
            let mut total = 0.0;
            for i in 0..b {
                let mut logp = 0.0;
                let mut a = vec![0.0; m];
                for k in 0..m {
                    let j = i * m + k;
                    let sigma = ls[j].exp();
                    let u = mu[j] + sigma * eps[j];
                    a[k] = u.tanh();
                    let normal = -0.5 * eps[j] * eps[j] - ls[j] - 0.5 * (2.0 * std::f64::consts::PI).ln();
                    logp += normal - (1.0 - u.tanh().powi(2)).ln();
                }
                total += alpha * logp - qj(&w1, 1.0, &a).min(qj(&w2, 0.5, &a));
            }
            total / b as f64
        };
        let (mut a, mut lp) = (vec![0.0; b * m], vec![0.0; b]);
        squashed_gaussian(&mean, &log_std, &eps, m, &mut a, &mut lp);
        let mut qmin = vec![0.0; b];
        let mut dq = vec![0.0; b * m];
        for i in 0..b {
            let ai = &a[i * m..(i + 1) * m];
            let (v1, v2) = (qj(&w1, 1.0, ai), qj(&w2, 0.5, ai));
            qmin[i] = v1.min(v2);
            for k in 0..m {
                dq[i * m + k] = if v1 <= v2 { w1[k] - 2.0 * ai[k] } else { w2[k] - ai[k] };
            }
        }
        let (mut gm, mut gs) = (vec![0.0; b * m], vec![0.0; b * m]);
        let loss = sac_actor_loss(&mean, &log_std, &eps, m, alpha, &lp, &qmin, &dq, &mut gm, &mut gs);
        prop_assert!(close(loss, reference(&mean, &log_std), 1e-9, 1e-9));
        assert_grad(&gm, &fd(&mean, |x| reference(x, &log_std)))?;
        assert_grad(&gs, &fd(&log_std, |x| reference(&mean, x)))?;
    }

    /// Eqs. 23, 32, 34–35 and the plain bootstrap against their formulas.
    #[test]
    fn critic_targets(seed in seed(), b in 1usize..10, alpha in 0.0f64..2.0, beta in 0.0f64..=1.0) {
        let mut r = rng(seed);
        let f = |v: Vec<f64>| v.into_iter().map(|x| x as f32).collect::<Vec<f32>>();
        let rewards = f(uniform_vec(b, 3.0, &mut r));
        let d: Vec<f32> = (0..b).map(|_| if r.random::<bool>() { 1.0 } else { 0.0 }).collect();
        let (q1, q2, qp1, qp2, h) = (f(uniform_vec(b, 9.0, &mut r)), f(uniform_vec(b, 9.0, &mut r)), f(uniform_vec(b, 9.0, &mut r)), f(uniform_vec(b, 9.0, &mut r)), f(uniform_vec(b, 4.0, &mut r)));
        let gamma = 0.99;
        let mut qmin = vec![0.0f32; b];
        elementwise_min(&q1, &q2, &mut qmin);
        let mut qpmin = vec![0.0f32; b];
        elementwise_min(&qp1, &qp2, &mut qpmin);
        let (mut v, mut y) = (vec![0.0f32; b], vec![0.0f32; b]);
        // eq. 23
        soft_next_value(&qmin, alpha, &h, &mut v);
        bootstrap_target(&rewards, &d, gamma, &v, &mut y);
        for i in 0..b {
            let e = rewards[i] as f64 + gamma * (1.0 - d[i] as f64) * ((q1[i].min(q2[i])) as f64 + alpha * h[i] as f64);
            prop_assert!((y[i] as f64 - e).abs() < 1e-4 * e.abs().max(1.0));
        }
        // eq. 32
        bootstrap_target(&rewards, &d, gamma, &qmin, &mut y);
        for i in 0..b {
            let e = rewards[i] as f64 + gamma * (1.0 - d[i] as f64) * q1[i].min(q2[i]) as f64;
            prop_assert!((y[i] as f64 - e).abs() < 1e-4 * e.abs().max(1.0));
        }
        // eqs. 34–35
        mixed_next_value(beta, &qmin, &qpmin, &mut v);
        bootstrap_target(&rewards, &d, gamma, &v, &mut y);
        for i in 0..b {
            let e = rewards[i] as f64 + gamma * (1.0 - d[i] as f64) * (beta * q1[i].min(q2[i]) as f64 + (1.0 - beta) * qp1[i].min(qp2[i]) as f64);
            prop_assert!((y[i] as f64 - e).abs() < 1e-4 * e.abs().max(1.0));
        }
    }

    /// For random distributions, transferred = discrete − log(N/2).
    #[test]
    fn transfer_is_an_offset(seed in seed(), n in 2usize..200) {
        let mut r = rng(seed);
        let z = uniform_vec(n, 4.0, &mut r);
        let (p, lp) = probs_of(&z, n);
        let diff = expected_entropy(&p, &lp, true) - (discrete_entropy(&p, &lp) - (n as f64 / 2.0).ln());
        prop_assert!(diff.abs() < 1e-12);
        prop_assert_eq!(expected_entropy(&p, &lp, false), discrete_entropy(&p, &lp));
        prop_assert!((sampled_entropy(lp[0], n, true) - (-(p[0] * n as f64 / 2.0).ln())).abs() < 1e-9);
    }

    /// Bin grid: centres −1 + (2k+1)/N, symmetric, inside (−1, 1), index ↔ value round trip.
    #[test]
    fn bin_grid(n in 2usize..300) {
        let g = BinGrid::new(n).unwrap();
        for k in 0..n {
            let c = g.value(k) as f64;
            prop_assert!((c - (-1.0 + (2 * k + 1) as f64 / n as f64)).abs() < 1e-6);
            prop_assert!(c > -1.0 && c < 1.0);
            prop_assert!((g.value(k) + g.value(n - 1 - k)).abs() < 1e-6);
            prop_assert_eq!(g.index_of(g.value(k)), k);
        }
        prop_assert_eq!(g.index_of(-1.0), 0);
        prop_assert_eq!(g.index_of(1.0), n - 1);
    }
}

#[test]
fn uniform_distribution_has_entropy_log_two() {
    for n in [2usize, 5, 20, 100] {
        let p = vec![1.0 / n as f64; n];
        let lp: Vec<f64> = p.iter().map(|v| v.ln()).collect();
        assert!((expected_entropy(&p, &lp, true) - 2f64.ln()).abs() < 1e-12);
    }
}

/// The appendix's worked example: a Gaussian exp(−x²/σ²), σ = 0.3, on [−1, 1].
#[test]
fn transferred_entropy_tracks_the_differential_entropy() {
    let sigma = 0.3f64;
    let density = |x: f64| (-x * x / (sigma * sigma)).exp();
    let integrate = |a: f64, b: f64, f: &dyn Fn(f64) -> f64| {
        let steps = 2000;
        let h = (b - a) / steps as f64;
        (0..=steps)
            .map(|i| {
                let w = if i == 0 || i == steps {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                w * f(a + i as f64 * h)
            })
            .sum::<f64>()
            * h
            / 3.0
    };
    let z = integrate(-1.0, 1.0, &density);
    let differential = -integrate(-1.0, 1.0, &|x| {
        let f = density(x) / z;
        f * f.ln()
    });
    let mut discrete = Vec::new();
    for n in [20usize, 50, 100] {
        let p: Vec<f64> =
            (0..n).map(|k| integrate(-1.0 + 2.0 * k as f64 / n as f64, -1.0 + 2.0 * (k + 1) as f64 / n as f64, &density) / z).collect();
        let lp: Vec<f64> = p.iter().map(|v| v.ln()).collect();
        let h = expected_entropy(&p, &lp, true);
        assert!((h - differential).abs() < 0.02, "N = {n}: transferred {h} vs differential {differential}");
        discrete.push(discrete_entropy(&p, &lp));
    }
    assert!(((discrete[1] - discrete[0]) - 2.5f64.ln()).abs() < 0.02, "discrete entropy grew by {}", discrete[1] - discrete[0]);
    assert!(((discrete[2] - discrete[1]) - 2f64.ln()).abs() < 0.02);
}

/// ε-Gaussian: the fraction of random bins per dimension is ε within a binomial bound, the noise
/// has standard deviation σ, and actions stay in [−1, 1].
#[test]
fn epsilon_gaussian_statistics() {
    let grid = BinGrid::new(20).unwrap();
    let (epsilon, sigma) = (0.05, 0.05);
    let explore = BinExploration::EpsilonGaussian { epsilon, sigma };
    let mut r = rng(9);
    let draws = 40_000;
    let greedy = [10usize, 0, 19];
    let mut random = [0usize; 3];
    let mut noise = Vec::new();
    let mut out = [0.0f32; 3];
    for _ in 0..draws {
        explore.sample(&greedy, &grid, &mut r, &mut out);
        for d in 0..3 {
            assert!((-1.0..=1.0).contains(&out[d]));
            let dev = out[d] as f64 - grid.value(greedy[d]) as f64;
            if dev.abs() > 0.3 {
                random[d] += 1;
            } else if d == 0 {
                noise.push(dev);
            }
        }
    }
    // A random bin lands within 0.3 of the greedy one for 5 or 6 of 20 bins: correct for those.
    for (d, &count) in random.iter().enumerate() {
        let near = if d == 0 { 6.0 } else { 3.0 };
        let p = epsilon * (1.0 - near / 20.0);
        let mean = draws as f64 * p;
        let sd = (draws as f64 * p * (1.0 - p)).sqrt();
        assert!((count as f64 - mean).abs() < 4.0 * sd, "dimension {d}: {count} far bins, expected {mean} ± {sd}");
    }
    let sd = (noise.iter().map(|x| x * x).sum::<f64>() / noise.len() as f64).sqrt();
    assert!((sd - sigma).abs() < 0.005, "noise sd {sd}");
}

/// β: exactly 1 until T_β, then the recurrence to its closed form, never below β_min.
#[test]
fn qpc_beta_schedule() {
    let (t_beta, decay, beta_min) = (1000u64, 1.0 - 5e-3, 0.5);
    let mut s = BetaSchedule::new(t_beta, decay, beta_min);
    for t in 0..=t_beta {
        s.advance(t);
        assert_eq!(s.beta, 1.0, "β moved at step {t}");
    }
    for t in t_beta + 1..t_beta + 5000 {
        s.advance(t);
        let closed = beta_min + (1.0 - beta_min) * decay.powi((t - t_beta) as i32);
        assert!((s.beta - closed).abs() < 1e-12, "step {t}: {} vs {closed}", s.beta);
        assert!(s.beta >= beta_min);
    }
}
