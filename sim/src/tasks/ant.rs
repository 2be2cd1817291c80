//! Ant-v5 (`docs/TASKS.md#ant`): walk forward on four legs; healthy while the torso height is in
//! range.

use super::{control_cost, ResetNoise, Reward, StepContext, Task};
use crate::env::Info;
use crate::physics::World;
use crate::task_id::TaskId;

/// Ant-v5's options (Gymnasium's names and defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct AntConfig {
    /// Weight of the forward velocity (default: 1).
    pub forward_reward_weight: f64,
    /// Weight of Σa² (default: 0.5).
    pub ctrl_cost_weight: f64,
    /// Weight of Σ clip(cfrc_ext)² (default: 5e-4).
    pub contact_cost_weight: f64,
    /// Reward per healthy step (default: 1.0).
    pub healthy_reward: f64,
    /// End the episode when unhealthy (default: true).
    pub terminate_when_unhealthy: bool,
    /// Closed range of the torso height (default: [0.2, 1.0]).
    pub healthy_z_range: (f64, f64),
    /// Range contact forces are clipped to (default: (−1, 1)).
    pub contact_force_range: (f64, f64),
    /// Reset noise scale: uniform on qpos, Gaussian on qvel (default: 0.1).
    pub reset_noise_scale: f64,
    /// Leave `x, y` out of the observation (default: true).
    pub exclude_current_positions_from_observation: bool,
    /// Append the clipped contact forces of the 13 bodies (default: true).
    pub include_cfrc_ext_in_observation: bool,
}

impl Default for AntConfig {
    fn default() -> Self {
        Self {
            forward_reward_weight: 1.0,
            ctrl_cost_weight: 0.5,
            contact_cost_weight: 5e-4,
            healthy_reward: 1.0,
            terminate_when_unhealthy: true,
            healthy_z_range: (0.2, 1.0),
            contact_force_range: (-1.0, 1.0),
            reset_noise_scale: 0.1,
            exclude_current_positions_from_observation: true,
            include_cfrc_ext_in_observation: true,
        }
    }
}

/// The Ant task.
pub struct Ant {
    /// Options.
    pub cfg: AntConfig,
}

impl Ant {
    /// The task with `cfg`.
    pub fn new(cfg: AntConfig) -> Self {
        Self { cfg }
    }

    /// Gymnasium's `is_healthy`: a finite state and the torso height inside the closed range.
    pub fn is_healthy(&self, world: &World) -> bool {
        let (q, v) = (world.qpos(), world.qvel());
        let (lo, hi) = self.cfg.healthy_z_range;
        q.iter().chain(v).all(|x| x.is_finite()) && lo <= q[2] && q[2] <= hi
    }

    /// `clip(cfrc_ext, contact_force_range)` of all 14 bodies (the world's first), flattened.
    pub(crate) fn clipped_contact_forces(&self, world: &World) -> Vec<f64> {
        let (lo, hi) = self.cfg.contact_force_range;
        world.cfrc_ext().iter().flatten().map(|f| f.clamp(lo, hi)).collect()
    }
}

impl Task for Ant {
    fn id(&self) -> TaskId {
        TaskId::Ant
    }
    fn observation_dim(&self) -> usize {
        27 + if self.cfg.exclude_current_positions_from_observation { 0 } else { 2 }
            + if self.cfg.include_cfrc_ext_in_observation { 78 } else { 0 }
    }
    fn observe(&self, world: &World) -> Vec<f64> {
        let skip = if self.cfg.exclude_current_positions_from_observation { 2 } else { 0 };
        let (q, v) = (world.qpos(), world.qvel());
        let mut obs: Vec<f64> = q[skip..].iter().chain(v).copied().collect();
        if self.cfg.include_cfrc_ext_in_observation {
            obs.extend_from_slice(&self.clipped_contact_forces(world)[6..]); // bodies 1..14
        }
        obs
    }
    fn position(&self, world: &World) -> [f64; 2] {
        let torso = world.xpos()[1]; // main_body = 1: the torso frame
        [torso[0], torso[1]]
    }
    fn reward(&self, s: &StepContext) -> Reward {
        let healthy = self.is_healthy(s.world);
        Reward {
            forward: self.cfg.forward_reward_weight * s.velocity[0],
            survive: if healthy { self.cfg.healthy_reward } else { 0.0 },
            ctrl_cost: control_cost(self.cfg.ctrl_cost_weight, s.action),
            contact_cost: self.cfg.contact_cost_weight * self.clipped_contact_forces(s.world).iter().map(|f| f * f).sum::<f64>(),
            healthy,
            terminated: !healthy && self.cfg.terminate_when_unhealthy,
            ..Reward::default()
        }
    }
    fn info(&self, s: &StepContext, r: &Reward) -> Info {
        let q = s.world.qpos();
        Info::from([
            ("x_position", q[0]),
            ("y_position", q[1]),
            ("distance_from_origin", q[0].hypot(q[1])),
            ("x_velocity", s.velocity[0]),
            ("y_velocity", s.velocity[1]),
            ("reward_forward", r.forward),
            ("reward_ctrl", -r.ctrl_cost),
            ("reward_contact", -r.contact_cost),
            ("reward_survive", r.survive),
        ])
    }
    fn reset_noise(&self) -> ResetNoise {
        ResetNoise::UniformGaussian(self.cfg.reset_noise_scale)
    }
    fn reset_info(&self, world: &World) -> Info {
        let q = world.qpos();
        Info::from([("x_position", q[0]), ("y_position", q[1]), ("distance_from_origin", q[0].hypot(q[1]))])
    }
}
