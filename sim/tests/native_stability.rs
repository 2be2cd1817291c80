//! Native backend, check 5 of the physics issue: 100 000 control steps of uniform random actions
//! per task stay finite (no reset, termination ignored); then, from Gymnasium's seed-0 reset state,
//! 10 000 steps each of saturated actions (all +1, all −1, and alternating every step), and no geom
//! sinks deeper into the floor than in MuJoCo on the same actions (`tests/golden/<task>.json`,
//! `saturated`, measured the same way: the lowest point of any floor-colliding geom after each
//! control step), within `DEPTH_SLACK`. Regenerate the data: `python scripts/mujoco_reference.py`.

mod common;

use common::*;
use rand::{Rng, SeedableRng};
use sim::model::Model;
use sim::physics::{Physics, World};
use sim::TaskId;

/// After a few hundred steps the trajectories part (the tasks are chaotic), so the deepest point
/// is compared as a statistic of the run: ours may not be more than this much deeper (m;
/// measured: at most 1.0 mm, HalfCheetah alternating).
const DEPTH_SLACK: f64 = 0.002;

fn random_steps(task: TaskId, steps: usize) {
    let model = Model::builtin(task).unwrap();
    let ranges: Vec<[f64; 2]> = model.companion.actuator.iter().map(|a| a.ctrlrange).collect();
    let mut world = World::new(model, Physics::Native).unwrap();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    let mut lowest = f64::INFINITY;
    for step in 0..steps {
        let a: Vec<f64> = ranges.iter().map(|r| rng.random_range(r[0]..r[1])).collect();
        world.set_ctrl(&a).unwrap();
        world.control_step().unwrap_or_else(|e| panic!("{} step {step}: {e}", task.name()));
        if step % 100 == 0 {
            lowest = lowest.min(world.lowest_geom_point());
        }
    }
    assert!(world.qpos().iter().chain(world.qvel()).all(|x| x.is_finite()));
    println!("{}: {steps} random steps finite; lowest geom point (every 100th step) {lowest:.4} m", task.name());
}

fn saturated(task: TaskId) {
    let g = golden(task);
    let model = Model::builtin(task).unwrap();
    let (lo, hi): (Vec<f64>, Vec<f64>) = model.companion.actuator.iter().map(|a| (a.ctrlrange[0], a.ctrlrange[1])).unzip();
    let reset = &g.episodes[0];
    for (name, reference) in [("plus", g.saturated.plus), ("minus", g.saturated.minus), ("alternating", g.saturated.alternating)] {
        let mut world = World::new(model.clone(), Physics::Native).unwrap();
        world.set_state(&reset.reset_qpos, &reset.reset_qvel).unwrap();
        let mut lowest = f64::INFINITY;
        for step in 0..10_000 {
            let a = if name == "plus" || (name == "alternating" && step % 2 == 0) { &hi } else { &lo };
            world.set_ctrl(a).unwrap();
            world.control_step().unwrap_or_else(|e| panic!("{} {name} step {step}: {e}", task.name()));
            lowest = lowest.min(world.lowest_geom_point());
        }
        match reference {
            Some(theirs) => {
                println!("{} {name}: lowest geom point {lowest:.4} m (MuJoCo {theirs:.4} m)", task.name());
                assert!(lowest >= theirs - DEPTH_SLACK, "{} {name}: a geom reached {lowest} m, MuJoCo's lowest was {theirs} m", task.name());
            }
            None => println!("{} {name}: finite (no floor)", task.name()),
        }
    }
}

macro_rules! stability_tests {
    ($task:expr, $random:ident, $saturated:ident) => {
        #[test]
        fn $random() {
            random_steps($task, 100_000);
        }
        #[test]
        fn $saturated() {
            saturated($task);
        }
    };
}

stability_tests!(TaskId::Hopper, hopper_random, hopper_saturated);
stability_tests!(TaskId::Walker2d, walker2d_random, walker2d_saturated);
stability_tests!(TaskId::HalfCheetah, half_cheetah_random, half_cheetah_saturated);
stability_tests!(TaskId::Ant, ant_random, ant_saturated);
stability_tests!(TaskId::Humanoid, humanoid_random, humanoid_saturated);
stability_tests!(TaskId::InvertedDoublePendulum, pendulum_random, pendulum_saturated);
