//! `d2pc sim --env <task>`: the simulator over JSON Lines on standard input and output.
//!
//! Each request `{"qpos": [...], "qvel": [...], "action": [...]}` is answered by one line
//! `{"qpos": [...], "qvel": [...], "obs": [...]}` (plus `reward`, `terminated` and `info` when an
//! action was applied), in order, flushed at once. An answer without an action reports the
//! observation at the given state: its contact-force entries (Ant, Humanoid) are those of the last
//! physics step, zero right after a state is set, and the Humanoid's actuator forces are those of the
//! last action. With `qpos` and `qvel` the whole
//! state is set (solver warm start and contact caches cleared); with `action` one control step is
//! taken from there (or from the current state when no state is given). A line that is not valid
//! JSON, or has wrong lengths or non-finite numbers, is reported on standard error with its line
//! number, and the command exits with an error: nothing is skipped or answered out of order.

use anyhow::{anyhow, bail, Context, Result};
use serde::Deserialize;
use sim::TaskSpec;
use std::io::{BufRead, Write};

/// One request line.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Request {
    qpos: Option<Vec<f64>>,
    qvel: Option<Vec<f64>>,
    action: Option<Vec<f64>>,
}

/// Runs the loop until standard input closes.
pub fn run(env: &str) -> Result<()> {
    let spec = TaskSpec::parse(env)?;
    let mut env = sim::tasks::make_task(spec, sim::Physics::default())?;
    let stdin = std::io::stdin();
    let mut out = std::io::stdout().lock();
    for (i, line) in stdin.lock().lines().enumerate() {
        let n = i + 1;
        let line = line.with_context(|| format!("line {n}: cannot read standard input"))?;
        if line.trim().is_empty() {
            bail!("line {n}: empty line, expected a JSON object");
        }
        let request: Request = serde_json::from_str(&line).map_err(|e| anyhow!("line {n}: invalid request: {e}"))?;
        match (&request.qpos, &request.qvel) {
            (Some(q), Some(v)) => env.world_mut().set_state(q, v).map_err(|e| anyhow!("line {n}: {e}"))?,
            (None, None) => {}
            _ => bail!("line {n}: give both `qpos` and `qvel`, or neither"),
        }
        let answer = match &request.action {
            Some(a) => {
                let step = env.step(a).map_err(|e| anyhow!("line {n}: {e}"))?;
                let w = env.world();
                serde_json::json!({ "qpos": w.qpos(), "qvel": w.qvel(), "obs": step.obs, "reward": step.reward, "terminated": step.terminated, "info": step.info })
            }
            None => {
                let w = env.world();
                serde_json::json!({ "qpos": w.qpos(), "qvel": w.qvel(), "obs": env.observe() })
            }
        };
        writeln!(out, "{answer}")?;
        out.flush()?;
    }
    Ok(())
}
