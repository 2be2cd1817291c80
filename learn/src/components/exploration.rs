//! Exploration noise: ε-Gaussian over bins (eq. 31) and its ablations, and Gaussian action noise.

use crate::bins::BinGrid;
use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// How a decomposed greedy policy explores (appendix E.3).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum BinExploration {
    /// Eq. 31: per dimension a uniformly random bin with probability ε, else the greedy one,
    /// then Gaussian noise of standard deviation σ on the value (default: ε = 0.05, σ = 0.05).
    EpsilonGaussian {
        /// Probability of a random bin.
        epsilon: f64,
        /// Standard deviation of the added noise.
        sigma: f64,
    },
    /// ε-greedy alone (ablation default ε = 0.1).
    EpsilonGreedy {
        /// Probability of a random bin.
        epsilon: f64,
    },
    /// Gaussian noise alone (ablation default σ = 0.1).
    Gaussian {
        /// Standard deviation of the added noise.
        sigma: f64,
    },
}

impl Default for BinExploration {
    fn default() -> Self {
        BinExploration::EpsilonGaussian { epsilon: 0.05, sigma: 0.05 }
    }
}

impl BinExploration {
    /// Checks ε ∈ [0, 1] and σ ≥ 0 (finite); the error names the key.
    pub fn validate(self) -> crate::error::Result<()> {
        let (epsilon, sigma) = self.parts();
        crate::settings::within("exploration.epsilon", epsilon, 0.0, 1.0)?;
        crate::settings::non_negative("exploration.sigma", sigma)
    }

    fn parts(self) -> (f64, f64) {
        match self {
            BinExploration::EpsilonGaussian { epsilon, sigma } => (epsilon, sigma),
            BinExploration::EpsilonGreedy { epsilon } => (epsilon, 0.0),
            BinExploration::Gaussian { sigma } => (0.0, sigma),
        }
    }

    /// Writes the exploratory continuous action for the greedy bins `greedy` (one per dimension)
    /// into `out`, clipped to `[-1, 1]`; returns how many dimensions took a random bin.
    pub fn sample(self, greedy: &[usize], grid: &BinGrid, rng: &mut impl Rng, out: &mut [f32]) -> usize {
        let (epsilon, sigma) = self.parts();
        let mut random = 0;
        for (o, &g) in out.iter_mut().zip(greedy) {
            let bin = if epsilon > 0.0 && rng.random::<f64>() < epsilon {
                random += 1;
                rng.random_range(0..grid.len())
            } else {
                g
            };
            let noise = if sigma > 0.0 { sigma * standard_normal(rng) } else { 0.0 };
            *o = (grid.value(bin) as f64 + noise).clamp(-1.0, 1.0) as f32;
        }
        random
    }
}

/// One standard normal draw.
pub fn standard_normal(rng: &mut impl Rng) -> f64 {
    Normal::new(0.0, 1.0).expect("unit normal").sample(rng)
}

/// `a ← clip(a + N(0, σ²), −1, 1)` element-wise.
pub fn add_gaussian_noise(actions: &mut [f32], sigma: f64, rng: &mut impl Rng) {
    for a in actions {
        *a = (*a as f64 + sigma * standard_normal(rng)).clamp(-1.0, 1.0) as f32;
    }
}
