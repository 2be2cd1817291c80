//! Native backend, episodes, on Gymnasium's own reset states (seeds 0–4 of
//! `tests/golden/<task>.json`, `episodes`):
//! - the first observation equals Gymnasium's entry for entry (`set_state` keeps `qpos` as given,
//!   an unnormalised quaternion included), to 1e-12;
//! - zero-action episodes end at the same step as MuJoCo's, with the same return to 1e-3
//!   (measured: ≤ 2e-4, Walker2d seed 1; the rest ≤ 4e-6);
//! - random-action episodes (Gymnasium's actions) of the tasks that terminate end at the same step
//!   as MuJoCo's, with returns within 1%;
//! - with termination off, how long the returns of the random rollouts stay within 1% of MuJoCo's
//!   (`|R − R_mj| ≤ 1% of Σ|r_mj|` so far) is printed per seed beside MuJoCo's own chaos floor
//!   (MuJoCo against itself with `qpos` moved by 1e-15). Asserted: at least the terminating
//!   episode's length, and on HalfCheetah, which never terminates and whose 1000-step returns
//!   MuJoCo itself cannot repeat within 25% after a 1e-15 change, at least as long as MuJoCo's
//!   own per-step rewards stay within 1e-6 of themselves.
//!
//! Regenerate the data: `python scripts/mujoco_reference.py`.

// Shared by the test files, each reading its share (`tests/golden_fields.rs` checks the whole).
#[allow(dead_code)]
mod common;

use common::envs::task_env;
use common::*;
use sim::physics::Physics;
use sim::{Env, TaskId};

/// The time limit of every task.
const LIMIT: usize = 1000;

/// Sets Gymnasium's reset state and checks the first observation.
fn start(env: &mut dyn sim::tasks::WorldEnv, e: &GoldenEpisode, task: TaskId) {
    env.reset(None).unwrap();
    env.world_mut().set_state(&e.reset_qpos, &e.reset_qvel).unwrap();
    assert_eq!(env.world().qpos(), e.reset_qpos.as_slice(), "{} seed {}: qpos not kept as given", task.name(), e.seed);
    let obs = env.observe();
    assert_eq!(obs.len(), e.reset_obs.len());
    for (k, (a, b)) in obs.iter().zip(&e.reset_obs).enumerate() {
        assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "{} seed {}: reset observation[{k}] = {a}, Gymnasium {b}", task.name(), e.seed);
    }
}

/// (length, return, per-step rewards) of an episode of `actions` (cut at `LIMIT` or termination).
fn run(env: &mut dyn sim::tasks::WorldEnv, actions: impl Iterator<Item = Vec<f64>>) -> (usize, f64, Vec<f64>) {
    let mut rewards = Vec::new();
    for a in actions.take(LIMIT) {
        let s = env.step(&a).unwrap();
        rewards.push(s.reward);
        if s.terminated {
            break;
        }
    }
    (rewards.len(), rewards.iter().sum(), rewards)
}

fn check(task: TaskId) {
    let g = golden(task);
    let mut env = task_env(task, Physics::Native, true);
    let mut free = task_env(task, Physics::Native, false);
    let zero = vec![0.0; env.action_dim()];
    for e in &g.episodes {
        let at = format!("{} seed {}", task.name(), e.seed);
        start(env.as_mut(), e, task);
        let (length, ret, _) = run(env.as_mut(), std::iter::repeat(zero.clone()));
        println!("{at}: zero actions: {length} steps, return {ret:.6} (MuJoCo {} steps, {:.6})", e.zero_length, e.zero_return);
        assert_eq!(length, e.zero_length, "{at}: the zero-action episode ends at step {length}, MuJoCo's at {}", e.zero_length);
        assert!(
            (ret - e.zero_return).abs() <= 1e-3 * e.zero_return.abs().max(1.0),
            "{at}: zero-action return {ret}, MuJoCo {}",
            e.zero_return
        );

        start(env.as_mut(), e, task);
        let (length, ret, _) = run(env.as_mut(), e.random_actions.iter().cloned());
        let theirs: f64 = e.random_rewards[..e.random_length.min(e.random_rewards.len())].iter().sum();
        assert_eq!(length, e.random_length, "{at}: the random-action episode ends at step {length}, MuJoCo's at {}", e.random_length);
        if task != TaskId::HalfCheetah {
            assert!((ret - theirs).abs() <= 0.01 * theirs.abs().max(1.0), "{at}: random-action return {ret}, MuJoCo {theirs}");
        }

        // The horizon of 1% agreement with termination off.
        start(free.as_mut(), e, task);
        let (_, _, ours) = run(free.as_mut(), e.random_actions.iter().cloned());
        let first_apart =
            ours.iter().zip(&e.random_rewards).position(|(a, b)| (a - b).abs() > 1e-6 * (1.0 + b.abs())).unwrap_or(ours.len());
        let (mut r_ours, mut r_theirs, mut magnitude, mut horizon) = (0.0, 0.0, 0.0, 0);
        for (a, b) in ours.iter().zip(&e.random_rewards) {
            r_ours += a;
            r_theirs += b;
            magnitude += b.abs();
            if (r_ours - r_theirs).abs() > 0.01 * magnitude {
                break;
            }
            horizon += 1;
        }
        println!(
            "{at}: random actions: episode {length} steps, return {ret:.4} (MuJoCo {theirs:.4}); termination off: rewards within 1e-6 for {first_apart} steps (MuJoCo against itself moved by 1e-15: {}), returns within 1% for {horizon} of {} steps (return {:.2}, MuJoCo {:.2}, MuJoCo moved by 1e-15 {:.2})",
            e.chaos_horizon,
            e.random_rewards.len(),
            ours.iter().sum::<f64>(),
            e.random_rewards.iter().sum::<f64>(),
            e.chaos_return
        );
        if task == TaskId::HalfCheetah {
            assert!(horizon >= e.chaos_horizon, "{at}: returns agree for {horizon} steps, MuJoCo repeats itself for {}", e.chaos_horizon);
        } else {
            assert!(
                horizon >= e.random_length.min(e.random_rewards.len()),
                "{at}: returns agree for {horizon} steps, fewer than the episode's {}",
                e.random_length
            );
        }
    }
}

test_each_task!(check);
