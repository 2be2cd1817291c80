//! What Hopper and Walker2d share: the planar walker's observation, reward terms and infos.

use super::{clip, control_cost, Reward, StepContext};
use crate::env::Info;
use crate::physics::World;

/// `qpos[1:]` (or all of `qpos`) followed by `clip(qvel, −10, 10)`.
pub(crate) fn observe(world: &World, exclude_x: bool) -> Vec<f64> {
    let skip = usize::from(exclude_x);
    let (q, v) = (world.qpos(), world.qvel());
    q[skip..].iter().copied().chain(clip(v, -10.0, 10.0)).collect()
}

/// The reward options the planar walkers share (Gymnasium's names).
pub(crate) struct Weights {
    pub forward_reward_weight: f64,
    pub ctrl_cost_weight: f64,
    pub healthy_reward: f64,
    pub terminate_when_unhealthy: bool,
}

/// `forward_reward_weight·ẋ + healthy_reward·[healthy] − ctrl_cost_weight·Σa²`.
pub(crate) fn reward(s: &StepContext, w: Weights, healthy: bool) -> Reward {
    Reward {
        forward: w.forward_reward_weight * s.velocity[0],
        survive: if healthy { w.healthy_reward } else { 0.0 },
        ctrl_cost: control_cost(w.ctrl_cost_weight, s.action),
        healthy,
        terminated: !healthy && w.terminate_when_unhealthy,
        ..Reward::default()
    }
}

/// Gymnasium's v5 info of the planar walkers.
pub(crate) fn info(s: &StepContext, r: &Reward) -> Info {
    let q = s.world.qpos();
    Info::from([
        ("x_position", q[0]),
        ("z_distance_from_origin", q[1] - 1.25),
        ("x_velocity", s.velocity[0]),
        ("reward_forward", r.forward),
        ("reward_ctrl", -r.ctrl_cost),
        ("reward_survive", r.survive),
    ])
}

/// The v5 reset info: `x_position`, `z_distance_from_origin` (the torso starts at 1.25 m).
pub(crate) fn reset_info(world: &World) -> Info {
    let q = world.qpos();
    Info::from([("x_position", q[0]), ("z_distance_from_origin", q[1] - 1.25)])
}
