//! Agent-level invariants: the policy losses send no gradient into the critics; target networks
//! move by exactly τ per update; save → load restores an agent bit for bit; bad names and
//! mismatched checkpoints are clear errors.

mod common;

use common::*;
use learn::algos::d3pc::{D3pc, D3pcConfig};
use learn::algos::sd2pc::{Sd2pc, Sd2pcConfig};
use learn::algos::{load_agent, save_agent, AlgoConfig, AlgoId, CommonConfig};
use learn::replay_buffer::{Batch, ReplayBuffer};
use learn::rng::seeded;
use rand::Rng;

fn small() -> CommonConfig {
    CommonConfig { hidden: vec![32, 32], batch_size: 32, ..CommonConfig::default() }
}

/// `algo`'s defaults on the Hopper with small networks (its own critic learning rate kept).
fn small_config(algo: AlgoId) -> AlgoConfig {
    let mut cfg = AlgoConfig::for_task(algo, "hopper");
    let lr = cfg.common().critic_lr;
    *cfg.common_mut() = CommonConfig { critic_lr: lr, ..small() };
    cfg
}

fn batch(obs_dim: usize, act_dim: usize, seed: u64) -> Batch {
    let mut r = rng(seed);
    let mut buf = ReplayBuffer::new(obs_dim, act_dim, 256).unwrap();
    for _ in 0..256 {
        let o: Vec<f32> = (0..obs_dim).map(|_| r.random_range(-1.0..1.0)).collect();
        let a: Vec<f32> = (0..act_dim).map(|_| r.random_range(-1.0..1.0)).collect();
        let o2: Vec<f32> = (0..obs_dim).map(|_| r.random_range(-1.0..1.0)).collect();
        buf.push(&o, &a, r.random_range(-1.0..1.0), &o2, r.random::<f64>() < 0.1).unwrap();
    }
    let mut b = Batch::default();
    buf.sample_into(32, &mut r, &mut b);
    b
}

fn critic_bits(critics: &learn::components::Critics) -> Vec<u32> {
    critics.nets.iter().flat_map(|n| n.net.params().iter().map(|p| p.to_bits())).collect()
}

#[test]
fn sd2pc_policy_loss_sends_no_gradient_to_the_critics() {
    let mut r = seeded(1);
    let mut agent = Sd2pc::new(Sd2pcConfig { common: small(), ..Sd2pcConfig::default() }, 5, 3, &mut r).unwrap();
    let b = batch(5, 3, 2);
    let before = critic_bits(&agent.critics);
    let policy_before = agent.policy.net.params().to_vec();
    agent.policy_step(&b, &mut r).unwrap();
    assert_eq!(before, critic_bits(&agent.critics), "the policy step changed a critic");
    assert_ne!(policy_before, agent.policy.net.params(), "the policy step did not change the policy");
}

#[test]
fn d3pc_decomposed_loss_sends_no_gradient_to_the_critics() {
    let mut r = seeded(3);
    let mut agent = D3pc::new(D3pcConfig { common: small(), ..D3pcConfig::default() }, 5, 3, &mut r).unwrap();
    let b = batch(5, 3, 4);
    let before = critic_bits(&agent.critics);
    let grid = learn::bins::BinGrid::new(20).unwrap();
    agent.qd.train(&b.obs, &mut agent.critics, &grid, faer::Par::Seq).unwrap();
    assert_eq!(before, critic_bits(&agent.critics));
}

#[test]
fn targets_move_by_tau_per_update() {
    let mut r = seeded(5);
    let tau = 0.01;
    let mut agent = D3pc::new(D3pcConfig { common: CommonConfig { tau, ..small() }, ..D3pcConfig::default() }, 4, 2, &mut r).unwrap();
    let b = batch(4, 2, 6);
    for _ in 0..3 {
        let target_before: Vec<f32> = agent.critics.nets[0].target.as_ref().unwrap().params().to_vec();
        let qd_target_before: Vec<f32> = agent.qd.net.target.as_ref().unwrap().params().to_vec();
        learn::algos::Agent::update(&mut agent, &b, &mut r).unwrap();
        for (net, before) in [(&agent.critics.nets[0], &target_before), (&agent.qd.net, &qd_target_before)] {
            let after = net.target.as_ref().unwrap().params();
            for ((&a, &t), &o) in after.iter().zip(before).zip(net.net.params()) {
                let expected = t as f64 + tau * (o as f64 - t as f64);
                assert!((a as f64 - expected).abs() <= 1e-6 * expected.abs().max(1e-3), "{a} vs {expected}");
            }
        }
    }
}

