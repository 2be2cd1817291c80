//! Hopper-v5 (`docs/TASKS.md#hopper`): hop forward; healthy while upright.

use super::{planar, ResetNoise, Reward, StepContext, Task};
use crate::env::Info;
use crate::physics::World;
use crate::task_id::TaskId;

/// Hopper-v5's options (Gymnasium's names and defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct HopperConfig {
    /// Weight of the forward velocity (default: 1.0).
    pub forward_reward_weight: f64,
    /// Weight of Σa² (default: 1e-3).
    pub ctrl_cost_weight: f64,
    /// Reward per healthy step (default: 1.0).
    pub healthy_reward: f64,
    /// End the episode when unhealthy (default: true).
    pub terminate_when_unhealthy: bool,
    /// Open range of `state_vector()[2:]` (default: (−100, 100)).
    pub healthy_state_range: (f64, f64),
    /// Open range of the torso height (default: (0.7, ∞)).
    pub healthy_z_range: (f64, f64),
    /// Open range of the torso angle (default: (−0.2, 0.2)).
    pub healthy_angle_range: (f64, f64),
    /// Reset noise scale (default: 5e-3).
    pub reset_noise_scale: f64,
    /// Leave `x` out of the observation (default: true).
    pub exclude_current_positions_from_observation: bool,
}

impl Default for HopperConfig {
    fn default() -> Self {
        Self {
            forward_reward_weight: 1.0,
            ctrl_cost_weight: 1e-3,
            healthy_reward: 1.0,
            terminate_when_unhealthy: true,
            healthy_state_range: (-100.0, 100.0),
            healthy_z_range: (0.7, f64::INFINITY),
            healthy_angle_range: (-0.2, 0.2),
            reset_noise_scale: 5e-3,
            exclude_current_positions_from_observation: true,
        }
    }
}

/// The Hopper task.
pub struct Hopper {
    /// Options.
    pub cfg: HopperConfig,
}

impl Hopper {
    /// The task with `cfg`.
    pub fn new(cfg: HopperConfig) -> Self {
        Self { cfg }
    }

    /// Gymnasium's `is_healthy` (all comparisons strict).
    pub fn is_healthy(&self, world: &World) -> bool {
        let (q, v) = (world.qpos(), world.qvel());
        let inside = |x: f64, r: (f64, f64)| r.0 < x && x < r.1;
        q[2..].iter().chain(v).all(|&x| inside(x, self.cfg.healthy_state_range))
            && inside(q[1], self.cfg.healthy_z_range)
            && inside(q[2], self.cfg.healthy_angle_range)
    }
}

impl Task for Hopper {
    fn id(&self) -> TaskId {
        TaskId::Hopper
    }
    fn observation_dim(&self) -> usize {
        if self.cfg.exclude_current_positions_from_observation {
            11
        } else {
            12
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
