//! `d2pc sweep`: the grid of ordinary runs (tasks × algorithms × seeds), as parallel processes
//! on this machine or as a Slurm job-array script; `d2pc plot` reads the result either way.

use anyhow::{bail, Context, Result};
use clap::Args;
use std::path::PathBuf;
use std::process::Command;

/// Options of `d2pc sweep`.
#[derive(Args)]
pub struct SweepArgs {
    #[arg(long, help = concat!(crate::cli::task_help!(), " Comma-separated."), value_parser = crate::cli::TaskSpecParser)]
    #[arg(value_delimiter = ',', required = true)]
    pub envs: Vec<sim::TaskSpec>,
    /// Algorithms, comma-separated.
    #[arg(long, value_delimiter = ',', required = true)]
    pub algos: Vec<learn::algos::AlgoId>,
    /// Seeds: a range `0-4` or a list `0,3,7`.
    #[arg(long, default_value = "0-4")]
    pub seeds: String,
    /// Runs at a time on this machine.
    #[arg(long, default_value_t = 2)]
    pub jobs: usize,
    /// Folder of the run folders (`<out>/<env>-<algo>-seed<k>`).
    #[arg(long, default_value = "runs")]
    pub out: PathBuf,
    /// Write a Slurm job-array script (`<out>/sweep.slurm`) instead of running.
    #[arg(long)]
    pub slurm: bool,
    /// Arguments passed to every `d2pc train` (after `--`), e.g. `-- --steps 100000`.
    #[arg(last = true)]
    pub train_args: Vec<String>,
}

fn parse_seeds(s: &str) -> Result<Vec<u64>> {
    if let Some((a, b)) = s.split_once('-') {
        let (a, b): (u64, u64) = (a.trim().parse().context("seed range start")?, b.trim().parse().context("seed range end")?);
        if a > b {
            bail!("seed range {s} is empty");
        }
        return Ok((a..=b).collect());
    }
    s.split(',').map(|x| x.trim().parse().with_context(|| format!("`{x}` is not a seed"))).collect()
}

/// Runs `d2pc sweep`.
pub fn run(args: SweepArgs) -> Result<()> {
    let seeds = parse_seeds(&args.seeds)?;
    if args.jobs == 0 {
        bail!("--jobs must be positive");
    }
    let mut grid = Vec::new();
    for e in args.envs.iter().map(|e| e.name()) {
        for a in args.algos.iter().map(|a| a.name()) {
            for &s in &seeds {
                let dir = args.out.join(format!("{e}-{a}-seed{s}"));
                let mut cmd: Vec<String> = vec!["train".into(), "--env".into(), e.clone(), "--algo".into(), a.into()];
                cmd.extend(["--seed".into(), s.to_string()]);
                cmd.extend(["--run-dir".into(), dir.display().to_string()]);
                cmd.extend(args.train_args.iter().cloned());
                grid.push(cmd);
            }
        }
    }
    std::fs::create_dir_all(&args.out)?;
    let exe = std::env::current_exe()?;
    if args.slurm {
        let path = args.out.join("sweep.slurm");
        let mut script = format!("#!/bin/bash\n#SBATCH --job-name=d2pc-sweep\n#SBATCH --array=0-{}\n#SBATCH --cpus-per-task=2\n#SBATCH --output={}/slurm-%A_%a.out\n\ncase $SLURM_ARRAY_TASK_ID in\n", grid.len() - 1, args.out.display());
        for (i, cmd) in grid.iter().enumerate() {
            let quoted: Vec<String> = cmd.iter().map(|c| format!("'{}'", c.replace('\'', "'\\''"))).collect();
            script += &format!("  {i}) exec '{}' {} ;;\n", exe.display(), quoted.join(" "));
        }
        script += "esac\n";
        std::fs::write(&path, script)?;
        eprintln!("wrote {} ({} array tasks); submit with: sbatch {}", path.display(), grid.len(), path.display());
        return Ok(());
    }
    let mut running: Vec<(std::process::Child, String)> = Vec::new();
    let mut failed = Vec::new();
    let mut pending = grid.into_iter();
    loop {
        while running.len() < args.jobs {
            let Some(cmd) = pending.next() else { break };
            let name = cmd[8].clone();
            eprintln!("start {name}");
            running.push((Command::new(&exe).args(&cmd).spawn()?, name));
        }
        if running.is_empty() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(200));
        let mut still = Vec::new();
        for (mut child, name) in running {
            match child.try_wait()? {
                Some(status) if status.success() => eprintln!("done  {name}"),
                Some(status) => {
                    eprintln!("FAIL  {name}: {status}");
                    failed.push(name);
                }
                None => still.push((child, name)),
            }
        }
        running = still;
    }
    if !failed.is_empty() {
        bail!("{} runs failed: {}", failed.len(), failed.join(", "));
    }
    Ok(())
}
