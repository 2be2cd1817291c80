//! Each of the eight algorithms solves a one-step bandit with a known optimum, from a fixed seed
//! in a fixed number of updates: catches sign errors that the property tests cannot.
//!
//! The bandit: observation ~ U(−1, 1)³ (irrelevant), action in [−1, 1]², reward
//! `1 − ‖a − a*‖²` with `a* = (0.35, −0.45)` (two bin centres for N = 20), every episode one step.

mod common;

use learn::algos::{AlgoConfig, AlgoId, CommonConfig};
use learn::replay_buffer::{Batch, ReplayBuffer};
use learn::rng::seeded;
use rand::Rng;

const OPTIMUM: [f32; 2] = [0.35, -0.45];

fn reward(a: &[f32]) -> f32 {
    1.0 - a.iter().zip(OPTIMUM).map(|(x, o)| (x - o) * (x - o)).sum::<f32>()
}

/// The algorithm's configuration on the bandit: 64-64 networks, batch 64, learning rates 1e-3.
fn config(algo: AlgoId) -> AlgoConfig {
    let lr = 1e-3;
    let mut cfg = AlgoConfig::for_task(algo, "bandit");
    *cfg.common_mut() = CommonConfig { hidden: vec![64, 64], batch_size: 64, critic_lr: lr, ..CommonConfig::default() };
    match &mut cfg {
        AlgoConfig::Sac(c) => c.actor_lr = lr,
        AlgoConfig::Td3(c) => c.actor_lr = lr,
        AlgoConfig::Ddpg(c) => c.td3.actor_lr = lr,
        _ => {}
    }
    cfg
}

/// Trains `algo` for `updates` updates after 256 random steps; returns the mean evaluation reward.
fn train(algo: AlgoId, updates: usize) -> f32 {
    let mut rng = seeded(2024);
    let cfg = config(algo);
    let batch_size = cfg.common().batch_size;
    let mut agent = cfg.build(3, 2, &mut rng).unwrap();
    let mut buf = ReplayBuffer::new(3, 2, 10_000).unwrap();
    let mut batch = Batch::default();
    for step in 0..256 + updates {
        let obs: Vec<f32> = (0..3).map(|_| rng.random_range(-1.0..1.0)).collect();
        agent.on_env_step(step as u64);
        let a = if step < 256 { vec![rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)] } else { agent.act(&obs, true, &mut rng) };
        assert!(a.iter().all(|x| (-1.0..=1.0).contains(x)), "{algo:?} acted outside [-1, 1]: {a:?}");
        buf.push(&obs, &a, reward(&a), &[0.0; 3], true).unwrap();
        if step >= 256 {
            buf.sample_into(batch_size, &mut rng, &mut batch);
            let metrics = agent.update(&batch, &mut rng).unwrap();
            assert!(metrics.iter().all(|(_, v)| v.is_finite()), "{algo:?}: {metrics:?}");
        }
    }
    let mut total = 0.0;
    for _ in 0..20 {
        let obs: Vec<f32> = (0..3).map(|_| rng.random_range(-1.0..1.0)).collect();
        total += reward(&agent.act(&obs, false, &mut rng));
    }
    total / 20.0
}

macro_rules! solves {
    ($name:ident, $algo:expr, $updates:expr, $min:expr) => {
        #[test]
        fn $name() {
            let r = train($algo, $updates);
            assert!(r >= $min, "{:?} reached a mean evaluation reward of {r}, needs {}", $algo, $min);
        }
    };
}

// The maximum is 1; a policy off by 0.1 in both dimensions scores 0.98.
solves!(sd2pc_solves_the_bandit, AlgoId::Sd2pc, 1500, 0.98);
solves!(d3pc_solves_the_bandit, AlgoId::D3pc, 1500, 0.98);
solves!(qpc_solves_the_bandit, AlgoId::Qpc, 1500, 0.98);
solves!(d3pc_ca_solves_the_bandit, AlgoId::D3pcCa, 1500, 0.98);
solves!(td3_dq_solves_the_bandit, AlgoId::Td3Dq, 1500, 0.98);
solves!(sac_solves_the_bandit, AlgoId::Sac, 1500, 0.98);
solves!(td3_solves_the_bandit, AlgoId::Td3, 1500, 0.98);
solves!(ddpg_solves_the_bandit, AlgoId::Ddpg, 1500, 0.98);

/// The same seed gives the same trained agent, bit for bit.
#[test]
fn training_is_deterministic() {
    for algo in [AlgoId::Sd2pc, AlgoId::Sac] {
        assert_eq!(train(algo, 50).to_bits(), train(algo, 50).to_bits(), "{algo:?}");
    }
}

/// At the paper's sizes (256-256 networks, batch 256; Walker2d's 17 observations and 6 actions)
/// with two threads, where the products are split over the threads and the twin critics run side
/// by side, the same seed still gives the same networks, bit for bit (and it prints whether they
/// are one thread's too).
#[test]
fn training_on_two_threads_is_deterministic() {
    let (obs_dim, act_dim) = (17, 6);
    let networks_after_four_updates = |algo: AlgoId, threads: usize| -> Vec<u32> {
        let mut rng = seeded(7);
        let mut cfg = AlgoConfig::for_task(algo, "walker2d");
        cfg.common_mut().threads = threads;
        let mut agent = cfg.build(obs_dim, act_dim, &mut rng).unwrap();
        let mut buf = ReplayBuffer::new(obs_dim, act_dim, 1_000).unwrap();
        for _ in 0..600 {
            let obs: Vec<f32> = (0..obs_dim).map(|_| rng.random_range(-1.0..1.0)).collect();
            let a: Vec<f32> = (0..act_dim).map(|_| rng.random_range(-1.0..1.0)).collect();
            buf.push(&obs, &a, rng.random_range(-1.0..1.0), &obs, false).unwrap();
        }
        let mut batch = Batch::default();
        for step in 0..4 {
            agent.on_env_step(step);
            buf.sample_into(256, &mut rng, &mut batch);
            agent.update(&batch, &mut rng).unwrap();
        }
        // Every parameter of every network, online and target.
        agent
            .nets()
            .iter()
            .flat_map(|(_, n)| n.net.params().iter().chain(n.target.iter().flat_map(|t| t.params())))
            .map(|x| x.to_bits())
            .collect()
    };
    for algo in [AlgoId::Sd2pc, AlgoId::Sac] {
        let two = networks_after_four_updates(algo, 2);
        assert!(two == networks_after_four_updates(algo, 2), "{algo:?}: two runs on two threads differ");
        let one = networks_after_four_updates(algo, 1);
        println!("{algo:?}: {} parameters; two threads {} one", two.len(), if two == one { "agree with" } else { "differ from" });
    }
}
