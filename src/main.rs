//! `biped`: a seven-link biped robot learns to walk by reinforcement learning, after
//! Benbrahim & Franklin, "Biped dynamic walking using reinforcement learning" (Robotics and
//! Autonomous Systems 22, 1997), in a rapier2d simulation and on a real robot over a serial
//! port.
//!
//! The binary is thin: it parses flags, builds the objects of the library crates, runs them
//! and writes what they return. `main` -> `run` -> `ExitCode`, as RUNNING.md's table says
//! (`exit`): 0 when the run did what it was asked, 1 when it ran but failed its goal (did not
//! learn, fell), 2 for bad input (a flag, a scenario, a checkpoint, a port) with a one-line
//! message, 3 when the environment failed (a full disk, a broken serial link), 130 when
//! SIGINT or SIGTERM stopped it (after it saved what it had).

mod cli;
mod commands;
mod exit;
mod output;
mod progress;
mod signal;
mod stats;
mod summary;
mod sweep;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    match signal::install().and_then(|()| run(cli)) {
        Ok(code) => code,
        Err(err) => {
            let code = exit::code_for(&err);
            if code == exit::INTERRUPTED {
                // Not an error: the run stopped when asked, after saving.
                eprintln!("{}", exit::message(&err));
            } else {
                eprintln!("error: {}", exit::message(&err));
            }
            ExitCode::from(code)
        }
    }
}

fn run(cli: cli::Cli) -> anyhow::Result<ExitCode> {
    use cli::Command;
    let quiet = cli.quiet;
    match cli.command {
        Command::Sim(args) => commands::sim::run(args, quiet),
        Command::Pretrain(args) => commands::pretrain::run(args, quiet),
        // On a robot (`--hw PORT`, section 4.3) or in simulation.
        Command::Learn(args) if args.hw.is_some() => commands::learn_hw::run(args, quiet),
        Command::Learn(args) => commands::learn::run(args, quiet),
        Command::Eval(args) if args.hw.is_some() => commands::learn_hw::eval(args, quiet),
        Command::Eval(args) => commands::eval::run(args, quiet),
        Command::Figures(args) => commands::figures::run(args, quiet),
        Command::Emulate(args) => commands::emulate::run(args, quiet),
        Command::Ablate(args) => commands::ablate::run(args, quiet),
        Command::Bench(args) => commands::bench::run(args, quiet),
        Command::Robustness(args) => commands::robustness::run(args, quiet),
        // One entry per sweep command: the `Plan` its partial tables hold.
        Command::Merge(args) => commands::merge::run(
            args,
            &[
                ("bench", sweep::merge::<commands::bench::BenchPlan>),
                ("ablate", sweep::merge::<commands::ablate::AblatePlan>),
                (
                    "robustness",
                    sweep::merge::<commands::robustness::RobustnessPlan>,
                ),
            ],
        ),
        Command::Scenario(args) => commands::scenario::run(args),
        Command::Export(args) => commands::export::run(args),
    }
}
