//! Golden data written by `scripts/mujoco_reference.py` (regenerate: `python scripts/mujoco_reference.py`).
#![allow(dead_code)]

use serde::Deserialize;
use sim::TaskId;

/// One task's golden file.
#[derive(Deserialize)]
pub struct Golden {
    pub model: GoldenModel,
    pub states: Vec<GoldenState>,
    pub env_steps: Vec<GoldenEnvStep>,
}

/// One step of Gymnasium's task, with the reference values recomputed at the recorded states.
#[derive(Deserialize)]
pub struct GoldenEnvStep {
    pub seed: u64,
    pub t: usize,
    pub qpos_before: Vec<f64>,
    pub qvel_before: Vec<f64>,
    pub action: Vec<f64>,
    pub qpos: Vec<f64>,
    pub qvel: Vec<f64>,
    pub returned_obs: Vec<f64>,
    pub returned_reward: f64,
    pub obs: Vec<f64>,
    pub reward: f64,
    pub unhealthy: bool,
    pub info: std::collections::BTreeMap<String, f64>,
}

#[derive(Deserialize)]
pub struct GoldenModel {
    pub nq: usize,
    pub nv: usize,
    pub nu: usize,
    pub timestep: f64,
    pub frame_skip: usize,
    pub bodies: Vec<GoldenBody>,
    pub joints: Vec<GoldenJoint>,
    pub actuators: Vec<GoldenActuator>,
}

#[derive(Deserialize)]
pub struct GoldenBody {
    pub name: String,
    pub parent: usize,
    pub mass: f64,
    pub ipos: Vec<f64>,
    pub inertia: Vec<f64>,
}

#[derive(Deserialize)]
pub struct GoldenJoint {
    pub name: String,
    #[serde(rename = "type")]
    pub kind: u32,
    pub body: usize,
    pub axis: Vec<f64>,
    pub pos: Vec<f64>,
    pub limited: bool,
    pub range: Vec<f64>,
    pub damping: f64,
    pub armature: f64,
    pub stiffness: f64,
    pub qpos0: Vec<f64>,
}

#[derive(Deserialize)]
pub struct GoldenActuator {
    pub joint: String,
    pub gear: f64,
    pub ctrlrange: Vec<f64>,
}

#[derive(Deserialize)]
pub struct GoldenState {
    pub seed: u64,
    pub t: usize,
    pub qpos: Vec<f64>,
    pub qvel: Vec<f64>,
    pub action: Vec<f64>,
    pub xpos: Vec<f64>,
    pub xquat: Vec<f64>,
    pub xipos: Vec<f64>,
    pub subtree_com: Vec<f64>,
    pub cinert: Vec<f64>,
    pub cvel: Vec<f64>,
    pub site_xpos: Vec<f64>,
    pub qfrc_actuator: Vec<f64>,
    pub next_qpos: Vec<f64>,
    pub next_qvel: Vec<f64>,
}

/// Loads `tests/golden/<task>.json`.
pub fn golden(task: TaskId) -> Golden {
    let path = format!("{}/../tests/golden/{}.json", env!("CARGO_MANIFEST_DIR"), task.name());
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Flattens per-body arrays.
pub fn flat<const N: usize>(v: &[[f64; N]]) -> Vec<f64> {
    v.iter().flatten().copied().collect()
}

/// Largest absolute difference.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "length mismatch");
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}
