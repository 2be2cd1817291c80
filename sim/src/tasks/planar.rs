//! What Hopper and Walker2d share: the planar walker's observation, reward terms and infos.

use super::{clip, control_cost, StepContext};
use crate::env::Info;
use crate::physics::World;

/// `qpos[1:]` (or all of `qpos`) followed by `clip(qvel, −10, 10)`.
pub(crate) fn observe(world: &World, exclude_x: bool) -> Vec<f64> {
    let skip = usize::from(exclude_x);
    let (q, v) = (world.qpos(), world.qvel());
    q[skip..].iter().copied().chain(clip(&v, -10.0, 10.0)).collect()
}

/// `forward_weight·ẋ + healthy_reward·[healthy] − ctrl_weight·Σa²` and Gymnasium's v5 infos.
pub(crate) fn reward(s: &StepContext, forward_weight: f64, ctrl_weight: f64, healthy_reward: f64, healthy: bool) -> (f64, Info) {
    let forward = forward_weight * s.velocity[0];
    let survive = if healthy { healthy_reward } else { 0.0 };
    let ctrl = control_cost(ctrl_weight, s.action);
    let q = s.world.qpos();
    let info = Info::from([
        ("x_position", q[0]),
        ("z_distance_from_origin", q[1] - 1.25),
        ("x_velocity", s.velocity[0]),
        ("reward_forward", forward),
        ("reward_ctrl", -ctrl),
        ("reward_survive", survive),
    ]);
    (forward + survive - ctrl, info)
}

/// The v5 reset info: `x_position`, `z_distance_from_origin` (the torso starts at 1.25 m).
pub(crate) fn reset_info(world: &World) -> Info {
    let q = world.qpos();
    Info::from([("x_position", q[0]), ("z_distance_from_origin", q[1] - 1.25)])
}
