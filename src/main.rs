//! `biped`: a seven-link biped robot learns to walk by reinforcement learning, after
//! Benbrahim & Franklin, "Biped dynamic walking using reinforcement learning" (Robotics and
//! Autonomous Systems 22, 1997), in a rapier2d simulation and on a real robot over a serial
//! port.
//!
//! The binary is thin: it parses flags, builds the objects of the library crates, runs them
//! and writes what they return. `main` -> `run` -> `ExitCode`: 0 when the run did what it was
//! asked, 1 when it ran but failed its goal (did not learn, fell), 2 for bad input (a flag,
//! a scenario, a checkpoint, a port) with a one-line message.

mod cli;
mod commands;
mod output;
mod progress;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: cli::Cli) -> anyhow::Result<ExitCode> {
    use cli::Command;
    let quiet = cli.quiet;
    match cli.command {
        Command::Sim(args) => commands::sim::run(args, quiet),
        Command::Pretrain(args) => commands::pretrain::run(args, quiet),
        Command::Learn(args) => commands::learn::run(args, quiet),
        Command::Eval(args) => commands::eval::run(args, quiet),
        Command::Figures(args) => commands::figures::run(args, quiet),
        Command::Emulate(args) => commands::emulate::run(args, quiet),
        Command::Ablate(args) => commands::ablate::run(args, quiet),
        Command::Bench(args) => commands::bench::run(args, quiet),
        Command::Scenario(args) => commands::scenario::run(args),
    }
}
