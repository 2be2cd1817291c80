//! The six tasks with Gymnasium v5 semantics, and v4 as thin layers over them ([`v4`]). Each
//! file is declarative: its options, observation, named reward terms, health and reset noise;
//! [`TaskEnv`] runs any of them on a [`World`].

mod ant;
mod half_cheetah;
mod hopper;
mod humanoid;
mod inverted_double_pendulum;
mod planar;
pub mod v4;
mod walker2d;

pub use ant::{Ant, AntConfig};
pub use half_cheetah::{HalfCheetah, HalfCheetahConfig};
pub use hopper::{Hopper, HopperConfig};
pub use humanoid::{Humanoid, HumanoidConfig};
pub use inverted_double_pendulum::{InvertedDoublePendulum, InvertedDoublePendulumConfig};
pub use v4::{AntV4, HalfCheetahV4, HumanoidV4, InvertedDoublePendulumV4, PlanarV4};
pub use walker2d::{Walker2d, Walker2dConfig};

use crate::env::{check_action, Env, Info, Step};
use crate::error::{Error, Result};
use crate::model::Model;
use crate::physics::{Physics, World};
use crate::task_id::{GymVersion, TaskId, TaskSpec};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, StandardNormal};

/// What a step's reward and termination are computed from.
pub struct StepContext<'a> {
    /// The world after the step.
    pub world: &'a World,
    /// The action as given (unclipped: control costs use it).
    pub action: &'a [f64],
    /// `(position after − position before) / dt` of the task's reference point (x, y).
    pub velocity: [f64; 2],
}

/// A task's declarative part.
pub trait Task: Send {
    /// Which task.
    fn id(&self) -> TaskId;
    /// Which Gymnasium version's semantics.
    fn version(&self) -> GymVersion {
        GymVersion::V5
    }
    /// The model the task runs on (the embedded one of its task by default).
    fn model(&self) -> Result<Model> {
        Model::builtin(self.id())
    }
    /// Observation size.
    fn observation_dim(&self) -> usize;
    /// The observation at the world's state.
    fn observe(&self, world: &World) -> Vec<f64>;
    /// The point whose velocity enters the reward (x, y).
    fn position(&self, world: &World) -> [f64; 2];
    /// Reward, whether the state is terminal, and the named terms.
    fn reward(&self, step: &StepContext) -> (f64, bool, Info);
    /// Reset noise added to `qpos0` and zero velocity.
    fn reset_noise(&self) -> ResetNoise;
    /// The info of `reset`.
    fn reset_info(&self, world: &World) -> Info;
}

/// How `reset` perturbs the reference state.
#[derive(Clone, Copy, Debug)]
pub enum ResetNoise {
    /// `qpos += U(−s, s)`, `qvel += U(−s, s)`.
    Uniform(f64),
    /// `qpos += U(−s, s)`, `qvel += s·N(0, 1)`.
    UniformGaussian(f64),
}

/// `weight · Σ a²` on the unclipped action.
pub fn control_cost(weight: f64, action: &[f64]) -> f64 {
    weight * action.iter().map(|a| a * a).sum::<f64>()
}

/// Runs a [`Task`] on its model: the Gymnasium `MujocoEnv` of that task.
pub struct TaskEnv<T: Task> {
    task: T,
    world: World,
    qpos0: Vec<f64>,
    rng: rand_pcg::Pcg64,
    low: Vec<f64>,
    high: Vec<f64>,
    diverged_warned: bool,
}

impl<T: Task> TaskEnv<T> {
    /// The task on its embedded model and the default physics backend.
    pub fn new(task: T) -> Result<Self> {
        Self::on(task, Physics::default())
    }

    /// The task on its embedded model and `physics`.
    pub fn on(task: T, physics: Physics) -> Result<Self> {
        let model = task.model()?;
        Self::with_model(task, model, physics)
    }

    /// The task on another model file (same layout expected) and `physics`.
    pub fn with_model(task: T, model: Model, physics: Physics) -> Result<Self> {
        let world = World::new(model, physics)?;
        let c = &world.model().companion;
        let low = c.actuator.iter().map(|a| a.ctrlrange[0]).collect();
        let high = c.actuator.iter().map(|a| a.ctrlrange[1]).collect();
        let qpos0 = c.joint.iter().flat_map(|j| j.qpos0.clone()).collect();
        Ok(Self { task, world, qpos0, rng: rand_pcg::Pcg64::seed_from_u64(0), low, high, diverged_warned: false })
    }

    /// The simulated world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The world, mutable (to set states for tests and the `sim` command).
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// The task.
    pub fn task(&self) -> &T {
        &self.task
    }

    /// Observation, reward, termination and info of a transition between two worlds' states.
    pub fn evaluate(&self, before: [f64; 2], action: &[f64]) -> (Vec<f64>, f64, bool, Info) {
        let after = self.task.position(&self.world);
        let dt = self.dt();
        let velocity = [(after[0] - before[0]) / dt, (after[1] - before[1]) / dt];
        let (reward, terminal, info) = self.task.reward(&StepContext { world: &self.world, action, velocity });
        (self.task.observe(&self.world), reward, terminal, info)
    }
}

impl<T: Task> Env for TaskEnv<T> {
    fn observation_dim(&self) -> usize {
        self.task.observation_dim()
    }
    fn action_dim(&self) -> usize {
        self.low.len()
    }
    fn action_low(&self) -> Vec<f64> {
        self.low.clone()
    }
    fn action_high(&self) -> Vec<f64> {
        self.high.clone()
    }
    fn dt(&self) -> f64 {
        let m = &self.world.model().companion.model;
        m.timestep * m.frame_skip as f64
    }

