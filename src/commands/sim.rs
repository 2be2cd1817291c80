//! `d2pc sim --env <task>`: the simulator over JSON Lines on standard input and output.
//!
//! Each request `{"qpos": [...], "qvel": [...], "action": [...]}` is answered by one line
//! `{"qpos": [...], "qvel": [...]}`, in order, flushed at once. With `qpos` and `qvel` the whole
//! state is set (solver warm start and contact caches cleared); with `action` one control step is
//! taken from there (or from the current state when no state is given). A line that is not valid
//! JSON, or has wrong lengths or non-finite numbers, is reported on standard error with its line
//! number, and the command exits with an error: nothing is skipped or answered out of order.

use anyhow::{anyhow, bail, Context, Result};
use serde::Deserialize;
use sim::model::Model;
use sim::physics::World;
use sim::TaskId;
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
    let task = TaskId::parse(env)?;
    let mut world = World::for_model(Model::builtin(task)?)?;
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
            (Some(q), Some(v)) => world.set_state(q, v).map_err(|e| anyhow!("line {n}: {e}"))?,
            (None, None) => {}
            _ => bail!("line {n}: give both `qpos` and `qvel`, or neither"),
        }
        if let Some(a) = &request.action {
            world.set_ctrl(a).map_err(|e| anyhow!("line {n}: action {e}"))?;
            world.control_step().map_err(|e| anyhow!("line {n}: {e}"))?;
        }
        let answer = serde_json::json!({ "qpos": world.qpos(), "qvel": world.qvel() });
        writeln!(out, "{answer}")?;
        out.flush()?;
    }
    Ok(())
}
