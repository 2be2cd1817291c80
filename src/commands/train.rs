//! `d2pc train`: a training run in its own folder, or the continuation of one.

use crate::run_config::RunConfig;
use crate::trainer::{check_fresh_dir, Trainer, STOP};
use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;

/// Options of `d2pc train`.
#[derive(Args)]
pub struct TrainArgs {
    /// Task: hopper, walker2d, half_cheetah, ant, humanoid, inverted_double_pendulum (or a Gymnasium id; `Hopper-v4` etc. give v4's semantics).
    #[arg(long, required_unless_present = "resume")]
    pub env: Option<String>,
    /// Algorithm: sd2pc, d3pc, qpc, d3pc_ca, td3_dq, sac, td3, ddpg.
    #[arg(long, required_unless_present = "resume")]
    pub algo: Option<String>,
    /// Environment steps.
    #[arg(long, default_value_t = 1_000_000)]
    pub steps: u64,
    /// Run seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Folder under which the run's folder `<env>-<algo>-seed<k>-<timestamp>` is made.
    #[arg(long, default_value = "runs")]
    pub out: PathBuf,
    /// The run's folder exactly (instead of a generated name under --out).
    #[arg(long)]
    pub run_dir: Option<PathBuf>,
    /// A TOML file of settings (as a run's config.toml), applied before --set.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Settings `key=value` (for example agent.policy_lr=3e-4, batch_size=128); repeatable.
    #[arg(long = "set")]
    pub set: Vec<String>,
    /// Steps of uniform random actions before learning starts.
    #[arg(long, default_value_t = 25_000)]
    pub warmup_steps: u64,
    /// Steps between evaluations.
    #[arg(long, default_value_t = 5_000)]
    pub eval_every: u64,
    /// Episodes per evaluation.
    #[arg(long, default_value_t = 10)]
    pub eval_episodes: usize,
    /// Steps between checkpoints (a regular checkpoint also ends the current episode; Ctrl-C's does not).
    #[arg(long, default_value_t = 50_000)]
    pub checkpoint_every: u64,
    /// Do not save the replay buffer in checkpoints.
    #[arg(long)]
    pub no_buffer_checkpoint: bool,
    /// Continue the run in this folder from its last checkpoint.
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// Overwrite an existing run folder.
    #[arg(long)]
    pub force: bool,
}

/// Runs `d2pc train`.
pub fn run(args: TrainArgs) -> Result<()> {
    ctrlc::set_handler(|| STOP.store(true, std::sync::atomic::Ordering::SeqCst)).context("cannot install the Ctrl-C handler")?;
    let mut trainer = if let Some(dir) = &args.resume {
        Trainer::resume(dir)?
    } else {
        let (env, algo) = (args.env.as_deref().expect("clap"), args.algo.as_deref().expect("clap"));
        let mut cfg = RunConfig::protocol(env, algo, args.seed)?;
        cfg.steps = args.steps;
        cfg.warmup_steps = args.warmup_steps;
        cfg.eval_every = args.eval_every;
        cfg.eval_episodes = args.eval_episodes;
        cfg.checkpoint_every = args.checkpoint_every;
        cfg.buffer_checkpoint = !args.no_buffer_checkpoint;
        if let Some(path) = &args.config {
            let file = RunConfig::load(path)?;
            cfg = RunConfig { seed: cfg.seed, ..file };
        }
        let cfg = cfg.with_settings(&args.set)?;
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
