//! Golden data written by `scripts/mujoco_reference.py` (regenerate: `python scripts/mujoco_reference.py`).
//!
//! The loaders deny unknown fields, so every key the script records is loaded here, and
//! `tests/golden_fields.rs` checks that every loaded field is read by some test. Each test file
//! reads its own share of this module, and rustc's dead-code lint judges one test binary at a
//! time, so the test files declare it with `#[allow(dead_code)]`.

pub mod envs;

use serde::Deserialize;
use sim::physics::native::RowInfo;
use sim::physics::NativeWorld;
use sim::TaskId;

/// One task's golden file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Golden {
    /// The script and the versions that wrote it (`scripts/mujoco_reference.py (mujoco …, gymnasium …)`).
    pub generator: String,
    /// The task's name (`TaskId::name`).
    pub task: String,
    pub model: GoldenModel,
    pub states: Vec<GoldenState>,
    pub env_steps: Vec<GoldenEnvStep>,
    pub episodes: Vec<GoldenEpisode>,
    pub saturated: GoldenSaturated,
}

/// Episodes of Gymnasium's task from the reset of one seed.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoldenEpisode {
    pub seed: u64,
    pub reset_qpos: Vec<f64>,
    pub reset_qvel: Vec<f64>,
    pub reset_obs: Vec<f64>,
    /// The zero-action episode (termination on).
    pub zero_length: usize,
    pub zero_return: f64,
    /// A random-action rollout: per-step rewards with termination off where the task allows it.
    pub random_actions: Vec<Vec<f64>>,
    pub random_rewards: Vec<f64>,
    /// The length of the terminating task's episode under those actions.
    pub random_length: usize,
    /// MuJoCo against itself with qpos moved by 1e-15: steps the per-step rewards stay within
    /// 1e-6, and the return of that rollout.
    pub chaos_horizon: usize,
    pub chaos_return: f64,
}

/// The lowest point of any floor-colliding geom (m) under 10 000 steps of saturated actions:
/// from the seed-0 reset state and from it moved by 1e-15, five runs each, 25 where the five
/// spread (the pattern is chaotic).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoldenSaturated {
    pub plus: Option<Vec<f64>>,
    pub minus: Option<Vec<f64>>,
    pub alternating: Option<Vec<f64>>,
}

/// One contact of MuJoCo's `d.contact`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoldenContact {
    pub geom: [usize; 2],
    pub dist: f64,
    pub pos: Vec<f64>,
    pub frame: Vec<f64>,
    pub includemargin: f64,
    pub dim: usize,
}

/// MuJoCo's constraint rows (`efc_*`), in its order.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoldenEfc {
    /// `"frictionloss"`, `"limit"` or `"contact"`.
    pub kind: Vec<String>,
    /// The dense Jacobian, `nefc × nv` row-major.
    pub jac: Vec<f64>,
    pub pos: Vec<f64>,
    pub r: Vec<f64>,
    pub aref: Vec<f64>,
    pub force: Vec<f64>,
}

/// Constraint rows by type.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoldenRows {
    pub frictionloss: usize,
    pub limit: usize,
    pub contact: usize,
}

