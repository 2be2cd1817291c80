//! `d2pc`: train, evaluate and benchmark the decomposed discrete policy-critic algorithms on the
//! Rapier reimplementation of the Gymnasium MuJoCo tasks. This file parses and dispatches only.

mod commands;

use clap::{Parser, Subcommand};

/// Decomposed discrete policy-critic RL on a pure-Rust simulator of the Gymnasium MuJoCo tasks.
#[derive(Parser)]
#[command(name = "d2pc", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Speed measurements; each prints one JSON line.
    #[command(subcommand)]
    Bench(commands::bench::BenchCommand),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Bench(b) => commands::bench::run(b),
    };
    if let Err(e) = result {
        eprintln!("d2pc: {e:#}");
        std::process::exit(1);
    }
}
