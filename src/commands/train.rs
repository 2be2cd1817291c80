//! `d2pc train`: a training run in its own folder, or the continuation of one.

use crate::run_config::RunConfig;
use crate::trainer::{check_fresh_dir, Trainer, STOP};
use anyhow::{bail, Context, Result};
use clap::Args;
use std::path::PathBuf;

/// Options of `d2pc train`. Settings are taken in this order, each overriding the one before:
/// the paper's protocol, the `--config` file, the options given here, `--set`.
#[derive(Args)]
pub struct TrainArgs {
    /// Task: hopper, walker2d, half_cheetah, ant, humanoid, inverted_double_pendulum (or a Gymnasium id; `Hopper-v4` etc. give v4's semantics). Required unless --config names it.
    #[arg(long, required_unless_present_any = ["resume", "config"])]
    pub env: Option<String>,
    /// Algorithm: sd2pc, d3pc, qpc, d3pc_ca, td3_dq, sac, td3, ddpg. Required unless --config names it.
    #[arg(long, required_unless_present_any = ["resume", "config"])]
    pub algo: Option<String>,
    /// Environment steps [default: 1000000, or the --config file's].
    #[arg(long)]
    pub steps: Option<u64>,
    /// Run seed [default: 0, or the --config file's].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Folder under which the run's folder `<env>-<algo>-seed<k>-<timestamp>` is made.
    #[arg(long, default_value = "runs")]
    pub out: PathBuf,
    /// The run's folder exactly (instead of a generated name under --out).
    #[arg(long)]
    pub run_dir: Option<PathBuf>,
    /// A TOML file of settings (as a run's config.toml): every setting of the run, before the options given here and --set.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Settings `key=value` (for example agent.policy_lr=3e-4, batch_size=128); repeatable; applied last.
    #[arg(long = "set")]
    pub set: Vec<String>,
    /// Steps of uniform random actions before learning starts [default: 25000, or the --config file's].
    #[arg(long)]
    pub warmup_steps: Option<u64>,
    /// Steps between evaluations [default: 5000, or the --config file's].
    #[arg(long)]
    pub eval_every: Option<u64>,
    /// Episodes per evaluation [default: 10, or the --config file's].
    #[arg(long)]
    pub eval_episodes: Option<usize>,
    /// Steps between checkpoints; a regular checkpoint also ends the current episode, Ctrl-C's does not [default: 50000, or the --config file's].
    #[arg(long)]
    pub checkpoint_every: Option<u64>,
    /// Do not save the replay buffer in checkpoints.
    #[arg(long)]
    pub no_buffer_checkpoint: bool,
    /// Continue the run in this folder from its last checkpoint, with the settings in its config.toml.
    #[arg(long, conflicts_with_all = ["env", "algo", "steps", "seed", "out", "run_dir", "config", "set", "warmup_steps", "eval_every", "eval_episodes", "checkpoint_every", "no_buffer_checkpoint", "force"])]
    pub resume: Option<PathBuf>,
    /// Overwrite an existing run folder.
    #[arg(long)]
    pub force: bool,
}

impl TrainArgs {
    /// The run's settings: the protocol, then the --config file, then the options, then --set.
    fn run_config(&self) -> Result<RunConfig> {
        let mut cfg = match &self.config {
            Some(path) => {
                let file = RunConfig::load(path)?;
                if let Some(env) = &self.env {
                    let name = sim::TaskSpec::parse(env)?.name();
                    if name != file.env {
                        bail!("--env {env} contradicts {}, which sets env = \"{}\"", path.display(), file.env);
                    }
                }
                if let Some(algo) = &self.algo {
                    let id = learn::algos::AlgoId::parse(algo)?;
                    if id != file.agent.algo() {
                        bail!("--algo {algo} contradicts {}, whose agent is {}", path.display(), file.agent.algo().name());
                    }
                }
                file
            }
            None => RunConfig::protocol(self.env.as_deref().expect("clap"), self.algo.as_deref().expect("clap"), 0)?,
        };
        cfg.seed = self.seed.unwrap_or(cfg.seed);
        cfg.steps = self.steps.unwrap_or(cfg.steps);
        cfg.warmup_steps = self.warmup_steps.unwrap_or(cfg.warmup_steps);
        cfg.eval_every = self.eval_every.unwrap_or(cfg.eval_every);
        cfg.eval_episodes = self.eval_episodes.unwrap_or(cfg.eval_episodes);
        cfg.checkpoint_every = self.checkpoint_every.unwrap_or(cfg.checkpoint_every);
        cfg.buffer_checkpoint &= !self.no_buffer_checkpoint;
        cfg.with_settings(&self.set)
    }
}

/// Runs `d2pc train`.
pub fn run(args: TrainArgs) -> Result<()> {
    ctrlc::set_handler(|| STOP.store(true, std::sync::atomic::Ordering::SeqCst)).context("cannot install the Ctrl-C handler")?;
    let mut trainer = if let Some(dir) = &args.resume {
        Trainer::resume(dir)?
    } else {
        let cfg = args.run_config()?;
        let dir = args.run_dir.clone().unwrap_or_else(|| {
            let stamp = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
            args.out.join(format!("{}-{}-seed{}-{stamp}", cfg.env, cfg.agent.algo().name(), cfg.seed))
        });
        check_fresh_dir(&dir, args.force)?;
        std::fs::write(dir.join("config.toml"), toml::to_string(&cfg)?)?;
        Trainer::new(cfg, &dir)?
    };
    eprintln!("run folder: {}", trainer.dir().display());
    use std::io::IsTerminal;
    if std::io::stderr().is_terminal() {
        // A progress bar on a terminal: steps, rate, time left, last evaluation.
        let bar = indicatif::ProgressBar::new(0);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} steps  {per_sec}  ETA {eta}  {msg}")
                .expect("valid template"),
        );
        let result = trainer.run(&mut |line| bar.println(line), &mut |step, total, eval| {
            bar.set_length(total);
            bar.set_position(step);
            bar.set_message(format!("eval {eval:.1}"));
        });
        bar.finish();
        result
    } else {
        trainer.run(&mut |line| eprintln!("{line}"), &mut |_, _, _| {})
    }
}
