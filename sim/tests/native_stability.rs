//! Native backend, stability: 100 000 control steps of uniform random actions
//! per task stay finite (no reset, termination ignored); then, from Gymnasium's seed-0 reset state,
//! 10 000 steps each of saturated actions (all +1, all −1, and alternating every step), and no geom
//! sinks deeper into the floor than in MuJoCo on the same actions (`tests/golden/<task>.json`,
//! `saturated`, measured the same way: the lowest point of any floor-colliding geom after each
//! control step).
//!
//! After a few hundred steps the trajectories of a chaotic pattern part (MuJoCo moved by 1e-15
//! reaches HalfCheetah's alternating depth anywhere from 48.1 to 60.3 mm), so the depth of one run
//! is a sample of a spread, and one run of either simulator can land in its tail. Both sides run
//! as many times as the golden data holds (from the reset state, and from it moved by
//! 1e-15·N(0, 1)): five where MuJoCo's five agree, 25 where they spread (the alternating pattern
//! on Walker2d and HalfCheetah). The median of ours may be no deeper than MuJoCo's median by more
//! than the error of the two medians: `SLACK_SE` standard errors of their difference, or
//! `DEPTH_ROUNDOFF` where the runs agree.
//! Regenerate the data: `python scripts/mujoco_reference.py --saturated-only`.

// Shared by the test files, each reading its share (`tests/golden_fields.rs` checks the whole).
#[allow(dead_code)]
mod common;

use common::*;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use sim::model::Model;
use sim::physics::{Physics, World};
use sim::TaskId;

/// Standard errors of the difference of the two medians that ours may lie below MuJoCo's: a
/// one-sided bound, crossed about once in 700 draws of the perturbations by a same-distributed
/// pair if the errors were normal (more often for these skewed spreads, estimated from 25 runs).
const SLACK_SE: f64 = 3.0;

/// The least slack (m), which applies where neither side's runs spread: the last digits of a
/// depth of centimetres after 10 000 steps, which differ by round-off between the two simulators
/// (1.8e-12 m at most). Unrelated to the reference script's 1e-9 m spread that marks a pattern
/// chaotic, which only decides how many runs both sides make.
const DEPTH_ROUNDOFF: f64 = 1e-10;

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

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The standard error of a sample median, `√(π/2) · s / √n` (large-sample, normal; s with ddof 1).
fn median_standard_error(v: &[f64]) -> f64 {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (std::f64::consts::FRAC_PI_2 * var / n).sqrt()
}

fn saturated(task: TaskId) {
    let g = golden(task);
    let model = Model::builtin(task).unwrap();
    let (lo, hi): (Vec<f64>, Vec<f64>) = model.companion.actuator.iter().map(|a| (a.ctrlrange[0], a.ctrlrange[1])).unzip();
    let reset = &g.episodes[0];
    for (name, reference) in [("plus", &g.saturated.plus), ("minus", &g.saturated.minus), ("alternating", &g.saturated.alternating)] {
        let runs = reference.as_ref().map_or(5, Vec::len) as u64;
        let mut lows = Vec::new();
        for run in 0..runs {
            let mut world = World::new(model.clone(), Physics::Native).unwrap();
            let mut rng = rand_pcg::Pcg64::seed_from_u64(run);
            let qpos: Vec<f64> = reset
                .reset_qpos
                .iter()
                .map(|q| if run == 0 { *q } else { q + 1e-15 * <StandardNormal as Distribution<f64>>::sample(&StandardNormal, &mut rng) })
                .collect();
            world.set_state(&qpos, &reset.reset_qvel).unwrap();
            let mut lowest = f64::INFINITY;
            for step in 0..10_000 {
                let a = if name == "plus" || (name == "alternating" && step % 2 == 0) { &hi } else { &lo };
                world.set_ctrl(a).unwrap();
                world.control_step().unwrap_or_else(|e| panic!("{} {name} run {run} step {step}: {e}", task.name()));
                lowest = lowest.min(world.lowest_geom_point());
            }
            lows.push(lowest);
        }
        match reference {
            Some(theirs) => {
                let (ours_m, theirs_m) = (median(lows.clone()), median(theirs.clone()));
                let se = median_standard_error(&lows).hypot(median_standard_error(theirs));
                let slack = (SLACK_SE * se).max(DEPTH_ROUNDOFF);
                println!(
                    "{} {name}: lowest geom point, median of {runs} runs {ours_m:.6} m, MuJoCo's {theirs_m:.6} m: \
                     ours − MuJoCo's {:.3e} m, slack {slack:.3e} m (SE {se:.3e}); ours {lows:.4?}",
                    task.name(),
                    ours_m - theirs_m
                );
                assert!(
                    ours_m >= theirs_m - slack,
                    "{} {name}: our median depth {ours_m} m is below MuJoCo's {theirs_m} m by more than {slack} m",
                    task.name()
                );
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

/// What the Rapier backend does under the same saturated actions, for `docs/PHYSICS.md`: run with
/// `cargo test --release -p d2pc-sim --test native_stability rapier_under_saturated_actions -- --ignored --nocapture`.
/// A measurement, not a check (the Rapier backend is kept as it is): it prints the deepest point
/// of one run per pattern, or the step at which the run diverged, beside MuJoCo's median.
#[test]
#[ignore = "a measurement for the docs; the Rapier backend has no depth bound"]
fn rapier_under_saturated_actions() {
    for task in [TaskId::Hopper, TaskId::Walker2d, TaskId::HalfCheetah, TaskId::Ant, TaskId::Humanoid] {
        let g = golden(task);
        let model = Model::builtin(task).unwrap();
        let (lo, hi): (Vec<f64>, Vec<f64>) = model.companion.actuator.iter().map(|a| (a.ctrlrange[0], a.ctrlrange[1])).unzip();
        for (name, reference) in [("plus", &g.saturated.plus), ("minus", &g.saturated.minus), ("alternating", &g.saturated.alternating)] {
            let mut world = World::new(model.clone(), Physics::Rapier).unwrap();
            world.set_state(&g.episodes[0].reset_qpos, &g.episodes[0].reset_qvel).unwrap();
            let mut lowest = f64::INFINITY;
            let mut outcome = String::from("finite");
            for step in 0..10_000 {
                let a = if name == "plus" || (name == "alternating" && step % 2 == 0) { &hi } else { &lo };
                world.set_ctrl(a).unwrap();
                if let Err(e) = world.control_step() {
                    outcome = format!("diverged at step {step}: {e}");
                    break;
                }
                lowest = lowest.min(world.lowest_geom_point());
            }
            let theirs = reference.clone().map(median).unwrap_or(f64::NAN);
            println!("| {} | {name} | {:.3} | {:.3} | {outcome} |", task.name(), lowest, theirs);
        }
    }
}
