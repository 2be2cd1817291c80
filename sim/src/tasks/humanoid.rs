//! Humanoid-v5 (`docs/TASKS.md#humanoid`): walk forward; the reward uses the whole-body centre of
//! mass.

use super::{control_cost, ResetNoise, Reward, StepContext, Task};
use crate::env::Info;
use crate::physics::World;
use crate::task_id::TaskId;

/// Humanoid-v5's options (Gymnasium's names and defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct HumanoidConfig {
    /// Weight of the centre-of-mass forward velocity (default: 1.25).
    pub forward_reward_weight: f64,
    /// Weight of Σa² (default: 0.1).
    pub ctrl_cost_weight: f64,
    /// Weight of Σ cfrc_ext² (default: 5e-7).
    pub contact_cost_weight: f64,
    /// The contact cost is clipped to this range (default: (−∞, 10)).
    pub contact_cost_range: (f64, f64),
    /// Reward per healthy step (default: 5.0).
    pub healthy_reward: f64,
    /// End the episode when unhealthy (default: true).
    pub terminate_when_unhealthy: bool,
    /// Open range of the torso height (default: (1.0, 2.0)).
    pub healthy_z_range: (f64, f64),
    /// Reset noise scale (default: 1e-2).
    pub reset_noise_scale: f64,
    /// Leave `x, y` out of the observation (default: true).
    pub exclude_current_positions_from_observation: bool,
}

impl Default for HumanoidConfig {
    fn default() -> Self {
        Self {
            forward_reward_weight: 1.25,
            ctrl_cost_weight: 0.1,
            contact_cost_weight: 5e-7,
            contact_cost_range: (f64::NEG_INFINITY, 10.0),
            healthy_reward: 5.0,
            terminate_when_unhealthy: true,
            healthy_z_range: (1.0, 2.0),
            reset_noise_scale: 1e-2,
            exclude_current_positions_from_observation: true,
        }
    }
}

/// The Humanoid task.
pub struct Humanoid {
    /// Options.
    pub cfg: HumanoidConfig,
}

impl Humanoid {
    /// The task with `cfg`.
    pub fn new(cfg: HumanoidConfig) -> Self {
        Self { cfg }
    }

    /// Lengths and velocities of the fixed tendons `left_hipknee` and `right_hipknee`
    /// (`−hip_y + knee`; passive, reported in `info` only), at the state of the last forward pass
    /// as MuJoCo's `ten_length` and `ten_velocity` are.
    pub fn tendons(&self, world: &World) -> ([f64; 2], [f64; 2]) {
        let joints = &world.model().companion.joint;
        let find = |name: &str| joints.iter().find(|j| j.name == name).expect("humanoid joint");
        let (q, v) = world.forward_state();
        let mut length = [0.0; 2];
        let mut velocity = [0.0; 2];
        for (k, side) in ["left", "right"].into_iter().enumerate() {
            let (hip, knee) = (find(&format!("{side}_hip_y")), find(&format!("{side}_knee")));
            length[k] = -q[hip.qpos_address] + q[knee.qpos_address];
            velocity[k] = -v[hip.dof_address] + v[knee.dof_address];
        }
        (length, velocity)
    }

    /// Gymnasium's `is_healthy` (strict).
    pub fn is_healthy(&self, world: &World) -> bool {
        let z = world.qpos()[2];
        self.cfg.healthy_z_range.0 < z && z < self.cfg.healthy_z_range.1
    }
}

impl Task for Humanoid {
    fn id(&self) -> TaskId {
        TaskId::Humanoid
    }
    fn observation_dim(&self) -> usize {
        if self.cfg.exclude_current_positions_from_observation {
            348
        } else {
            350
        }
    }
    fn observe(&self, world: &World) -> Vec<f64> {
        let skip = if self.cfg.exclude_current_positions_from_observation { 2 } else { 0 };
        let (q, v) = (world.qpos(), world.qvel());
        let mut obs: Vec<f64> = q[skip..].iter().chain(v).copied().collect();
        obs.extend(world.cinert()[1..].iter().flatten());
        obs.extend(world.cvel()[1..].iter().flatten());
        obs.extend_from_slice(&world.qfrc_actuator()[6..]);
        obs.extend(world.cfrc_ext()[1..].iter().flatten());
        obs
    }
    fn position(&self, world: &World) -> [f64; 2] {
        let masses: Vec<f64> = world.model().companion.body.iter().map(|b| b.mass).collect();
        let total: f64 = masses.iter().sum();
        let xi = world.xipos();
        let (x, y) = masses.iter().zip(&xi[1..]).fold((0.0, 0.0), |(x, y), (m, p)| (x + m * p[0], y + m * p[1]));
        [x / total, y / total]
    }
    fn reward(&self, s: &StepContext) -> Reward {
        let healthy = self.is_healthy(s.world);
        let raw = self.cfg.contact_cost_weight * s.world.cfrc_ext().iter().flatten().map(|f| f * f).sum::<f64>();
        Reward {
            forward: self.cfg.forward_reward_weight * s.velocity[0],
            survive: if healthy { self.cfg.healthy_reward } else { 0.0 },
            ctrl_cost: control_cost(self.cfg.ctrl_cost_weight, s.action),
            contact_cost: raw.clamp(self.cfg.contact_cost_range.0, self.cfg.contact_cost_range.1),
            healthy,
            terminated: !healthy && self.cfg.terminate_when_unhealthy,
            ..Reward::default()
        }
    }
    fn info(&self, s: &StepContext, r: &Reward) -> Info {
        let q = s.world.qpos();
        let (tendon_length, tendon_velocity) = self.tendons(s.world);
        // Gymnasium's `tendon_length` and `tendon_velocity` arrays, one key per tendon.
        Info::from([
            ("x_position", q[0]),
            ("y_position", q[1]),
            ("tendon_length_0", tendon_length[0]),
            ("tendon_length_1", tendon_length[1]),
            ("tendon_velocity_0", tendon_velocity[0]),
            ("tendon_velocity_1", tendon_velocity[1]),
            ("distance_from_origin", q[0].hypot(q[1])),
            ("x_velocity", s.velocity[0]),
            ("y_velocity", s.velocity[1]),
            ("reward_survive", r.survive),
            ("reward_forward", r.forward),
            ("reward_ctrl", -r.ctrl_cost),
            ("reward_contact", -r.contact_cost),
        ])
    }
    fn reset_noise(&self) -> ResetNoise {
        ResetNoise::Uniform(self.cfg.reset_noise_scale)
    }
    fn reset_info(&self, world: &World) -> Info {
        let q = world.qpos();
        Info::from([("x_position", q[0]), ("y_position", q[1]), ("distance_from_origin", q[0].hypot(q[1]))])
    }
}