    fn reset(&mut self, seed: Option<u64>) -> Result<(Vec<f64>, Info)> {
        if let Some(s) = seed {
            self.rng = rand_pcg::Pcg64::seed_from_u64(s);
        }
        let (nq, nv) = (self.world.nq(), self.world.nv());
        // As Gymnasium: nq values for qpos first, then nv for qvel, from one generator;
        // quaternions are perturbed without renormalising.
        let (qpos, qvel): (Vec<f64>, Vec<f64>) = match self.task.reset_noise() {
            ResetNoise::Uniform(s) => {
                let q = (0..nq).map(|i| self.qpos0[i] + self.rng.random_range(-s..=s)).collect();
                (q, (0..nv).map(|_| self.rng.random_range(-s..=s)).collect())
            }
            ResetNoise::UniformGaussian(s) => {
                let q = (0..nq).map(|i| self.qpos0[i] + self.rng.random_range(-s..=s)).collect();
                (q, (0..nv).map(|_| s * <StandardNormal as Distribution<f64>>::sample(&StandardNormal, &mut self.rng)).collect::<Vec<f64>>())
            }
        };
        self.world.set_ctrl(&vec![0.0; self.low.len()])?;
        self.world.set_state(&qpos, &qvel)?;
        Ok((self.task.observe(&self.world), self.task.reset_info(&self.world)))
    }

    fn step(&mut self, action: &[f64]) -> Result<Step> {
        check_action(self.task.id().name(), action, self.low.len())?;
        let before = self.task.position(&self.world);
        self.world.set_ctrl(action)?;
        match self.world.control_step() {
            Ok(()) => {
                let (obs, reward, terminated, info) = self.evaluate(before, action);
                Ok(Step { obs, reward, terminated, truncated: false, info })
            }
            Err(Error::Diverged(why)) => {
                if !self.diverged_warned {
                    eprintln!("warning: {why}; the episode is terminated (info[\"diverged\"] = 1)");
                    self.diverged_warned = true;
                }
                let mut info = Info::new();
                info.insert("diverged", 1.0);
                Ok(Step { obs: vec![0.0; self.observation_dim()], reward: 0.0, terminated: true, truncated: false, info })
            }
            Err(e) => Err(e),
        }
    }
}

/// An environment whose world can be read and set: what the `sim` command drives.
pub trait WorldEnv: Env {
    /// The simulated world.
    fn world(&self) -> &World;
    /// The simulated world, mutable.
    fn world_mut(&mut self) -> &mut World;
    /// The observation at the world's current state (contact-force entries are those of the last
    /// physics step: zero right after a state is set).
    fn observe(&self) -> Vec<f64>;
}

impl<T: Task> WorldEnv for TaskEnv<T> {
    fn world(&self) -> &World {
        &self.world
    }
    fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }
    fn observe(&self) -> Vec<f64> {
        self.task.observe(&self.world)
    }
}

/// The task with default options on `physics`, unwrapped (no time limit).
pub fn make_task(spec: TaskSpec, physics: Physics) -> Result<Box<dyn WorldEnv>> {
    if spec.version == GymVersion::V4 {
        return make_task_v4(spec.task, physics);
    }
    Ok(match spec.task {
        TaskId::Hopper => Box::new(TaskEnv::on(Hopper::new(HopperConfig::default()), physics)?),
        TaskId::Walker2d => Box::new(TaskEnv::on(Walker2d::new(Walker2dConfig::default()), physics)?),
        TaskId::HalfCheetah => Box::new(TaskEnv::on(HalfCheetah::new(HalfCheetahConfig::default()), physics)?),
        TaskId::Ant => Box::new(TaskEnv::on(Ant::new(AntConfig::default()), physics)?),
        TaskId::Humanoid => Box::new(TaskEnv::on(Humanoid::new(HumanoidConfig::default()), physics)?),
        TaskId::InvertedDoublePendulum => Box::new(TaskEnv::on(InvertedDoublePendulum::new(InvertedDoublePendulumConfig::default()), physics)?),
    })
}

/// The v4 task with default options (Gymnasium's v4 defaults are v5's, and `use_contact_forces`
/// off), unwrapped.
fn make_task_v4(id: TaskId, physics: Physics) -> Result<Box<dyn WorldEnv>> {
    Ok(match id {
        TaskId::Hopper => Box::new(TaskEnv::on(PlanarV4(Hopper::new(HopperConfig::default())), physics)?),
        TaskId::Walker2d => Box::new(TaskEnv::on(PlanarV4(Walker2d::new(Walker2dConfig::default())), physics)?),
        TaskId::HalfCheetah => Box::new(TaskEnv::on(HalfCheetahV4(HalfCheetah::new(HalfCheetahConfig::default())), physics)?),
        TaskId::Ant => Box::new(TaskEnv::on(AntV4 { base: Ant::new(AntConfig::default()), use_contact_forces: false }, physics)?),
        TaskId::Humanoid => Box::new(TaskEnv::on(HumanoidV4(Humanoid::new(HumanoidConfig::default())), physics)?),
        TaskId::InvertedDoublePendulum => Box::new(TaskEnv::on(InvertedDoublePendulumV4(InvertedDoublePendulum::new(InvertedDoublePendulumConfig::default())), physics)?),
    })
}

/// `clip(v, lo, hi)` of every entry.
pub(crate) fn clip(v: &[f64], lo: f64, hi: f64) -> impl Iterator<Item = f64> + '_ {
    v.iter().map(move |x| x.clamp(lo, hi))
}
