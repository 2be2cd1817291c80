//! InvertedDoublePendulum-v5 (`docs/TASKS.md#inverteddoublependulum`): balance two poles on a cart;
//! ends when the tip drops.

use super::{clip, ResetNoise, Reward, StepContext, Task};
use crate::env::Info;
use crate::physics::World;
use crate::task_id::TaskId;

/// InvertedDoublePendulum-v5's options (Gymnasium's names and defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct InvertedDoublePendulumConfig {
    /// Reward per step while the tip is up (default: 10).
    pub healthy_reward: f64,
    /// Reset noise scale: uniform on qpos, Gaussian on qvel (default: 0.1).
    pub reset_noise_scale: f64,
}

impl Default for InvertedDoublePendulumConfig {
    fn default() -> Self {
        Self { healthy_reward: 10.0, reset_noise_scale: 0.1 }
    }
}

/// The InvertedDoublePendulum task.
pub struct InvertedDoublePendulum {
    /// Options.
    pub cfg: InvertedDoublePendulumConfig,
}

impl InvertedDoublePendulum {
    /// The task with `cfg`.
    pub fn new(cfg: InvertedDoublePendulumConfig) -> Self {
        Self { cfg }
    }
}

impl Task for InvertedDoublePendulum {
    fn id(&self) -> TaskId {
        TaskId::InvertedDoublePendulum
    }
    fn observation_dim(&self) -> usize {
        9
    }
    /// `[x, sin q1, sin q2, cos q1, cos q2, clip(qvel, ±10), clip(qfrc_constraint[0], ±10)]`.
    /// The slider's limit force is non-zero only while the cart presses on its ±1 stop. The native
    /// backend computes it from the state, as MuJoCo does; the Rapier backend measures it over the
    /// last physics substep, so there it reads 0 right after a reset or `set_state`.
    fn observe(&self, world: &World) -> Vec<f64> {
        let (q, v) = (world.qpos(), world.qvel());
        let mut obs = vec![q[0], q[1].sin(), q[2].sin(), q[1].cos(), q[2].cos()];
        obs.extend(clip(v, -10.0, 10.0));
        obs.push(world.qfrc_constraint()[0].clamp(-10.0, 10.0));
        obs
    }
    fn position(&self, _world: &World) -> [f64; 2] {
        [0.0, 0.0]
    }
    fn reward(&self, s: &StepContext) -> Reward {
        let tip = s.world.site_xpos()[0];
        let terminated = tip[2] <= 1.0;
        let v = s.world.qvel();
        Reward {
            survive: if terminated { 0.0 } else { self.cfg.healthy_reward },
            distance_penalty: 0.01 * tip[0] * tip[0] + (tip[2] - 2.0).powi(2),
            velocity_penalty: 1e-3 * v[1] * v[1] + 5e-3 * v[2] * v[2],
            healthy: !terminated,
            terminated,
            ..Reward::default()
        }
    }
    fn info(&self, _s: &StepContext, r: &Reward) -> Info {
        Info::from([("reward_survive", r.survive), ("distance_penalty", -r.distance_penalty), ("velocity_penalty", -r.velocity_penalty)])
    }
    fn reset_noise(&self) -> ResetNoise {
        ResetNoise::UniformGaussian(self.cfg.reset_noise_scale)
    }
    fn reset_info(&self, _world: &World) -> Info {
        Info::new()
    }
}
