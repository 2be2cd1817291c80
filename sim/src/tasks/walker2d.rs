//! Walker2d-v5 (`docs/TASKS.md#walker2d`): walk forward on two legs; healthy while upright.

use super::{planar, ResetNoise, Reward, StepContext, Task};
use crate::env::Info;
use crate::physics::World;
use crate::task_id::TaskId;

/// Walker2d-v5's options (Gymnasium's names and defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct Walker2dConfig {
    /// Weight of the forward velocity (default: 1.0).
    pub forward_reward_weight: f64,
    /// Weight of Σa² (default: 1e-3).
    pub ctrl_cost_weight: f64,
    /// Reward per healthy step (default: 1.0).
    pub healthy_reward: f64,
    /// End the episode when unhealthy (default: true).
    pub terminate_when_unhealthy: bool,
    /// Open range of the torso height (default: (0.8, 2.0)).
    pub healthy_z_range: (f64, f64),
    /// Open range of the torso angle (default: (−1, 1)).
    pub healthy_angle_range: (f64, f64),
    /// Reset noise scale (default: 5e-3).
    pub reset_noise_scale: f64,
    /// Leave `x` out of the observation (default: true).
    pub exclude_current_positions_from_observation: bool,
}

impl Default for Walker2dConfig {
    fn default() -> Self {
        Self {
            forward_reward_weight: 1.0,
            ctrl_cost_weight: 1e-3,
            healthy_reward: 1.0,
            terminate_when_unhealthy: true,
            healthy_z_range: (0.8, 2.0),
            healthy_angle_range: (-1.0, 1.0),
            reset_noise_scale: 5e-3,
            exclude_current_positions_from_observation: true,
        }
    }
}

/// The Walker2d task.
pub struct Walker2d {
    /// Options.
    pub cfg: Walker2dConfig,
}

impl Walker2d {
    /// The task with `cfg`.
    pub fn new(cfg: Walker2dConfig) -> Self {
        Self { cfg }
    }

    /// Gymnasium's `is_healthy` (strict; no state-range check).
    pub fn is_healthy(&self, world: &World) -> bool {
        let q = world.qpos();
        let inside = |x: f64, r: (f64, f64)| r.0 < x && x < r.1;
        inside(q[1], self.cfg.healthy_z_range) && inside(q[2], self.cfg.healthy_angle_range)
    }
}

impl Task for Walker2d {
    fn id(&self) -> TaskId {
        TaskId::Walker2d
    }
    fn observation_dim(&self) -> usize {
        if self.cfg.exclude_current_positions_from_observation {
            17
        } else {
            18
        }
    }
    fn observe(&self, world: &World) -> Vec<f64> {
        planar::observe(world, self.cfg.exclude_current_positions_from_observation)
    }
    fn position(&self, world: &World) -> [f64; 2] {
        [world.qpos()[0], 0.0]
    }
    fn reward(&self, s: &StepContext) -> Reward {
        let c = &self.cfg;
        let weights = planar::Weights {
            forward_reward_weight: c.forward_reward_weight,
            ctrl_cost_weight: c.ctrl_cost_weight,
            healthy_reward: c.healthy_reward,
            terminate_when_unhealthy: c.terminate_when_unhealthy,
        };
        planar::reward(s, weights, self.is_healthy(s.world))
    }
    fn info(&self, s: &StepContext, r: &Reward) -> Info {
        planar::info(s, r)
    }
    fn reset_noise(&self) -> ResetNoise {
        ResetNoise::Uniform(self.cfg.reset_noise_scale)
    }
    fn reset_info(&self, world: &World) -> Info {
        planar::reset_info(world)
    }
}
