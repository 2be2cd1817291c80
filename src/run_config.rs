//! A run's settings: one TOML file holding every effective setting, so a run can be repeated.

use anyhow::{anyhow, bail, Context, Result};
use learn::algos::{AlgoConfig, AlgoId};
use serde::{Deserialize, Serialize};
use sim::TaskSpec;

/// Everything that determines a training run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// Task short name.
    pub env: String,
    /// Random seed of the run (networks, exploration, environment resets).
    pub seed: u64,
    /// Environment steps in total (default: 1 000 000).
    pub steps: u64,
    /// Initial steps with uniform random actions in [−1, 1]^M, no updates (default: 25 000).
    pub warmup_steps: u64,
    /// Steps between evaluations (default: 5 000).
    pub eval_every: u64,
    /// Episodes per evaluation, deterministic policy, separately seeded environment (default: 10).
    pub eval_episodes: usize,
    /// Steps between checkpoints; a regular checkpoint also ends the current episode, a Ctrl-C one does not (default: 50 000).
    pub checkpoint_every: u64,
    /// Replay capacity (default: 1 000 000).
    pub buffer_capacity: usize,
    /// Save the replay buffer with checkpoints (default: true).
    pub buffer_checkpoint: bool,
    /// The algorithm and its hyperparameters.
    pub agent: AlgoConfig,
}

impl RunConfig {
    /// The paper's protocol (ALGORITHMS.md "Protocol") for `algo` on `env`.
    pub fn protocol(env: &str, algo: &str, seed: u64) -> Result<Self> {
        let spec = TaskSpec::parse(env)?;
        let task = spec.task;
        let algo = AlgoId::parse(algo)?;
        Ok(Self {
            env: spec.name(),
            seed,
            steps: 1_000_000,
            warmup_steps: 25_000,
            eval_every: 5_000,
            eval_episodes: 10,
            checkpoint_every: 50_000,
            buffer_capacity: learn::replay_buffer::DEFAULT_CAPACITY,
            buffer_checkpoint: true,
            agent: AlgoConfig::for_task(algo, task.name()),
        })
    }

    /// Applies `key=value` settings. A key is a path into the TOML (`seed`, `agent.policy_lr`,
    /// `agent.common.batch_size`); the agent's prefixes may be left out (`batch_size`). A key that
    /// does not exist is an error naming it.
    pub fn with_settings(self, settings: &[String]) -> Result<Self> {
        let mut doc = toml::Value::try_from(&self)?;
        for s in settings {
            let (key, value) = s.split_once('=').ok_or_else(|| anyhow!("setting `{s}` is not key=value"))?;
            let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {value}"))
                .map(|mut t| t.remove("v").expect("parsed"))
                .unwrap_or_else(|_| toml::Value::String(value.to_string()));
            // Short keys resolve into the agent's settings, whatever its nesting (DDPG, TD3-DQ and
            // D3PC-CA keep their base algorithm's settings under `td3` / `d3pc`).
            let candidates = ["", "agent.", "agent.common.", "agent.td3.", "agent.td3.common.", "agent.d3pc.", "agent.d3pc.common."].map(|p| format!("{p}{key}"));
            let path = candidates
                .iter()
                .find(|p| lookup(&doc, p).is_some())
                .ok_or_else(|| anyhow!("unknown setting `{key}` (see config.toml of a run for the valid keys)"))?;
            *lookup_mut(&mut doc, path).expect("found above") = value;
        }
        let cfg: RunConfig = doc.try_into().context("invalid settings")?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Checks the run settings.
    pub fn validate(&self) -> Result<()> {
        TaskSpec::parse(&self.env)?;
        if self.steps == 0 || self.eval_every == 0 || self.eval_episodes == 0 || self.checkpoint_every == 0 || self.buffer_capacity == 0 {
            bail!("steps, eval_every, eval_episodes, checkpoint_every and buffer_capacity must be positive");
        }
        self.agent.common().validate()?;
        Ok(())
    }

    /// Reads a run's `config.toml`.
    pub fn load(path: &std::path::Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
        let cfg: RunConfig = toml::from_str(&text).with_context(|| format!("{}: invalid run configuration", path.display()))?;
        cfg.validate()?;
        Ok(cfg)
    }
}

fn lookup<'a>(doc: &'a toml::Value, path: &str) -> Option<&'a toml::Value> {
    path.split('.').try_fold(doc, |v, k| v.get(k))
}

fn lookup_mut<'a>(doc: &'a mut toml::Value, path: &str) -> Option<&'a mut toml::Value> {
    path.split('.').try_fold(doc, |v, k| v.get_mut(k))
}