/// One step of Gymnasium's task, with the reference values recomputed at the recorded states.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoldenEnvStep {
    pub returned_terminated: bool,
    /// Gymnasium's `info` of the step (scalars, or lists for Humanoid's tendons).
    pub returned_info: std::collections::BTreeMap<String, serde_json::Value>,
    pub seed: u64,
    pub t: usize,
    pub qpos_before: Vec<f64>,
    pub qvel_before: Vec<f64>,
    /// The `qacc_warmstart` Gymnasium's step started from.
    pub qacc_warmstart_before: Vec<f64>,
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
#[serde(deny_unknown_fields)]
pub struct GoldenModel {
    pub gravity: Vec<f64>,
    pub body_invweight0: Vec<f64>,
    pub dof_invweight0: Vec<f64>,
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
#[serde(deny_unknown_fields)]
pub struct GoldenBody {
    pub name: String,
    pub parent: usize,
    pub mass: f64,
    pub ipos: Vec<f64>,
    pub inertia: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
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
#[serde(deny_unknown_fields)]
pub struct GoldenActuator {
    pub joint: String,
    pub gear: f64,
    pub ctrlrange: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoldenState {
    pub seed: u64,
    pub t: usize,
    pub qpos: Vec<f64>,
    pub qvel: Vec<f64>,
    /// MuJoCo's `qacc_warmstart` at the state: where its next step's solves started.
    pub qacc_warmstart: Vec<f64>,
    pub action: Vec<f64>,
    pub xpos: Vec<f64>,
    pub xquat: Vec<f64>,
    pub xipos: Vec<f64>,
    pub subtree_com: Vec<f64>,
    pub cinert: Vec<f64>,
    pub cvel: Vec<f64>,
    pub site_xpos: Vec<f64>,
    pub qfrc_actuator: Vec<f64>,
    pub contacts: Vec<GoldenContact>,
    pub rows: GoldenRows,
    pub efc: GoldenEfc,
    pub qacc: Vec<f64>,
    pub qfrc_bias: Vec<f64>,
    pub qfrc_constraint: Vec<f64>,
    pub cfrc_ext: Vec<f64>,
    pub next_qpos: Vec<f64>,
    pub next_qvel: Vec<f64>,
}

/// Loads `tests/golden/<task>.json`.
pub fn golden(task: TaskId) -> Golden {
    let path = format!("{}/../tests/golden/{}.json", env!("CARGO_MANIFEST_DIR"), task.name());
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The golden data of a test-only model variant: its model facts and recorded states.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoldenStates {
    pub generator: String,
    pub task: String,
    pub model: GoldenModel,
    pub states: Vec<GoldenState>,
}

/// Loads `tests/golden/<name>.json` of a test-only model variant and its model from
/// `tests/golden/models/<name>.urdf` and `.toml` (written by `models/mjcf2urdf.py`).
pub fn golden_variant(name: &str) -> (GoldenStates, sim::model::Model) {
    let dir = format!("{}/../tests/golden", env!("CARGO_MANIFEST_DIR"));
    let path = format!("{dir}/{name}.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let golden = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    let model =
        sim::model::Model::from_files(format!("{dir}/models/{name}.urdf").as_ref(), format!("{dir}/models/{name}.toml").as_ref()).unwrap();
    (golden, model)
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

/// Euclidean norm.
pub fn norm(v: impl Iterator<Item = f64>) -> f64 {
    v.map(|x| x * x).sum::<f64>().sqrt()
}

/// The `p` quantile of `v` (sorted in place; NaN for no values).
pub fn quantile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * p).round() as usize]
}

/// One `#[test]` per task, each calling `$check(TaskId::…)`.
#[macro_export]
macro_rules! test_each_task {
    ($check:ident) => {
        #[test]
        fn hopper() {
            $check(sim::TaskId::Hopper);
        }
        #[test]
        fn walker2d() {
            $check(sim::TaskId::Walker2d);
        }
        #[test]
        fn half_cheetah() {
            $check(sim::TaskId::HalfCheetah);
        }
        #[test]
        fn ant() {
            $check(sim::TaskId::Ant);
        }
        #[test]
        fn humanoid() {
            $check(sim::TaskId::Humanoid);
        }
        #[test]
        fn inverted_double_pendulum() {
            $check(sim::TaskId::InvertedDoublePendulum);
        }
    };
}

/// `max |ours − theirs|` relative to the quantity's scale, `1 + max |theirs|`.
pub fn rel_error(ours: &[f64], theirs: &[f64]) -> f64 {
    max_abs_diff(ours, theirs) / (1.0 + theirs.iter().fold(0.0f64, |a, b| a.max(b.abs())))
}

/// The native world of `model` with its integrator set to Euler, for `cfrc_ext`. The backend
/// computes `cfrc_ext` as MuJoCo's `mj_step` leaves it (zero after `set_state`), from the
/// contacts, forces and `subtree_com` of the step's last forward pass; with Euler that pass is the
/// one at the start of the step, at the state set (RK4's last is its fourth stage), and the
/// integrator moves `qpos` and `qvel` alone. So after one Euler step, `cfrc_ext` is the state's
/// own, what `mj_rnePostConstraint` gives after `mj_forward` ([`euler_step_at`] checks it).
pub fn euler_world(model: &sim::model::Model) -> sim::physics::NativeWorld {
    let mut model = model.clone();
    model.companion.model.integrator = sim::model::Integrator::Euler;
    sim::physics::NativeWorld::new(&model).unwrap()
}

/// One Euler step of `stepped` from the recorded state `s` (named `at` in failures), checked to
/// have run its forward pass at that state: its forward state is `s`'s and its `qacc` is that of
/// `world`, set to the same state.
pub fn euler_step_at(stepped: &mut sim::physics::NativeWorld, world: &sim::physics::NativeWorld, s: &GoldenState, at: &str) {
    stepped.set_ctrl(&s.action);
    stepped.set_state(&s.qpos, &s.qvel, Some(&s.qacc_warmstart));
    stepped.step().unwrap_or_else(|e| panic!("{at}: {e}"));
    assert_eq!(stepped.forward_state(), (s.qpos.as_slice(), s.qvel.as_slice()), "{at}: the Euler step's forward pass is not at the state");
    assert_eq!(stepped.qacc(), world.qacc(), "{at}: the Euler step's forward pass differs from set_state's");
}

/// The rows' quantities compared with MuJoCo's `efc_*`, each as `max |ours − MuJoCo| / (1 + max
/// |MuJoCo|)` over a state's rows.
pub const ROW_QUANTITIES: [&str; 5] = ["Jacobian", "efc_pos", "efc_R", "efc_aref", "efc_force"];
/// Their guards, 10–100 times the worst measured over the six tasks and the friction-loss variants (Jacobian 2.1e-15, `efc_pos`
/// 1.1e-15, Ant and Humanoid; `efc_R` 7.9e-13, `efc_aref` 2.1e-13 and `efc_force` 8.4e-13,
/// HalfCheetah and Humanoid).
pub const ROW_TOL: [f64; 5] = [1e-13, 1e-13, 1e-11, 1e-11, 1e-11];

/// Our rows against MuJoCo's at one state, in MuJoCo's order: the same kinds, then the errors of
/// [`ROW_QUANTITIES`].
pub fn row_errors(world: &NativeWorld, s: &GoldenState, at: &str) -> [f64; 5] {
    let ours: Vec<_> = world.rows().collect();
    let kinds: Vec<&str> = ours.iter().map(|r| r.kind).collect();
    assert_eq!(kinds, s.efc.kind, "{at}: the rows' kinds, in order");
    let scaled = |ours: &[f64], theirs: &[f64]| max_abs_diff(ours, theirs) / (1.0 + theirs.iter().fold(0.0f64, |a, x| a.max(x.abs())));
    let column = |f: fn(&RowInfo) -> f64| ours.iter().map(f).collect::<Vec<f64>>();
    let jac: Vec<f64> = ours.iter().flat_map(|r| r.jac.iter().copied()).collect();
    [
        scaled(&jac, &s.efc.jac),
        scaled(&column(|r| r.pos), &s.efc.pos),
        scaled(&column(|r| r.r), &s.efc.r),
        scaled(&column(|r| r.aref), &s.efc.aref),
        scaled(&column(|r| r.force), &s.efc.force),
    ]
}
