//! The v4 option (`docs/TASKS.md#v4-and-v5`), on both physics backends: the registry, the
//! dimensions and info keys of each v4 task, its own Walker2d model, and v4's returns against
//! v5's on the same seeds and actions.

use rand::{Rng, SeedableRng};
use sim::model::Model;
use sim::tasks::*;
use sim::{make_on, Env, GymVersion, Physics, TaskId, TaskSpec};

#[test]
fn registry_parses_both_versions_and_names_the_valid_ones() {
    assert_eq!(TaskSpec::parse("Hopper-v4").unwrap(), TaskSpec { task: TaskId::Hopper, version: GymVersion::V4 });
    assert_eq!(TaskSpec::parse("Hopper-v5").unwrap(), TaskSpec { task: TaskId::Hopper, version: GymVersion::V5 });
    assert_eq!(TaskSpec::parse("hopper").unwrap().version, GymVersion::V5);
    for id in TaskId::ALL {
        let v4 = TaskSpec { task: id, version: GymVersion::V4 };
        assert_eq!(TaskSpec::parse(&v4.name()).unwrap(), v4);
        assert_eq!(TaskSpec::parse(&v4.gym_id()).unwrap(), v4);
    }
    let err = TaskSpec::parse("Hopper-v3").unwrap_err().to_string();
    assert!(err.contains("Hopper-v3") && err.contains("Hopper-v5") && err.contains("hopper"), "{err}");
}

#[test]
fn v4_dimensions() {
    for physics in Physics::ALL {
        for (name, dim) in [
            ("Hopper-v4", 11),
            ("Walker2d-v4", 17),
            ("HalfCheetah-v4", 17),
            ("Ant-v4", 27),
            ("Humanoid-v4", 376),
            ("InvertedDoublePendulum-v4", 11),
        ] {
            let mut env = make_on(name, physics).unwrap();
            assert_eq!(env.observation_dim(), dim, "{name}");
            let (obs, info) = env.reset(Some(0)).unwrap();
            assert_eq!(obs.len(), dim, "{name}");
            assert!(info.is_empty(), "{name}: v4's reset info is empty, got {info:?}");
        }
        let ant = TaskEnv::on(AntV4 { base: Ant::new(AntConfig::default()), use_contact_forces: true }, physics).unwrap();
        assert_eq!(ant.observation_dim(), 111);
    }
}

/// Gymnasium v4's info keys (`docs/TASKS.md#v4-and-v5`, item 6).
#[test]
fn v4_info_keys() {
    for physics in Physics::ALL {
        let expected: [(&str, &[&str]); 6] = [
            ("Hopper-v4", &["x_position", "x_velocity"]),
            ("Walker2d-v4", &["x_position", "x_velocity"]),
            ("HalfCheetah-v4", &["reward_ctrl", "reward_run", "x_position", "x_velocity"]),
            (
                "Ant-v4",
                &[
                    "distance_from_origin",
                    "forward_reward",
                    "reward_ctrl",
                    "reward_forward",
                    "reward_survive",
                    "x_position",
                    "x_velocity",
                    "y_position",
                    "y_velocity",
                ],
            ),
            (
                "Humanoid-v4",
                &[
                    "distance_from_origin",
                    "forward_reward",
                    "reward_alive",
                    "reward_linvel",
                    "reward_quadctrl",
                    "x_position",
                    "x_velocity",
                    "y_position",
                    "y_velocity",
                ],
            ),
            ("InvertedDoublePendulum-v4", &[]),
        ];
        for (name, keys) in expected {
            let mut env = make_on(name, physics).unwrap();
            env.reset(Some(1)).unwrap();
            let step = env.step(&vec![0.0; env.action_dim()]).unwrap();
            let got: Vec<&str> = step.info.keys().copied().collect();
            assert_eq!(got, keys, "{name}");
        }
    }
}

/// Walker2d-v4's model is v5's with the right foot's friction 0.9 instead of 1.9.
#[test]
fn walker2d_v4_model_differs_only_in_the_right_foot_friction() {
    let (v4, v5) = (Model::builtin_version(TaskId::Walker2d, GymVersion::V4).unwrap(), Model::builtin(TaskId::Walker2d).unwrap());
    let (c4, c5) = (&v4.companion, &v5.companion);
    assert_eq!(c4.body.len(), c5.body.len());
    assert_eq!(c4.joint.len(), c5.joint.len());
    for (a, b) in c4.body.iter().zip(&c5.body) {
        assert_eq!((a.name.as_str(), a.mass), (b.name.as_str(), b.mass));
    }
    let differing: Vec<(&str, f64, f64)> = c4
        .geom
        .iter()
        .zip(&c5.geom)
        .filter(|(a, b)| a.friction != b.friction)
        .map(|(a, b)| (a.name.as_str(), a.friction[0], b.friction[0]))
        .collect();
    assert_eq!(differing, vec![("foot_geom", 0.9, 1.9)]);
}

