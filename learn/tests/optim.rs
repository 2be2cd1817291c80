//! Adam minimises a known quadratic and one step equals the closed-form update; the bounded
//! scalar stays in its bounds; Polyak averaging moves targets by exactly τ and τ = 1 is a copy.

mod common;

use common::*;
use learn::adam::{Adam, AdamConfig, BoundedScalar};
use learn::soft_update::soft_update;
use proptest::prelude::*;

#[test]
fn adam_minimises_a_quadratic() {
    // f(x) = Σ c_i (x_i − t_i)², minimum at t.
    let t = [1.5f64, -2.0, 0.25, 3.0];
    let c = [1.0f64, 10.0, 0.1, 3.0];
    let mut x = [0.0f64; 4];
    let mut adam = Adam::new(4, AdamConfig::with_lr(0.05));
    for _ in 0..3000 {
        let g: Vec<f64> = (0..4).map(|i| 2.0 * c[i] * (x[i] - t[i])).collect();
        adam.step(&mut x, &g).unwrap();
    }
    for i in 0..4 {
        assert!((x[i] - t[i]).abs() < 1e-3, "x[{i}] = {} not at {}", x[i], t[i]);
    }
}

proptest! {
    #[test]
    fn adam_first_steps_match_closed_form(seed in seed(), lr in 1e-4f64..1e-1) {
        let mut r = rng(seed);
        let p0 = uniform_vec(5, 1.0, &mut r);
        let g1 = uniform_vec(5, 2.0, &mut r);
        let g2 = uniform_vec(5, 2.0, &mut r);
        let mut p = p0.clone();
        let mut adam = Adam::new(5, AdamConfig::with_lr(lr));
        adam.step(&mut p, &g1).unwrap();
        // Step 1: m̂ = g, v̂ = g², so Δ = −lr · g / (|g| + ε).
        for i in 0..5 {
            let expected = p0[i] - lr * g1[i] / (g1[i].abs() + 1e-8);
            prop_assert!((p[i] - expected).abs() < 1e-6 * lr, "{} vs {expected}", p[i]);
        }
        let p1 = p.clone();
        adam.step(&mut p, &g2).unwrap();
        for i in 0..5 {
            let m = 0.9 * 0.1 * g1[i] + 0.1 * g2[i];
            let v = 0.999 * 0.001 * g1[i] * g1[i] + 0.001 * g2[i] * g2[i];
            let expected = p1[i] - lr * (m / (1.0 - 0.81)) / ((v / (1.0 - 0.999f64.powi(2))).sqrt() + 1e-8);
            // Moments are stored in f32: within 1e-6 of the learning rate.
            prop_assert!((p[i] - expected).abs() < 1e-6 * lr, "{} vs {expected}", p[i]);
        }
    }

    #[test]
    fn gradient_clipping_bounds_the_step_input(seed in seed()) {
        let mut r = rng(seed);
        let g = uniform_vec(6, 100.0, &mut r);
        let norm = g.iter().map(|x| x * x).sum::<f64>().sqrt();
        let cfg = AdamConfig { max_grad_norm: Some(1.0), ..AdamConfig::with_lr(0.1) };
        let mut clipped = Adam::new(6, cfg);
        let mut plain = Adam::new(6, AdamConfig::with_lr(0.1));
        let (mut a, mut b) = (vec![0.0; 6], vec![0.0; 6]);
        clipped.step(&mut a, &g).unwrap();
        let scaled: Vec<f64> = g.iter().map(|x| x / norm).collect();
        plain.step(&mut b, &scaled).unwrap();
        for i in 0..6 { prop_assert!((a[i] - b[i]).abs() < 1e-6 * b[i].abs() + 1e-12); }
    }

    #[test]
    fn soft_update_moves_by_tau(seed in seed(), tau in 0.0f64..=1.0) {
        let mut r = rng(seed);
        let online = uniform_vec(20, 5.0, &mut r);
        let before = uniform_vec(20, 5.0, &mut r);
        let mut target = before.clone();
        soft_update(&mut target, &online, tau);
        for i in 0..20 {
            let expected = before[i] + tau * (online[i] - before[i]);
            prop_assert!((target[i] - expected).abs() < 1e-12);
        }
    }

    #[test]
    fn bounded_scalar_stays_in_bounds(seed in seed()) {
        let mut r = rng(seed);
        let mut s = BoundedScalar::new(0.0, -10.0, 2.0, AdamConfig::with_lr(0.5)).unwrap();
        for g in uniform_vec(200, 10.0, &mut r) {
            s.step(g).unwrap();
            prop_assert!((-10.0..=2.0).contains(&s.value()));
        }
    }
}

#[test]
fn soft_update_with_tau_one_is_a_copy() {
    let online = [1.0f32, -2.5, 3.25e-8];
    let mut target = [7.0f32, 8.0, 9.0];
    soft_update(&mut target, &online, 1.0);
    assert_eq!(target, online);
}

#[test]
fn non_finite_gradient_is_rejected_and_changes_nothing() {
    let mut adam = Adam::new(2, AdamConfig::default());
    let mut p = [1.0f32, 2.0];
    assert!(adam.step(&mut p, &[f32::NAN, 0.0]).is_err());
    assert_eq!(p, [1.0, 2.0]);
    assert_eq!(adam.steps(), 0);
}

#[test]
fn bounded_scalar_rejects_a_start_outside_its_bounds() {
    assert!(BoundedScalar::new(3.0, -10.0, 2.0, AdamConfig::default()).is_err());
}
