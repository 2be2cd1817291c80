//! DDPG — deep deterministic policy gradient (Lillicrap et al. 2016), the baseline, in the form
//! the TD3 paper re-tuned ("OurDDPG" of sfujimoto/TD3): one critic, no target smoothing, actor and
//! targets updated every step, Gaussian exploration σ = 0.1, 256-256 networks, Adam 3e-4, τ = 0.005.
//!
//! It is TD3 with its three additions switched off, so it runs on the same code path.

use super::td3::{Td3, Td3Config};
use super::{Agent, AlgoId, Algorithm, CommonConfig};
use crate::error::Result;
use crate::rng::SeededRng;
use serde::{Deserialize, Serialize};

crate::described! {
    /// DDPG's hyperparameters: TD3's with one critic, no smoothing and no delay.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields, default)]
    pub struct DdpgConfig {
        /// The shared TD3 settings, with `twin_critics = false`, `target_noise = 0`, `policy_delay = 1`.
        pub td3: Td3Config,
    }
}

impl Default for DdpgConfig {
    fn default() -> Self {
        Self { td3: Td3Config { twin_critics: false, target_noise: 0.0, policy_delay: 1, ..Td3Config::default() } }
    }
}

impl Algorithm for DdpgConfig {
    const METRICS: &'static [&'static str] = <Td3Config as Algorithm>::METRICS;

    fn for_task(_lr: f64) -> Self {
        Self::default()
    }

    fn common(&self) -> &CommonConfig {
        &self.td3.common
    }

    fn common_mut(&mut self) -> &mut CommonConfig {
        &mut self.td3.common
    }

    fn validate(&self) -> Result<()> {
        self.td3.validate()
    }

    fn build(&self, obs_dim: usize, act_dim: usize, rng: &mut SeededRng) -> Result<Box<dyn Agent>> {
        Ok(Box::new(ddpg(self.clone(), obs_dim, act_dim, rng)?))
    }
}

/// A fresh DDPG agent.
pub fn ddpg(cfg: DdpgConfig, obs_dim: usize, act_dim: usize, rng: &mut SeededRng) -> Result<Td3> {
    Td3::with_id(AlgoId::Ddpg, cfg.td3, obs_dim, act_dim, rng)
}
