//! Gymnasium v4 semantics (`docs/TASKS.md#v4-and-v5`) as thin layers over the v5 tasks: the
//! physics, actions, health and reset noise are v5's; what changes is listed per task and composed
//! from v5's terms.
//!
//! 1. The healthy bonus is paid on every step while `terminate_when_unhealthy` (the final,
//!    unhealthy step too), and otherwise only while healthy; IDP always pays it.
//! 2. Walker2d-v4 has its own model (right foot friction 0.9, not 1.9).
//! 3. Ant-v4 observes 27 entries and has no contact cost unless `use_contact_forces`, which adds
//!    the clipped `cfrc_ext` of all 14 bodies (the world's too) and the cost.
//! 4. Humanoid-v4 observes the world body and the free-joint dofs too (376) and has no contact cost.
//! 5. IDP-v4 observes all three entries of `qfrc_constraint` (11).
//! 6. v4's info keys, and an empty reset info.

use super::{Ant, HalfCheetah, Hopper, Humanoid, InvertedDoublePendulum, ResetNoise, Reward, StepContext, Task, Walker2d};
use crate::env::Info;
use crate::error::Result;
use crate::model::Model;
use crate::physics::World;
use crate::task_id::{GymVersion, TaskId};

/// v4's bonus rule (item 1) applied to v5's reward: with `terminate_when_unhealthy` v4 pays the
/// bonus on every step (the final, unhealthy one too), otherwise exactly as v5 does.
fn v4_bonus(v5: Reward, terminate_when_unhealthy: bool, healthy_reward: f64) -> Reward {
    if terminate_when_unhealthy {
        Reward { survive: healthy_reward, ..v5 }
    } else {
        v5
    }
}

/// The methods every v4 layer shares: the version, v5's reference point and reset noise, and
/// v4's empty reset info. `$inner` is the field holding the v5 task.
macro_rules! v4_common {
    ($inner:tt) => {
        fn version(&self) -> GymVersion {
            GymVersion::V4
        }
        fn position(&self, world: &World) -> [f64; 2] {
            self.$inner.position(world)
        }
        fn reset_noise(&self) -> ResetNoise {
            self.$inner.reset_noise()
        }
        fn reset_info(&self, _world: &World) -> Info {
            Info::new()
        }
    };
}

/// Hopper-v4 (`PlanarV4(Hopper)`) and Walker2d-v4 (`PlanarV4(Walker2d)`, on its own model).
pub struct PlanarV4<T>(pub T);

/// HalfCheetah-v4.
pub struct HalfCheetahV4(pub HalfCheetah);

/// Ant-v4.
pub struct AntV4 {
    /// The v5 task whose options apply (`include_cfrc_ext_in_observation` is v5's and unused).
    pub base: Ant,
    /// Observe the clipped contact forces of all 14 bodies and pay the contact cost (default: false).
    pub use_contact_forces: bool,
}

/// Humanoid-v4.
pub struct HumanoidV4(pub Humanoid);

/// InvertedDoublePendulum-v4.
pub struct InvertedDoublePendulumV4(pub InvertedDoublePendulum);

/// What v4's bonus rule reads from the planar walkers: `terminate_when_unhealthy` and
/// `healthy_reward`.
pub trait PlanarWalker: Task {
    /// `(terminate_when_unhealthy, healthy_reward)`.
    fn bonus_options(&self) -> (bool, f64);
}

impl PlanarWalker for Hopper {
    fn bonus_options(&self) -> (bool, f64) {
        (self.cfg.terminate_when_unhealthy, self.cfg.healthy_reward)
    }
}

impl PlanarWalker for Walker2d {
    fn bonus_options(&self) -> (bool, f64) {
        (self.cfg.terminate_when_unhealthy, self.cfg.healthy_reward)
    }
}

impl<T: PlanarWalker> Task for PlanarV4<T> {
    v4_common!(0);
    fn id(&self) -> TaskId {
        self.0.id()
    }
    /// Walker2d-v4's own model; Hopper-v4's is v5's.
    fn model(&self) -> Result<Model> {
        Model::builtin_version(self.0.id(), GymVersion::V4)
    }
    fn observation_dim(&self) -> usize {
        self.0.observation_dim()
    }
    fn observe(&self, world: &World) -> Vec<f64> {
        self.0.observe(world)
    }
    fn reward(&self, s: &StepContext) -> Reward {
        let (terminate_when_unhealthy, healthy_reward) = self.0.bonus_options();
        v4_bonus(self.0.reward(s), terminate_when_unhealthy, healthy_reward)
    }
    fn info(&self, s: &StepContext, _r: &Reward) -> Info {
        Info::from([("x_position", s.world.qpos()[0]), ("x_velocity", s.velocity[0])])
    }
}

impl Task for HalfCheetahV4 {
    v4_common!(0);
    fn id(&self) -> TaskId {
        TaskId::HalfCheetah
    }
    fn observation_dim(&self) -> usize {
        self.0.observation_dim()
    }
    fn observe(&self, world: &World) -> Vec<f64> {
        self.0.observe(world)
    }
    /// v5's reward.
    fn reward(&self, s: &StepContext) -> Reward {
        self.0.reward(s)
    }
    /// `reward_forward` was called `reward_run`.
    fn info(&self, s: &StepContext, r: &Reward) -> Info {
        Info::from([
            ("x_position", s.world.qpos()[0]),
            ("x_velocity", s.velocity[0]),
            ("reward_run", r.forward),
            ("reward_ctrl", -r.ctrl_cost),
        ])
    }
}

