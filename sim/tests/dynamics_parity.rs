//! One control step against MuJoCo, teacher-forced: from each recorded state and action of
//! `tests/golden/<task>.json`, one control step, then the new `qvel` against MuJoCo's:
//! `e = |v_pred − v_mj| / S` with `S` the root mean square of `|v_mj − v_prev|` over the task's
//! transitions (norms over dofs). Prints the median and 90th percentile per task; thresholds of
//! the simulator issue: median ≤ 0.25 and 90th percentile ≤ 1.0 (pendulum median ≤ 0.10), no NaN.
//! Also: 1000 control steps of random actions stay finite with no geom deep in the ground.
//! Regenerate the data: `python scripts/mujoco_reference.py`.

mod common;

use common::*;
use rand::{Rng, SeedableRng};
use sim::model::Model;
use sim::physics::{Physics, World};
use sim::TaskId;

fn norm(v: impl Iterator<Item = f64>) -> f64 {
    v.map(|x| x * x).sum::<f64>().sqrt()
}

/// (median, 90th percentile) of the normalised one-step velocity error.
/// Median and 90th percentile of the one-step error, and the medians over the transitions whose
/// step ended with a contact and over the others (printed: where the error lives).
fn one_step_errors(task: TaskId) -> (f64, f64, f64, f64) {
    let g = golden(task);
    let model = Model::builtin(task).unwrap();
    let mut world = World::new(model.clone(), Physics::Rapier).unwrap();
    let scale = (g.states.iter().map(|s| norm(s.next_qvel.iter().zip(&s.qvel).map(|(a, b)| a - b)).powi(2)).sum::<f64>() / g.states.len() as f64).sqrt();
    let (mut errors, mut with_contact, mut without) = (Vec::new(), Vec::new(), Vec::new());
    for s in &g.states {
        world.set_state(&s.qpos, &s.qvel).unwrap();
        world.set_ctrl(&s.action).unwrap();
        if let Err(e) = world.control_step() {
            panic!("{}: {e} from state seed {} t {}", task.name(), s.seed, s.t);
        }
        let e = norm(world.qvel().iter().zip(&s.next_qvel).map(|(a, b)| a - b)) / scale;
        errors.push(e);
        let contact = world.cfrc_ext().iter().flatten().any(|f| *f != 0.0);
        if contact { with_contact.push(e) } else { without.push(e) }
    }
    (quantile(&mut errors, 0.5), quantile(&mut errors, 0.9), quantile(&mut with_contact, 0.5), quantile(&mut without, 0.5))
}

/// The `p` quantile (NaN for no values).
fn quantile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * p).round() as usize]
}

fn dynamics(task: TaskId, max_median: f64, max_p90: f64) {
    let (median, p90, contact, free) = one_step_errors(task);
    println!("{}: one-step velocity error median {median:.3}, 90th percentile {p90:.3} (median {contact:.3} after steps with a contact, {free:.3} without)", task.name());
    assert!(median.is_finite() && p90.is_finite());
    assert!(median <= max_median, "{}: median {median} > {max_median}", task.name());
    assert!(p90 <= max_p90, "{}: 90th percentile {p90} > {max_p90}", task.name());
}

/// 1000 control steps of uniform random actions from the reference state, several seeds.
fn stability(task: TaskId, max_depth: f64) {
    let model = Model::builtin(task).unwrap();
    for seed in 0..3u64 {
        let mut world = World::new(model.clone(), Physics::Rapier).unwrap();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        let ranges: Vec<[f64; 2]> = model.companion.actuator.iter().map(|a| a.ctrlrange).collect();
        let mut lowest = f64::INFINITY;
        for step in 0..1000 {
            let a: Vec<f64> = ranges.iter().map(|r| rng.random_range(r[0]..r[1])).collect();
            world.set_ctrl(&a).unwrap();
            world.control_step().unwrap_or_else(|e| panic!("{} seed {seed} step {step}: {e}", task.name()));
            lowest = lowest.min(world.lowest_geom_point());
        }
        println!("{} seed {seed}: lowest geom point over 1000 random steps {lowest:.4} m", task.name());
        assert!(lowest > -max_depth, "{} seed {seed}: a geom went {lowest} m below the ground", task.name());
    }
}

macro_rules! task_tests {
    ($dyn_name:ident, $stab_name:ident, $task:expr, $med:expr, $p90:expr) => {
        task_tests!($dyn_name, $stab_name, $task, $med, $p90, 0.01);
    };
    ($dyn_name:ident, $stab_name:ident, $task:expr, $med:expr, $p90:expr, $depth:expr) => {
        #[test]
        fn $dyn_name() {
            dynamics($task, $med, $p90);
        }
        #[test]
        fn $stab_name() {
            stability($task, $depth);
        }
    };
}

task_tests!(hopper_one_step, hopper_stays_finite, TaskId::Hopper, 0.25, 1.0);
task_tests!(walker2d_one_step, walker2d_stays_finite, TaskId::Walker2d, 0.25, 1.0);
task_tests!(half_cheetah_one_step, half_cheetah_stays_finite, TaskId::HalfCheetah, 0.25, 1.0);
task_tests!(ant_one_step, ant_stays_finite, TaskId::Ant, 0.25, 1.0);
task_tests!(humanoid_one_step, humanoid_stays_finite, TaskId::Humanoid, 0.25, 1.0);
task_tests!(inverted_double_pendulum_one_step, inverted_double_pendulum_stays_finite, TaskId::InvertedDoublePendulum, 0.10, 1.0);

/// A body pushed along the floor stops: from the reference pose with 1 m/s along x and zero
/// controls, friction must bring the root's horizontal velocity under 0.05 m/s within 250 control
/// steps. (Built joint by joint, Rapier applied no floor friction to the planar trees at all: the
/// Hopper and Walker2d kept sliding at 0.99 and 0.76 m/s; `physics/joint_chains.rs`.)
#[test]
fn planar_bodies_feel_floor_friction() {
    for task in [TaskId::Hopper, TaskId::Walker2d, TaskId::HalfCheetah, TaskId::Ant] {
        let model = Model::builtin(task).unwrap();
        let mut world = World::new(model.clone(), Physics::Rapier).unwrap();
        let qpos: Vec<f64> = model.companion.joint.iter().flat_map(|j| j.qpos0.clone()).collect();
        let mut qvel = vec![0.0; world.nv()];
        qvel[0] = 1.0; // rootx, or the free joint's x velocity
        world.set_state(&qpos, &qvel).unwrap();
        world.set_ctrl(&vec![0.0; world.nu()]).unwrap();
        let start = world.qpos()[0];
        for _ in 0..250 {
            world.control_step().unwrap();
        }
        let (travelled, speed) = (world.qpos()[0] - start, world.qvel()[0]);
        println!("{}: slid {travelled:.3} m, horizontal velocity after 250 steps {speed:.4} m/s", task.name());
        assert!(speed.abs() < 0.05, "{}: still sliding at {speed} m/s", task.name());
    }
}