/// Runs `episodes` episodes of `env` under seeded uniform random actions; per episode the return,
/// whether it terminated, and the sum of `info[key]` (0 when absent).
fn episodes(env: &mut dyn Env, seed: u64, episodes: usize, key: &str) -> Vec<(f64, bool, f64)> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed + 1000);
    let (low, high) = (env.action_low(), env.action_high());
    (0..episodes as u64)
        .map(|e| {
            env.reset(Some(seed * 100 + e)).unwrap();
            let (mut ret, mut term, mut sum) = (0.0, false, 0.0);
            for _ in 0..300 {
                let a: Vec<f64> = low.iter().zip(&high).map(|(&l, &h)| rng.random_range(l..h)).collect();
                let s = env.step(&a).unwrap();
                ret += s.reward;
                sum += s.info.get(key).copied().unwrap_or(0.0);
                if s.terminated || s.truncated {
                    term = s.terminated;
                    break;
                }
            }
            (ret, term, sum)
        })
        .collect()
}

/// `docs/TASKS.md#v4-and-v5`, item 1: under the same seeds and actions v4 and v5 run the same trajectories,
/// and a v4 return is the v5 return plus one healthy bonus on episodes that terminate — plus,
/// for Ant and Humanoid, the contact cost v5 adds and v4 does not.
#[test]
fn v4_returns_are_v5_returns_plus_the_bonus_rule() {
    for physics in Physics::ALL {
        for (task, bonus) in [
            (TaskId::Hopper, 1.0),
            (TaskId::HalfCheetah, 0.0),
            (TaskId::Ant, 1.0),
            (TaskId::Humanoid, 5.0),
            (TaskId::InvertedDoublePendulum, 10.0),
        ] {
            let mut v4 = make_on(&TaskSpec { task, version: GymVersion::V4 }.gym_id(), physics).unwrap();
            let mut v5 = make_on(task.gym_id(), physics).unwrap();
            let (r4, r5) = (episodes(&mut v4, 3, 4, ""), episodes(&mut v5, 3, 4, "reward_contact"));
            let mut terminated = 0;
            for ((ret4, term4, _), (ret5, term5, contact5)) in r4.iter().zip(&r5) {
                assert_eq!(term4, term5, "{}: v4 and v5 episodes end differently", task.name());
                let expected = ret5 - contact5 + if *term5 { bonus } else { 0.0 };
                assert!((ret4 - expected).abs() <= 1e-9 * (1.0 + expected.abs()), "{}: v4 return {ret4}, expected {expected}", task.name());
                terminated += *term5 as usize;
            }
            if bonus > 0.0 {
                assert!(terminated > 0, "{}: no episode terminated, so the bonus rule went unchecked", task.name());
            }
        }
    }
}

/// Humanoid-v4's blocks hold the world body and the free-joint dofs; the rest are v5's entries.
#[test]
fn humanoid_v4_observation_is_v5_with_the_world_body_and_free_dofs() {
    for physics in Physics::ALL {
        let mut v4 = TaskEnv::on(HumanoidV4(Humanoid::new(HumanoidConfig::default())), physics).unwrap();
        let mut v5 = TaskEnv::on(Humanoid::new(HumanoidConfig::default()), physics).unwrap();
        v4.reset(Some(5)).unwrap();
        v5.reset(Some(5)).unwrap();
        let a = vec![0.1; 17];
        let (o4, o5) = (v4.step(&a).unwrap().obs, v5.step(&a).unwrap().obs);
        // (v4 range, v5 range) of each block: qpos+qvel, cinert, cvel, qfrc_actuator, cfrc_ext.
        let blocks = [(0..45, 0..45), (55..185, 45..175), (191..269, 175..253), (275..292, 253..270), (298..376, 270..348)];
        for (r4, r5) in blocks {
            assert_eq!(&o4[r4.clone()], &o5[r5.clone()], "v4 {r4:?} vs v5 {r5:?}");
        }
        assert!(o4[45..55].iter().chain(&o4[185..191]).chain(&o4[292..298]).all(|&x| x == 0.0), "the world body's entries are 0");
    }
}

/// Ant-v4 with contact forces: 111 entries (the world body's 6 are 0), the contact cost charged,
/// and `info["reward_ctrl"]` holding the contact cost as Ant-v4 does.
#[test]
fn ant_v4_with_contact_forces() {
    for physics in Physics::ALL {
        let mut env = TaskEnv::on(AntV4 { base: Ant::new(AntConfig::default()), use_contact_forces: true }, physics).unwrap();
        let mut v5 = TaskEnv::on(Ant::new(AntConfig::default()), physics).unwrap();
        env.reset(Some(2)).unwrap();
        v5.reset(Some(2)).unwrap();
        let a = vec![0.3; 8];
        for _ in 0..20 {
            let (s4, s5) = (env.step(&a).unwrap(), v5.step(&a).unwrap());
            assert_eq!(s4.obs.len(), 111);
            assert!(s4.obs[27..33].iter().all(|&x| x == 0.0));
            assert_eq!(&s4.obs[33..], &s5.obs[27..], "the 13 bodies' clipped forces are v5's");
            assert_eq!(s4.info["reward_ctrl"], s5.info["reward_contact"]);
            let expected = s5.reward - s5.info["reward_survive"] + 1.0;
            assert!((s4.reward - expected).abs() <= 1e-12, "{} vs {expected}", s4.reward);
        }
    }
}
