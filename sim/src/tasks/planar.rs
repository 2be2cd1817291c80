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

/// `forward_weight·ẋ + healthy_reward·[healthy] − ctrl_weight·Σa²`.
pub(crate) fn reward(
    s: &StepContext,
    forward_weight: f64,
    ctrl_weight: f64,
    healthy_reward: f64,
    healthy: bool,
    terminate_when_unhealthy: bool,
) -> Reward {
    Reward {
        forward: forward_weight * s.velocity[0],
        survive: if healthy { healthy_reward } else { 0.0 },
        ctrl_cost: control_cost(ctrl_weight, s.action),
        healthy,
        terminated: !healthy && terminate_when_unhealthy,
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
