//! HalfCheetah-v5 (`docs/TASKS.md#halfcheetah`): run forward; never terminates.

use super::{control_cost, ResetNoise, Reward, StepContext, Task};
use crate::env::Info;
use crate::physics::World;
use crate::task_id::TaskId;

/// HalfCheetah-v5's options (Gymnasium's names and defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct HalfCheetahConfig {
    /// Weight of the forward velocity (default: 1.0).
    pub forward_reward_weight: f64,
    /// Weight of Σa² (default: 0.1).
    pub ctrl_cost_weight: f64,
    /// Reset noise scale: uniform on qpos, Gaussian on qvel (default: 0.1).
    pub reset_noise_scale: f64,
    /// Leave `x` out of the observation (default: true).
    pub exclude_current_positions_from_observation: bool,
}

impl Default for HalfCheetahConfig {
    fn default() -> Self {
        Self { forward_reward_weight: 1.0, ctrl_cost_weight: 0.1, reset_noise_scale: 0.1, exclude_current_positions_from_observation: true }
    }
}

/// The HalfCheetah task.
pub struct HalfCheetah {
    /// Options.
    pub cfg: HalfCheetahConfig,
}

impl HalfCheetah {
    /// The task with `cfg`.
    pub fn new(cfg: HalfCheetahConfig) -> Self {
        Self { cfg }
    }
}

impl Task for HalfCheetah {
    fn id(&self) -> TaskId {
        TaskId::HalfCheetah
    }
    fn observation_dim(&self) -> usize {
        if self.cfg.exclude_current_positions_from_observation {
            17
        } else {
            18
        }
    }
    fn observe(&self, world: &World) -> Vec<f64> {
        let skip = usize::from(self.cfg.exclude_current_positions_from_observation);
        let (q, v) = (world.qpos(), world.qvel());
        q[skip..].iter().chain(v).copied().collect() // velocities are not clipped
    }
    fn position(&self, world: &World) -> [f64; 2] {
        [world.qpos()[0], 0.0]
    }
    /// No health rule and no termination: every episode runs to the time limit.
    fn reward(&self, s: &StepContext) -> Reward {
        Reward {
            forward: self.cfg.forward_reward_weight * s.velocity[0],
            ctrl_cost: control_cost(self.cfg.ctrl_cost_weight, s.action),
            healthy: true,
            ..Reward::default()
        }
    }
    fn info(&self, s: &StepContext, r: &Reward) -> Info {
        Info::from([
            ("x_position", s.world.qpos()[0]),
            ("x_velocity", s.velocity[0]),
            ("reward_forward", r.forward),
            ("reward_ctrl", -r.ctrl_cost),
        ])
    }
    fn reset_noise(&self) -> ResetNoise {
        ResetNoise::UniformGaussian(self.cfg.reset_noise_scale)
    }
    fn reset_info(&self, world: &World) -> Info {
        Info::from([("x_position", world.qpos()[0])])
    }
}
