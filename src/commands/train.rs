//! `d2pc train`: a training run in its own folder, or the continuation of one; every setting is
//! checked before anything is created, and the run ends with a summary of where its results are.

use crate::progress::{self, Eta};
use crate::run_config::RunConfig;
use crate::run_dir;
use crate::trainer::{Evaluation, Outcome, Report, Trainer, STOP};
use anyhow::{bail, Context, Result};
use clap::Args;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Exit status of a run stopped by Ctrl-C (128 + SIGINT, as shells report it).
pub const INTERRUPTED_EXIT: i32 = 130;

/// A whole number for a count option, with a message that says what is expected (clap would call
/// `-5` an unexpected argument).
fn whole_number(s: &str) -> Result<u64, String> {
    s.parse().map_err(|_| format!("`{s}` is not a whole number ≥ 0"))
}

/// Options of `d2pc train`. Settings are taken in this order, each overriding the one before:
/// the paper's protocol, the `--config` file, the options given here, `--set`.
#[derive(Args)]
pub struct TrainArgs {
    #[arg(long, help = concat!(crate::cli::task_help!(), " Required unless --config names it."), value_parser = crate::cli::TaskSpecParser)]
    #[arg(required_unless_present_any = ["resume", "config"])]
    pub env: Option<sim::TaskSpec>,
    /// Algorithm. Required unless --config names it.
    #[arg(long, required_unless_present_any = ["resume", "config"])]
    pub algo: Option<learn::algos::AlgoId>,
    /// Physics backend [default: native, or the --config file's].
    #[arg(long)]
    pub physics: Option<sim::Physics>,
    /// Environment steps [default: 1000000, or the --config file's].
    #[arg(long, value_parser = whole_number, allow_negative_numbers = true)]
    pub steps: Option<u64>,
    /// Run seed [default: 0, or the --config file's].
    #[arg(long, value_parser = whole_number, allow_negative_numbers = true)]
    pub seed: Option<u64>,
    /// Folder under which the run's folder `<env>-<algo>-seed<k>-<timestamp>` is made (`-2`, … added if that name is taken).
    #[arg(long, default_value = "runs")]
    pub out: PathBuf,
    /// The run's folder exactly (instead of a generated name under --out).
    #[arg(long)]
    pub run_dir: Option<PathBuf>,
    /// A TOML file of settings (as a run's config.toml): every setting of the run, before the options given here and --set.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Settings `key=value` (for example agent.policy_lr=3e-4, batch_size=128); repeatable; applied last. Every key of --print-config is accepted.
    #[arg(long = "set")]
    pub set: Vec<String>,
    /// Steps of uniform random actions before learning starts, fewer than --steps [default: 25000, or the --config file's].
    #[arg(long, value_parser = whole_number, allow_negative_numbers = true)]
    pub warmup_steps: Option<u64>,
    /// Steps between evaluations [default: 5000, or the --config file's].
    #[arg(long, value_parser = whole_number, allow_negative_numbers = true)]
    pub eval_every: Option<u64>,
    /// Episodes per evaluation [default: 10, or the --config file's].
    #[arg(long, value_parser = whole_number, allow_negative_numbers = true)]
    pub eval_episodes: Option<u64>,
    /// Steps between the checkpoints that also end the current episode; more come in between, at most a tenth of the run and 10 minutes apart [default: 50000, or the --config file's].
    #[arg(long, value_parser = whole_number, allow_negative_numbers = true)]
    pub checkpoint_every: Option<u64>,
    /// Do not save the replay buffer in checkpoints.
    #[arg(long)]
    pub no_buffer_checkpoint: bool,
    /// Print every setting of the run (key, value, meaning) and exit; nothing is created.
    #[arg(long)]
    pub print_config: bool,
    /// Continue the run in this folder from its last checkpoint, with the settings in its config.toml.
    #[arg(long, conflicts_with_all = ["env", "algo", "physics", "steps", "seed", "out", "run_dir", "config", "set", "warmup_steps", "eval_every", "eval_episodes", "checkpoint_every", "no_buffer_checkpoint", "force"])]
    pub resume: Option<PathBuf>,
    /// Overwrite an existing run folder.
    #[arg(long)]
    pub force: bool,
}

impl TrainArgs {
    /// The run's settings: the protocol, then the --config file, then the options, then --set;
    /// all checked.
    fn run_config(&self) -> Result<RunConfig> {
        let mut cfg = match &self.config {
            Some(path) => {
                let file = RunConfig::load(path)?;
                if let Some(env) = self.env.filter(|e| *e != file.env.0) {
                    bail!("--env {} contradicts {}, which sets env = \"{}\"", env.name(), path.display(), file.env.0.name());
                }
                if let Some(algo) = self.algo.filter(|a| *a != file.agent.algo()) {
                    bail!("--algo {} contradicts {}, whose agent is {}", algo.name(), path.display(), file.agent.algo().name());
                }
                file
            }
            None => RunConfig::protocol(self.env.expect("clap"), self.algo.expect("clap"), 0),
        };
        cfg.physics = self.physics.map_or(cfg.physics, crate::run_config::Backend);
        cfg.seed = self.seed.unwrap_or(cfg.seed);
        cfg.steps = self.steps.unwrap_or(cfg.steps);
        cfg.warmup_steps = self.warmup_steps.unwrap_or(cfg.warmup_steps);
        cfg.eval_every = self.eval_every.unwrap_or(cfg.eval_every);
        cfg.eval_episodes = self.eval_episodes.map_or(cfg.eval_episodes, |n| n as usize);
        cfg.checkpoint_every = self.checkpoint_every.unwrap_or(cfg.checkpoint_every);
        cfg.buffer_checkpoint &= !self.no_buffer_checkpoint;
        cfg.with_settings(&self.set)
    }
}

