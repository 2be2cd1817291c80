//! The loss functions and critic targets of every algorithm, as pure functions of the network
//! outputs returning the loss and its gradient with respect to those outputs.
//!
//! Layouts: per-sample vectors are columns (`dim × B`, column-major). A decomposed output is
//! `M·N × B` with entry `(m, n)` of sample `b` at `b·M·N + m·N + n`, and so are the critic values on
//! the single-coordinate variants `{c_n, ã}_m`. Gradients are written into `grad` (overwritten).

use crate::real::Real;

/// `y_b = r_b + γ (1 − d_b) v_b`: the bootstrapped target shared by eqs. 23, 32, 35 and the baselines.
/// `terminated` is 1.0 only for true terminations (time-limit truncations bootstrap).
pub fn bootstrap_target(rewards: &[f32], terminated: &[f32], gamma: f64, next_value: &[f32], out: &mut [f32]) {
    for (((y, &r), &d), &v) in out.iter_mut().zip(rewards).zip(terminated).zip(next_value) {
        *y = (r as f64 + gamma * (1.0 - d as f64) * v as f64) as f32;
    }
}

/// Eq. 23's next-state value: `min_j Q'_j(s', ã') + α Σ_m H_m(ã'_m)`.
pub fn soft_next_value(q_min: &[f32], alpha: f64, entropy_sum: &[f32], out: &mut [f32]) {
    for ((v, &q), &h) in out.iter_mut().zip(q_min).zip(entropy_sum) {
        *v = (q as f64 + alpha * h as f64) as f32;
    }
}

/// Eq. 35's next-state value: `β Q'_d + (1 − β) Q'_p`.
pub fn mixed_next_value(beta: f64, q_decomposed: &[f32], q_policy: &[f32], out: &mut [f32]) {
    for ((v, &qd), &qp) in out.iter_mut().zip(q_decomposed).zip(q_policy) {
        *v = (beta * qd as f64 + (1.0 - beta) * qp as f64) as f32;
    }
}

/// `out = min(a, b)` element-wise (the `min_j` over twin critics).
pub fn elementwise_min<T: Real>(a: &[T], b: &[T], out: &mut [T]) {
    for ((o, &x), &y) in out.iter_mut().zip(a).zip(b) {
        *o = if y < x { y } else { x };
    }
}

/// Critic regression (eqs. 23, 32, 35): `J = mean_b (Q_b − y_b)²`; `∂J/∂Q_b = 2 (Q_b − y_b)/B`.
pub fn critic_loss<T: Real>(q: &[T], targets: &[T], grad: &mut [T]) -> f64 {
    let b = q.len() as f64;
    let mut loss = 0.0;
    for ((g, &qi), &yi) in grad.iter_mut().zip(q).zip(targets) {
        let e = qi.to_f64() - yi.to_f64();
        loss += e * e;
        *g = T::from_f64(2.0 * e / b);
    }
    loss / b
}

/// Eq. 24, SD2PC's policy loss:
/// `J = (1/B) Σ_b Σ_m Σ_n π_m(n|s) (α log π_m(n|s) − (1/M) min_j Q_j(s, {c_n, ã}_m))`,
/// with `q_min` the critic values (constants). Writes `∂J/∂logits`.
pub fn sd2pc_policy_loss<T: Real>(probs: &[T], log_probs: &[T], q_min: &[T], alpha: f64, m: usize, n: usize, grad_logits: &mut [T]) -> f64 {
    let batch = probs.len() / (m * n);
    let (inv_b, inv_m) = (1.0 / batch as f64, 1.0 / m as f64);
    let mut loss = 0.0;
    for (((p, lp), q), g) in
        probs.chunks_exact(n).zip(log_probs.chunks_exact(n)).zip(q_min.chunks_exact(n)).zip(grad_logits.chunks_exact_mut(n))
    {
        // f_k = α log p_k − q_k/M; ∂J/∂p_k = (f_k + α)/B; through the softmax the constant α cancels.
        let mut inner = 0.0;
        for k in 0..n {
            let f = alpha * lp[k].to_f64() - inv_m * q[k].to_f64();
            loss += p[k].to_f64() * f;
            inner += p[k].to_f64() * f;
        }
        for k in 0..n {
            let f = alpha * lp[k].to_f64() - inv_m * q[k].to_f64();
            g[k] = T::from_f64(inv_b * p[k].to_f64() * (f - inner));
        }
    }
    loss * inv_b
}

