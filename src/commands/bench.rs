//! `d2pc bench …`: speed measurements printed as one JSON line each.

use anyhow::{bail, Result};
use clap::Subcommand;
use learn::algos::{AlgoConfig, AlgoId};
use learn::replay_buffer::{Batch, ReplayBuffer};
use learn::rng::seeded;
use rand::Rng;
use sim::{TaskId, TaskSpec};
use std::time::Instant;

/// The benchmarks.
#[derive(Subcommand)]
pub enum BenchCommand {
    /// Gradient updates per second of an algorithm at a task's sizes (batch 256, 256-256
    /// networks, the paper's defaults), on a replay buffer of random transitions.
    Update {
        /// Algorithm.
        #[arg(long)]
        algo: AlgoId,
        #[arg(long, help = crate::cli::task_help!(), value_parser = crate::cli::TaskSpecParser)]
        env: TaskSpec,
        /// Threads for the matrix products.
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// Timed updates (after 5 untimed ones).
        #[arg(long, default_value_t = 200)]
        updates: usize,
    },
    /// Physics steps per second of a task's model on one core, contacts active: uniform random
    /// controls, reset to the reference state every 1000 control steps.
    Sim {
        #[arg(long, help = crate::cli::task_help!(), value_parser = crate::cli::TaskSpecParser)]
        env: TaskSpec,
        /// Physics steps to time.
        #[arg(long, default_value_t = 20_000)]
        steps: usize,
        /// Physics backend.
        #[arg(long, default_value = "native")]
        physics: sim::Physics,
    },
    /// Environment steps per second of a task (uniform random actions, reset on termination or
    /// truncation), one core.
    Env {
        #[arg(long, help = crate::cli::task_help!(), value_parser = crate::cli::TaskSpecParser)]
        env: TaskSpec,
        /// Environment steps to time.
        #[arg(long, default_value_t = 5_000)]
        steps: usize,
        /// Physics backend.
        #[arg(long, default_value = "native")]
        physics: sim::Physics,
    },
}

/// Runs a benchmark.
#[allow(clippy::needless_pass_by_value)]
pub fn run(cmd: BenchCommand) -> Result<()> {
    match cmd {
        BenchCommand::Update { algo, env, threads, updates } => bench_update(algo, env, threads, updates),
        BenchCommand::Sim { env, steps, physics } => bench_sim(env.task, steps, physics),
        BenchCommand::Env { env, steps, physics } => bench_env(env, steps, physics),
    }
}

fn bench_update(algo: AlgoId, spec: TaskSpec, threads: usize, updates: usize) -> Result<()> {
    if threads == 0 || updates == 0 {
        bail!("--threads and --updates must be positive (got {threads} and {updates})");
    }
    let mut cfg = AlgoConfig::for_task(algo, spec.task.name());
    cfg.common_mut().threads = threads;
    // The sizes of the version asked for (v4's Ant observes no contact forces).
    let env = sim::make(&spec.name())?;
    let (od, ad) = (env.observation_dim(), env.action_dim());
    let mut rng = seeded(0);
    let mut agent = cfg.build(od, ad, &mut rng)?;
    let mut buffer = ReplayBuffer::new(od, ad, 10_000)?;
    for _ in 0..10_000 {
        let o: Vec<f32> = (0..od).map(|_| rng.random_range(-1.0..1.0)).collect();
        let a: Vec<f32> = (0..ad).map(|_| rng.random_range(-1.0..1.0)).collect();
        let o2: Vec<f32> = (0..od).map(|_| rng.random_range(-1.0..1.0)).collect();
        buffer.push(&o, &a, rng.random_range(-1.0..1.0), &o2, rng.random::<f64>() < 0.01)?;
    }
    let mut batch = Batch::default();
    let batch_size = cfg.common().batch_size;
    for _ in 0..5 {
        buffer.sample_into(batch_size, &mut rng, &mut batch);
        agent.update(&batch, &mut rng)?;
    }
    let start = Instant::now();
    for _ in 0..updates {
        buffer.sample_into(batch_size, &mut rng, &mut batch);
        agent.update(&batch, &mut rng)?;
    }
    let rate = updates as f64 / start.elapsed().as_secs_f64();
    println!(
        "{}",
        serde_json::json!({ "algo": algo.name(), "task": spec.name(), "threads": threads, "updates_per_s": (rate * 10.0).round() / 10.0 })
    );
    Ok(())
}

fn bench_sim(task: TaskId, steps: usize, physics: sim::Physics) -> Result<()> {
    if steps == 0 {
        bail!("--steps must be positive");
    }
    let model = sim::model::Model::builtin(task)?;
    let ranges: Vec<[f64; 2]> = model.companion.actuator.iter().map(|a| a.ctrlrange).collect();
    let frame_skip = model.companion.model.frame_skip;
    let mut world = sim::physics::World::new(model, physics)?;
    let (qpos0, qvel0) = (world.qpos().to_vec(), world.qvel().to_vec());
    let mut rng = seeded(0);
    let start = Instant::now();
    let mut done = 0;
    while done < steps {
        let ctrl: Vec<f64> = ranges.iter().map(|r| rng.random_range(r[0]..r[1])).collect();
        world.set_ctrl(&ctrl)?;
        for _ in 0..frame_skip {
            world.step()?;
        }
        done += frame_skip;
        if done % (1000 * frame_skip) == 0 {
            world.set_state(&qpos0, &qvel0)?;
        }
    }
    let rate = done as f64 / start.elapsed().as_secs_f64();
    println!("{}", serde_json::json!({ "task": task.name(), "physics": physics.name(), "steps_per_s": rate.round() }));
    Ok(())
}

fn bench_env(spec: TaskSpec, steps: usize, physics: sim::Physics) -> Result<()> {
    if steps == 0 {
        bail!("--steps must be positive");
    }
    let mut env = sim::make_on(&spec.name(), physics)?;
    let (low, high) = (env.action_low(), env.action_high());
    let mut rng = seeded(0);
    env.reset(Some(0))?;
    let start = Instant::now();
    for _ in 0..steps {
        let a: Vec<f64> = low.iter().zip(&high).map(|(l, h)| rng.random_range(*l..*h)).collect();
        let s = env.step(&a)?;
        if s.terminated || s.truncated {
            env.reset(None)?;
        }
    }
    let rate = steps as f64 / start.elapsed().as_secs_f64();
    println!("{}", serde_json::json!({ "task": spec.name(), "physics": physics.name(), "env_steps_per_s": rate.round() }));
    Ok(())
}
