//! QPC's mixing weight β between the decomposed and the continuous policy (Algorithm 3).
//!
//! `β = 1` for the first `T_β` steps; after that every step `β ← (β − β_min) β⁻ + β_min`, so that
//! `β(t) = β_min + (1 − β_min)(β⁻)^(t − T_β)` for `t > T_β`, never below `β_min`.

use serde::{Deserialize, Serialize};

/// The β schedule's parameters and current value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BetaSchedule {
    /// Current β.
    pub beta: f64,
    /// `T_β`: steps with β = 1 (`docs/ALGORITHMS.md#d11`: 2e5, Table 3).
    pub t_beta: u64,
    /// `β⁻`: decay factor per step (default: 1 − 5e-6).
    pub decay: f64,
    /// `β_min` (default: 0.5).
    pub beta_min: f64,
}

impl BetaSchedule {
    /// A schedule starting at β = 1.
    pub fn new(t_beta: u64, decay: f64, beta_min: f64) -> Self {
        Self { beta: 1.0, t_beta, decay, beta_min }
    }

    /// Advances β for the environment step `t` (Algorithm 3: "if t > T_β then β ← …").
    pub fn advance(&mut self, t: u64) {
        if t > self.t_beta {
            self.beta = (self.beta - self.beta_min) * self.decay + self.beta_min;
        }
    }
}