/// Eq. 30, SD2PC-KL's policy loss:
/// `J = (1/B) Σ_b (1/M) Σ_m KL(π_m(·|s) ‖ softmax_n(min_j Q_j(s, {c_n, ã}_m) / (α M)))`.
/// Writes `∂J/∂logits`.
pub fn sd2pc_kl_policy_loss<T: Real>(
    probs: &[T],
    log_probs: &[T],
    q_min: &[T],
    alpha: f64,
    m: usize,
    n: usize,
    grad_logits: &mut [T],
) -> f64 {
    let batch = probs.len() / (m * n);
    let scale = 1.0 / (batch as f64 * m as f64);
    let temp = 1.0 / (alpha * m as f64);
    let mut loss = 0.0;
    let mut log_target = vec![0.0f64; n];
    for (((p, lp), q), g) in
        probs.chunks_exact(n).zip(log_probs.chunks_exact(n)).zip(q_min.chunks_exact(n)).zip(grad_logits.chunks_exact_mut(n))
    {
        let zmax = q.iter().map(|v| v.to_f64() * temp).fold(f64::NEG_INFINITY, f64::max);
        let lse = zmax + q.iter().map(|v| (v.to_f64() * temp - zmax).exp()).sum::<f64>().ln();
        for k in 0..n {
            log_target[k] = q[k].to_f64() * temp - lse;
        }
        // KL = Σ p (log p − log t); ∂KL/∂p_k = log p_k − log t_k + 1, the 1 cancels in the softmax.
        let mut inner = 0.0;
        for k in 0..n {
            let f = lp[k].to_f64() - log_target[k];
            loss += p[k].to_f64() * f;
            inner += p[k].to_f64() * f;
        }
        for k in 0..n {
            let f = lp[k].to_f64() - log_target[k];
            g[k] = T::from_f64(scale * p[k].to_f64() * (f - inner));
        }
    }
    loss * scale
}

/// The temperature loss `J(α) = α (H − H̄)` with `α = exp(log α)` (SAC paper eq. 18; SD2PC uses the
/// expected per-dimension entropy of eq. 27 for `H`). Returns `(J, ∂J/∂log α)`.
pub fn temperature_loss(log_alpha: f64, entropy: f64, target_entropy: f64) -> (f64, f64) {
    let alpha = log_alpha.exp();
    let j = alpha * (entropy - target_entropy);
    (j, j)
}

/// Eq. 33, the decomposed Q loss: `J = (1/B) Σ_b Σ_m Σ_n (Q_d(s)_{m,n} − q_{m,n})²`, with
/// `q = min_j Q_j(s, {c_n, μ(s)}_m)` constant. Writes `∂J/∂Q_d`.
pub fn decomposed_q_loss<T: Real>(qd: &[T], q_min: &[T], batch: usize, grad: &mut [T]) -> f64 {
    let inv_b = 1.0 / batch as f64;
    let mut loss = 0.0;
    for ((g, &a), &b) in grad.iter_mut().zip(qd).zip(q_min) {
        let e = a.to_f64() - b.to_f64();
        loss += e * e;
        *g = T::from_f64(2.0 * e * inv_b);
    }
    loss * inv_b
}

/// The deterministic actor loss of TD3, DDPG, QPC, D3PC-CA and TD3-DQ: `J = −mean_b Q(s_b, μ(s_b))`.
/// Given `∂Q/∂a`, writes `∂J/∂a = −(∂Q/∂a)/B`.
pub fn deterministic_actor_loss<T: Real>(q: &[T], dq_da: &[T], grad_actions: &mut [T]) -> f64 {
    let inv_b = 1.0 / q.len() as f64;
    for (g, &d) in grad_actions.iter_mut().zip(dq_da) {
        *g = T::from_f64(-d.to_f64() * inv_b);
    }
    -q.iter().map(|v| v.to_f64()).sum::<f64>() * inv_b
}