/// Runs `d2pc train`.
pub fn run(args: TrainArgs) -> Result<()> {
    let mut trainer = if let Some(dir) = &args.resume {
        if args.print_config {
            print!("{}", run_dir::config(dir)?.describe_all()?);
            return Ok(());
        }
        // A folder that is no run, or a checkpoint of an older layout, is refused before the
        // writability probe touches the folder.
        crate::checkpoint::Checkpoint::current(run_dir::existing(dir)?)?;
        run_dir::check_writable(dir)?;
        Trainer::resume(dir)?
    } else {
        // Everything is checked, and the environment and agent built, before a folder exists.
        let cfg = args.run_config()?;
        if args.print_config {
            print!("{}", cfg.describe_all()?);
            return Ok(());
        }
        let mut trainer = Trainer::new(cfg.clone(), Path::new(""))?;
        let dir = match &args.run_dir {
            Some(dir) => {
                run_dir::create_at(dir, &cfg, args.force)?;
                dir.clone()
            }
            None => run_dir::create_named(&args.out, &format!("{}-{}-seed{}", cfg.env.0.name(), cfg.agent.algo().name(), cfg.seed), &cfg)?,
        };
        run_dir::check_writable(&dir)?;
        trainer.set_dir(&dir);
        trainer
    };
    ctrlc::set_handler(|| STOP.store(true, std::sync::atomic::Ordering::SeqCst)).context("cannot install the Ctrl-C handler")?;
    let dir = trainer.dir().to_path_buf();
    eprintln!("run folder: {}", dir.display());
    let mut console = Console::new(&trainer);
    let outcome = trainer.run(&mut console);
    console.finish();
    match outcome? {
        Outcome::Finished(e) => {
            let cfg = trainer.config();
            eprintln!(
                "finished: {} steps in {}\nfinal evaluation (step {}): {} ± {} over {} episodes\nrun folder: {}\nevaluate it: d2pc eval {}\nplot it:     d2pc plot {}",
                e.step,
                progress::duration(console.started.elapsed().as_secs_f64()),
                e.step,
                progress::value(e.mean),
                progress::value(e.std),
                cfg.eval_episodes,
                dir.display(),
                dir.display(),
                dir.display()
            );
            Ok(())
        }
        Outcome::Interrupted(step) => {
            eprintln!("interrupted: checkpoint written at step {step}\nresume with: d2pc train --resume {}", dir.display());
            std::process::exit(INTERRUPTED_EXIT);
        }
    }
}

/// The run's progress on standard error: a bar on a terminal, a line per evaluation otherwise.
struct Console {
    bar: Option<indicatif::ProgressBar>,
    eta: Eta,
    started: Instant,
    total: u64,
    last_eval: Option<(f64, f64)>,
    eval_secs: f64,
}

impl Console {
    fn new(trainer: &Trainer) -> Self {
        use std::io::IsTerminal;
        let cfg = trainer.config();
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = indicatif::ProgressBar::new(cfg.steps);
            bar.set_style(indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} steps  {msg}").expect("valid template"));
            bar.set_position(trainer.step());
            bar
        });
        let eta = Eta::new(cfg.warmup_steps, cfg.steps, cfg.eval_every, trainer.step(), 0.0);
        Self { bar, eta, started: Instant::now(), total: cfg.steps, last_eval: None, eval_secs: 0.0 }
    }

    /// Steps per second and time left, as far as they are known.
    fn status(&self) -> String {
        let rate = self.eta.rate().map_or("–".to_string(), progress::rate);
        let eta = self.eta.remaining().map_or("after the warm-up".to_string(), progress::duration);
        format!("{rate} steps/s  ETA {eta}")
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

impl Report for Console {
    fn progress(&mut self, step: u64) {
        self.eta.observe(step, self.started.elapsed().as_secs_f64(), std::mem::take(&mut self.eval_secs));
        if let Some(bar) = &self.bar {
            bar.set_position(step);
            let eval = self.last_eval.map_or("none yet".to_string(), |(m, s)| format!("{} ± {}", progress::value(m), progress::value(s)));
            bar.set_message(format!("{}  eval {eval}", self.status()));
        }
    }

    fn evaluation(&mut self, e: &Evaluation) {
        self.last_eval = Some((e.mean, e.std));
        self.eval_secs += e.secs;
        let line = format!(
            "step {:>8}/{}  episode return {}  eval {} ± {}  ({})",
            e.step,
            self.total,
            progress::value(e.episode_return),
            progress::value(e.mean),
            progress::value(e.std),
            self.status()
        );
        match &self.bar {
            Some(bar) => bar.println(line),
            None => eprintln!("{line}"),
        }
    }
}
