//! One control step against MuJoCo, teacher-forced, on both backends: from each recorded state,
//! warm start and action of `tests/golden/<task>.json`, one control step, then the new `qvel`
//! against MuJoCo's: `e = |v_pred − v_mj| / S` with `S` the root mean square of `|v_mj − v_prev|`
//! over the task's transitions (norms over dofs). Prints the median and 90th percentile per task
//! and backend, side by side. Thresholds: the native backend median
//! ≤ 1e-13 and 90th percentile ≤ 1e-12 on every task (measured ≤ 1.5e-15 and ≤ 5.6e-15:
//! round-off; Humanoid, on MuJoCo's PGS from MuJoCo's `qacc_warmstart`, 1.6e-15 and 3.2e-15), and
//! the next `qpos` within 1e-12 of its scale; the Rapier backend median
//! ≤ 0.25 and 90th percentile ≤ 1.0 (pendulum median ≤ 0.10). Also, on the Rapier backend: 1000
//! control steps of random actions stay finite with no geom deep in the ground (the native
//! backend's stability is `tests/native_stability.rs`).
//! Regenerate the data: `python scripts/mujoco_reference.py`.

// Shared by the test files, each reading its share (`tests/golden_fields.rs` checks the whole).
#[allow(dead_code)]
mod common;

use common::*;
use rand::{Rng, SeedableRng};
use sim::model::Model;
use sim::physics::{Physics, World};
use sim::TaskId;

/// The native backend's one-step thresholds on every task: median and 90th percentile of `e`
/// (measured ≤ 1.5e-15 and ≤ 5.6e-15; Humanoid 1.5e-15 and 3.1e-15), and the next `qpos`,
/// `max |q − q_mj| / (1 + max |q_mj|)` over a state's entries, at every state (measured ≤ 4.6e-14,
/// HalfCheetah; ≤ 5.2e-16 on the others). Humanoid's model asks for PGS: the backend runs
/// MuJoCo's, from MuJoCo's warm start, and meets the same round-off bounds.
const NATIVE_MEDIAN: f64 = 1e-13;
const NATIVE_P90: f64 = 1e-12;
const NATIVE_QPOS_TOL: f64 = 1e-12;

/// Median and 90th percentile of the one-step error, the medians over the transitions whose
/// step ended with a contact and over the others (printed: where the error lives), and the worst
/// error of the next `qpos` (`max |q − q_mj| / (1 + max |q_mj|)` over a state's entries).
fn one_step_errors(task: TaskId, physics: Physics) -> (f64, f64, f64, f64, f64) {
    let g = golden(task);
    let model = Model::builtin(task).unwrap();
    let mut world = World::new(model, physics).unwrap();
    let scale = (g.states.iter().map(|s| norm(s.next_qvel.iter().zip(&s.qvel).map(|(a, b)| a - b)).powi(2)).sum::<f64>()
        / g.states.len() as f64)
        .sqrt();
    let (mut errors, mut with_contact, mut without, mut worst_qpos) = (Vec::new(), Vec::new(), Vec::new(), 0.0f64);
    for s in &g.states {
        world.set_ctrl(&s.action).unwrap();
        // Teacher-forced with MuJoCo's warm start too (part of its state for PGS); Rapier has none.
        let warm = (physics == Physics::Native).then_some(s.qacc_warmstart.as_slice());
        world.set_state_with_warmstart(&s.qpos, &s.qvel, warm).unwrap();
        if let Err(e) = world.control_step() {
            panic!("{} ({physics}): {e} from state seed {} t {}", task.name(), s.seed, s.t);
        }
        let e = norm(world.qvel().iter().zip(&s.next_qvel).map(|(a, b)| a - b)) / scale;
        errors.push(e);
        let qpos_scale = 1.0 + s.next_qpos.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        worst_qpos = worst_qpos.max(max_abs_diff(world.qpos(), &s.next_qpos) / qpos_scale);
        let contact = world.cfrc_ext().iter().flatten().any(|f| *f != 0.0);
        if contact {
            with_contact.push(e)
        } else {
            without.push(e)
        }
    }
    (quantile(&mut errors, 0.5), quantile(&mut errors, 0.9), quantile(&mut with_contact, 0.5), quantile(&mut without, 0.5), worst_qpos)
}

