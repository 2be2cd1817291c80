//! The six v5 tasks on a chosen backend, with or without termination (Gymnasium's
//! `terminate_when_unhealthy`; HalfCheetah and the pendulum have no such option).

use sim::physics::Physics;
use sim::tasks::*;
use sim::TaskId;

/// The v5 task, unwrapped (no time limit), terminating when unhealthy or not.
pub fn task_env(task: TaskId, physics: Physics, terminate: bool) -> Box<dyn WorldEnv> {
    let t = terminate;
    match task {
        TaskId::Hopper => {
            Box::new(TaskEnv::on(Hopper::new(HopperConfig { terminate_when_unhealthy: t, ..Default::default() }), physics).unwrap())
        }
        TaskId::Walker2d => {
            Box::new(TaskEnv::on(Walker2d::new(Walker2dConfig { terminate_when_unhealthy: t, ..Default::default() }), physics).unwrap())
        }
        TaskId::HalfCheetah => Box::new(TaskEnv::on(HalfCheetah::new(HalfCheetahConfig::default()), physics).unwrap()),
        TaskId::Ant => Box::new(TaskEnv::on(Ant::new(AntConfig { terminate_when_unhealthy: t, ..Default::default() }), physics).unwrap()),
        TaskId::Humanoid => {
            Box::new(TaskEnv::on(Humanoid::new(HumanoidConfig { terminate_when_unhealthy: t, ..Default::default() }), physics).unwrap())
        }
        TaskId::InvertedDoublePendulum => {
            Box::new(TaskEnv::on(InvertedDoublePendulum::new(InvertedDoublePendulumConfig::default()), physics).unwrap())
        }
    }
}