/// SAC's bounds on the actor's log standard deviation (as Stable-Baselines3).
pub const LOG_STD_BOUNDS: (f64, f64) = (-20.0, 2.0);

/// `log(1 − tanh(u)²)`, computed stably as `2 (log 2 − u − softplus(−2u))`.
pub fn log_one_minus_tanh_sq(u: f64) -> f64 {
    let softplus = |x: f64| if x > 30.0 { x } else { x.exp().ln_1p() };
    2.0 * (std::f64::consts::LN_2 - u - softplus(-2.0 * u))
}

/// A tanh-squashed Gaussian sample by reparameterisation: `u = μ + σ ε`, `a = tanh u`, and
/// `log π(a|s) = Σ_i [−ε_i²/2 − log σ_i − log(2π)/2 − log(1 − tanh(u_i)²)]` per sample.
/// `log_std` is clamped to [`LOG_STD_BOUNDS`].
pub fn squashed_gaussian<T: Real>(mean: &[T], log_std: &[T], eps: &[T], dim: usize, actions: &mut [T], log_probs: &mut [T]) {
    let half_log_2pi = 0.5 * (2.0 * std::f64::consts::PI).ln();
    for (b, lp) in log_probs.iter_mut().enumerate() {
        let mut total = 0.0;
        for i in b * dim..(b + 1) * dim {
            let ls = log_std[i].to_f64().clamp(LOG_STD_BOUNDS.0, LOG_STD_BOUNDS.1);
            let e = eps[i].to_f64();
            let u = mean[i].to_f64() + ls.exp() * e;
            actions[i] = T::from_f64(u.tanh());
            total += -0.5 * e * e - ls - half_log_2pi - log_one_minus_tanh_sq(u);
        }
        *lp = T::from_f64(total);
    }
}

/// SAC's actor loss `J = mean_b (α log π(a_b|s_b) − min_j Q_j(s_b, a_b))` with `a` the
/// reparameterised sample of [`squashed_gaussian`]. Given `∂Q/∂a` of the minimum critic, writes
/// `∂J/∂mean` and `∂J/∂log_std` (zero where `log_std` is clamped).
#[allow(clippy::too_many_arguments)]
pub fn sac_actor_loss<T: Real>(
    mean: &[T],
    log_std: &[T],
    eps: &[T],
    dim: usize,
    alpha: f64,
    log_probs: &[T],
    q_min: &[T],
    dq_da: &[T],
    grad_mean: &mut [T],
    grad_log_std: &mut [T],
) -> f64 {
    let batch = q_min.len();
    let inv_b = 1.0 / batch as f64;
    for i in 0..batch * dim {
        let raw = log_std[i].to_f64();
        let ls = raw.clamp(LOG_STD_BOUNDS.0, LOG_STD_BOUNDS.1);
        let (sigma, e) = (ls.exp(), eps[i].to_f64());
        let u = mean[i].to_f64() + sigma * e;
        let a = u.tanh();
        let dq = dq_da[i].to_f64() * (1.0 - a * a); // ∂Q/∂u
        let dlogp_du = 2.0 * a; // −∂ log(1 − tanh²u)/∂u
        grad_mean[i] = T::from_f64(inv_b * (alpha * dlogp_du - dq));
        let inside = raw > LOG_STD_BOUNDS.0 && raw < LOG_STD_BOUNDS.1;
        grad_log_std[i] =
            if inside { T::from_f64(inv_b * (alpha * (-1.0 + dlogp_du * sigma * e) - dq * sigma * e)) } else { T::zero_impl() };
    }
    log_probs.iter().zip(q_min).map(|(lp, q)| alpha * lp.to_f64() - q.to_f64()).sum::<f64>() * inv_b
}