fn dynamics(task: TaskId, physics: Physics, max_median: f64, max_p90: f64) {
    let (median, p90, contact, free, qpos) = one_step_errors(task, physics);
    println!("| {} | {physics} | {median:.2e} | {p90:.2e} | {contact:.2e} | {free:.2e} | (new qpos: worst {qpos:.2e})", task.name());
    assert!(median.is_finite() && p90.is_finite());
    assert!(median <= max_median, "{} ({physics}): median {median} > {max_median}", task.name());
    assert!(p90 <= max_p90, "{} ({physics}): 90th percentile {p90} > {max_p90}", task.name());
    if physics == Physics::Native {
        let tol = NATIVE_QPOS_TOL;
        assert!(
            qpos <= tol,
            "{} ({physics}): the new qpos differs from MuJoCo's by {qpos:.2e} relative (tolerance {tol:.0e})",
            task.name()
        );
    }
}

/// The fidelity table of both backends (`cargo test --release -p d2pc-sim --test dynamics_parity
/// fidelity_table -- --nocapture`): the numbers of `docs/FIDELITY.md`.
#[test]
fn fidelity_table() {
    println!("| task | backend | median e | 90th percentile | median with contact | median without |");
    println!("| --- | --- | ---: | ---: | ---: | ---: |");
    for task in TaskId::ALL {
        let native = one_step_errors(task, Physics::Native);
        let rapier = one_step_errors(task, Physics::Rapier);
        for (physics, (median, p90, contact, free, _)) in [(Physics::Native, native), (Physics::Rapier, rapier)] {
            println!("| {} | {physics} | {median:.2e} | {p90:.2e} | {contact:.2e} | {free:.2e} |", task.name());
        }
        assert!(native.0 < rapier.0 && native.1 < rapier.1, "{}: the native backend must be closer to MuJoCo than Rapier", task.name());
    }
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
    ($task:expr, $native:ident, $rapier:ident, $stab:ident, $med:expr, $p90:expr) => {
        task_tests!($task, $native, $rapier, $stab, $med, $p90, NATIVE_MEDIAN, NATIVE_P90);
    };
    ($task:expr, $native:ident, $rapier:ident, $stab:ident, $med:expr, $p90:expr, $nmed:expr, $np90:expr) => {
        #[test]
        fn $native() {
            dynamics($task, Physics::Native, $nmed, $np90);
        }
        #[test]
        fn $rapier() {
            dynamics($task, Physics::Rapier, $med, $p90);
        }
        #[test]
        fn $stab() {
            stability($task, 0.01);
        }
    };
}

task_tests!(TaskId::Hopper, hopper_one_step_native, hopper_one_step_rapier, hopper_stays_finite_rapier, 0.25, 1.0);
task_tests!(TaskId::Walker2d, walker2d_one_step_native, walker2d_one_step_rapier, walker2d_stays_finite_rapier, 0.25, 1.0);
task_tests!(TaskId::HalfCheetah, half_cheetah_one_step_native, half_cheetah_one_step_rapier, half_cheetah_stays_finite_rapier, 0.25, 1.0);
task_tests!(TaskId::Ant, ant_one_step_native, ant_one_step_rapier, ant_stays_finite_rapier, 0.25, 1.0);
task_tests!(TaskId::Humanoid, humanoid_one_step_native, humanoid_one_step_rapier, humanoid_stays_finite_rapier, 0.25, 1.0);
task_tests!(TaskId::InvertedDoublePendulum, pendulum_one_step_native, pendulum_one_step_rapier, pendulum_stays_finite_rapier, 0.10, 1.0);

/// A body pushed along the floor stops, on both backends: from the reference pose with 1 m/s
/// along x and zero controls, friction must bring the root's horizontal velocity under 0.05 m/s
/// within 250 control steps. (Built joint by joint, Rapier applied no floor friction to the planar
/// trees at all: the Hopper and Walker2d kept sliding at 0.99 and 0.76 m/s; `physics/rapier/joint_chains.rs`.)
#[test]
fn planar_bodies_feel_floor_friction() {
    for (task, physics) in
        [TaskId::Hopper, TaskId::Walker2d, TaskId::HalfCheetah, TaskId::Ant].into_iter().flat_map(|t| Physics::ALL.map(|p| (t, p)))
    {
        let model = Model::builtin(task).unwrap();
        let mut world = World::new(model.clone(), physics).unwrap();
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
        println!("{} ({physics}): slid {travelled:.3} m, horizontal velocity after 250 steps {speed:.4} m/s", task.name());
        assert!(speed.abs() < 0.05, "{} ({physics}): still sliding at {speed} m/s", task.name());
    }
}
