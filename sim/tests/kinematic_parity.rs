//! Kinematic parity with MuJoCo: at every recorded state of `tests/golden/<task>.json`, body
//! positions, orientations, centres of mass, subtree centres of mass, `cinert`, `cvel`, sites and
//! `qfrc_actuator` equal MuJoCo's (`mj_forward` at that state) within f32 rounding, and
//! `qpos`/`qvel` read back what was set. Regenerate the data: `python scripts/mujoco_reference.py`.

mod common;

use common::*;
use sim::model::Model;
use sim::physics::{PhysicsSettings, World};
use sim::TaskId;

/// The state is f32 (Rapier's precision): errors relative to `1 + max |value|`, hinge angles
/// reaching ~50 rad in the pendulum's random rollouts.
const TOL: f64 = 2e-5;

fn rel(mine: &[f64], theirs: &[f64]) -> f64 {
    max_abs_diff(mine, theirs) / (1.0 + theirs.iter().fold(0.0f64, |a, b| a.max(b.abs())))
}

fn check(task: TaskId) {
    let g = golden(task);
    let mut world = World::new(Model::builtin(task).unwrap(), PhysicsSettings::default()).unwrap();
    let mut worst: Vec<(&str, f64)> = vec![("qpos", 0.0), ("qvel", 0.0), ("xpos", 0.0), ("xquat", 0.0), ("xipos", 0.0), ("subtree_com", 0.0), ("cinert", 0.0), ("cvel", 0.0), ("site_xpos", 0.0), ("qfrc_actuator", 0.0)];
    for s in &g.states {
        world.set_state(&s.qpos, &s.qvel).unwrap();
        world.set_ctrl(&s.action).unwrap();
        let mut qn = s.qpos.clone();
        if world.nq() != world.nv() {
            let n = (qn[3] * qn[3] + qn[4] * qn[4] + qn[5] * qn[5] + qn[6] * qn[6]).sqrt();
            for q in &mut qn[3..7] {
                *q /= n;
            }
        }
        let quat_sign = |mine: Vec<f64>, theirs: &[f64]| -> Vec<f64> {
            // q and −q are the same rotation.
            mine.chunks(4).zip(theirs.chunks(4)).flat_map(|(a, b)| {
                let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
                a.iter().map(move |x| if dot < 0.0 { -x } else { *x }).collect::<Vec<_>>()
            }).collect()
        };
        let mut qpos = world.qpos();
        if world.nq() != world.nv() {
            let fixed = quat_sign(qpos[3..7].to_vec(), &qn[3..7]);
            qpos[3..7].copy_from_slice(&fixed);
        }
        let errors = [
            rel(&qpos, &qn),
            rel(&world.qvel(), &s.qvel),
            max_abs_diff(&flat(&world.xpos()), &s.xpos),
            max_abs_diff(&quat_sign(flat(&world.xquat()), &s.xquat), &s.xquat),
            max_abs_diff(&flat(&world.xipos()), &s.xipos),
            max_abs_diff(&flat(&world.subtree_com()), &s.subtree_com),
            rel(&flat(&world.cinert()), &s.cinert),
            rel(&flat(&world.cvel()), &s.cvel),
            max_abs_diff(&flat(&world.site_xpos()), &s.site_xpos),
            max_abs_diff(&world.qfrc_actuator(), &s.qfrc_actuator),
        ];
        for (w, e) in worst.iter_mut().zip(errors) {
            w.1 = w.1.max(e);
        }
    }
    println!("{}: worst errors over {} states: {worst:?}", task.name(), g.states.len());
    for (name, e) in worst {
        assert!(e < TOL, "{}: {name} differs from MuJoCo by {e} (tolerance {TOL})", task.name());
    }
}

#[test]
fn hopper() {
    check(TaskId::Hopper);
}
#[test]
fn walker2d() {
    check(TaskId::Walker2d);
}
#[test]
fn half_cheetah() {
    check(TaskId::HalfCheetah);
}
#[test]
fn ant() {
    check(TaskId::Ant);
}
#[test]
fn humanoid() {
    check(TaskId::Humanoid);
}
#[test]
fn inverted_double_pendulum() {
    check(TaskId::InvertedDoublePendulum);
}