#[test]
fn save_load_round_trip_restores_every_algorithm() {
    let dir = std::env::temp_dir().join(format!("d2pc-agents-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for algo in AlgoId::ALL {
        let cfg = small_config(algo);
        let mut r = seeded(7);
        let mut a = cfg.build(6, 2, &mut r).unwrap();
        let b = batch(6, 2, 8);
        for _ in 0..3 {
            a.update(&b, &mut r).unwrap();
        }
        let path = dir.join(format!("{}.safetensors", algo.name()));
        save_agent(a.as_ref(), &path).unwrap();
        let mut fresh = cfg.build(6, 2, &mut seeded(99)).unwrap();
        load_agent(fresh.as_mut(), &path).unwrap();
        // Identical continuations: same update, same actions.
        let (mut r1, mut r2) = (seeded(11), seeded(11));
        let m1 = a.update(&b, &mut r1).unwrap();
        let m2 = fresh.update(&b, &mut r2).unwrap();
        assert_eq!(format!("{m1:?}"), format!("{m2:?}"), "{algo:?}");
        let obs = vec![0.1f32; 6];
        assert_eq!(a.act(&obs, true, &mut r1), fresh.act(&obs, true, &mut r2), "{algo:?}");
        // A checkpoint of another algorithm is refused.
        if algo != AlgoId::Sd2pc {
            let mut other = AlgoConfig::for_task(AlgoId::Sd2pc, "hopper").build(6, 2, &mut seeded(1)).unwrap();
            assert!(load_agent(other.as_mut(), &path).is_err(), "{algo:?} checkpoint loaded into SD2PC");
        }
    }
}

#[test]
fn unknown_algorithm_lists_the_valid_names() {
    let err = AlgoId::parse("ppo").unwrap_err().to_string();
    assert!(err.contains("ppo") && err.contains("sd2pc") && err.contains("ddpg"), "{err}");
    assert_eq!(AlgoId::parse("TD3-DQ").unwrap(), AlgoId::Td3Dq);
}

#[test]
fn invalid_settings_are_rejected() {
    let mut cfg = AlgoConfig::for_task(AlgoId::Td3, "hopper");
    if let AlgoConfig::Td3(c) = &mut cfg {
        c.common.gamma = 1.5;
    }
    let err = cfg.build(3, 1, &mut seeded(0)).err().unwrap().to_string();
    assert!(err.contains("gamma"), "{err}");
}

#[test]
fn paper_learning_rates_per_task() {
    for (task, lr) in [("humanoid", 3e-4), ("Ant-v5", 3e-4), ("hopper", 1e-3), ("inverted_double_pendulum", 1e-3)] {
        match AlgoConfig::for_task(AlgoId::Sd2pc, task) {
            AlgoConfig::Sd2pc(c) => assert_eq!((c.policy_lr, c.common.critic_lr), (lr, lr), "{task}"),
            _ => unreachable!(),
        }
    }
}

#[test]
fn every_metric_an_update_reports_is_a_column_of_the_registry_in_its_order() {
    for algo in AlgoId::ALL {
        let mut r = seeded(3);
        let mut agent = small_config(algo).build(6, 2, &mut r).unwrap();
        let b = batch(6, 2, 4);
        let columns = algo.metrics();
        let mut seen = std::collections::BTreeSet::new();
        // Four updates: the delayed actors (every second update) report their loss in two.
        for _ in 0..4 {
            let metrics = agent.update(&b, &mut r).unwrap();
            let column = |name: &str| columns.iter().position(|c| *c == name).unwrap_or_else(|| panic!("{algo:?}: no column `{name}`"));
            let positions: Vec<usize> = metrics.iter().map(|(name, _)| column(name)).collect();
            assert!(positions.windows(2).all(|w| w[0] < w[1]), "{algo:?}: {metrics:?} is not in the order of {columns:?}");
            seen.extend(metrics.iter().map(|(name, _)| *name));
        }
        assert_eq!(seen.len(), columns.len(), "{algo:?}: the registry names metrics the updates never report: {columns:?} vs {seen:?}");
    }
}