impl Task for AntV4 {
    v4_common!(base);
    fn id(&self) -> TaskId {
        TaskId::Ant
    }
    fn observation_dim(&self) -> usize {
        let positions = if self.base.cfg.exclude_current_positions_from_observation { 0 } else { 2 };
        27 + positions + if self.use_contact_forces { 84 } else { 0 }
    }
    fn observe(&self, world: &World) -> Vec<f64> {
        let skip = if self.base.cfg.exclude_current_positions_from_observation { 2 } else { 0 };
        let (q, v) = (world.qpos(), world.qvel());
        let mut obs: Vec<f64> = q[skip..].iter().chain(v).copied().collect();
        if self.use_contact_forces {
            obs.extend(self.base.clipped_contact_forces(world)); // all 14 bodies, the world's (0) too
        }
        obs
    }
    /// v5's terms with v4's bonus; the contact cost only with `use_contact_forces`.
    fn reward(&self, s: &StepContext) -> Reward {
        let c = &self.base.cfg;
        let r = v4_bonus(self.base.reward(s), c.terminate_when_unhealthy, c.healthy_reward);
        Reward { contact_cost: if self.use_contact_forces { r.contact_cost } else { 0.0 }, ..r }
    }
    /// Positions from the torso's frame, not `qpos`.
    fn info(&self, s: &StepContext, r: &Reward) -> Info {
        let torso = s.world.xpos()[1];
        Info::from([
            ("reward_forward", r.forward),
            // As Ant-v4 does: with contact forces on, `reward_ctrl` reports the contact cost.
            ("reward_ctrl", if self.use_contact_forces { -r.contact_cost } else { -r.ctrl_cost }),
            ("reward_survive", r.survive),
            ("x_position", torso[0]),
            ("y_position", torso[1]),
            ("distance_from_origin", torso[0].hypot(torso[1])),
            ("x_velocity", s.velocity[0]),
            ("y_velocity", s.velocity[1]),
            ("forward_reward", r.forward),
        ])
    }
}

impl Task for HumanoidV4 {
    v4_common!(0);
    fn id(&self) -> TaskId {
        TaskId::Humanoid
    }
    fn observation_dim(&self) -> usize {
        if self.0.cfg.exclude_current_positions_from_observation {
            376
        } else {
            378
        }
    }
    /// v5's blocks with the world body (`cinert`, `cvel`, `cfrc_ext`) and the free-joint dofs
    /// (`qfrc_actuator`) kept.
    fn observe(&self, world: &World) -> Vec<f64> {
        let skip = if self.0.cfg.exclude_current_positions_from_observation { 2 } else { 0 };
        let (q, v) = (world.qpos(), world.qvel());
        let mut obs: Vec<f64> = q[skip..].iter().chain(v).copied().collect();
        obs.extend(world.cinert().iter().flatten());
        obs.extend(world.cvel().iter().flatten());
        obs.extend_from_slice(world.qfrc_actuator());
        obs.extend(world.cfrc_ext().iter().flatten());
        obs
    }
    /// v5's terms with v4's bonus and no contact cost.
    fn reward(&self, s: &StepContext) -> Reward {
        let c = &self.0.cfg;
        Reward { contact_cost: 0.0, ..v4_bonus(self.0.reward(s), c.terminate_when_unhealthy, c.healthy_reward) }
    }
    /// v4's keys; positions from the centre of mass.
    fn info(&self, s: &StepContext, r: &Reward) -> Info {
        let com = self.0.position(s.world);
        Info::from([
            ("reward_linvel", r.forward),
            ("reward_quadctrl", -r.ctrl_cost),
            ("reward_alive", r.survive),
            ("x_position", com[0]),
            ("y_position", com[1]),
            ("distance_from_origin", com[0].hypot(com[1])),
            ("x_velocity", s.velocity[0]),
            ("y_velocity", s.velocity[1]),
            ("forward_reward", r.forward),
        ])
    }
}

impl Task for InvertedDoublePendulumV4 {
    v4_common!(0);
    fn id(&self) -> TaskId {
        TaskId::InvertedDoublePendulum
    }
    fn observation_dim(&self) -> usize {
        11
    }
    /// v5's observation with the hinges' `qfrc_constraint` entries too (0: the hinges have no
    /// limits and the model no contacts).
    fn observe(&self, world: &World) -> Vec<f64> {
        let mut obs = self.0.observe(world);
        obs.extend(world.qfrc_constraint()[1..3].iter().map(|f| f.clamp(-10.0, 10.0)));
        obs
    }
    /// The bonus is paid on the terminal step too.
    fn reward(&self, s: &StepContext) -> Reward {
        Reward { survive: self.0.cfg.healthy_reward, ..self.0.reward(s) }
    }
    /// v4's info is empty.
    fn info(&self, _s: &StepContext, _r: &Reward) -> Info {
        Info::new()
    }
}
