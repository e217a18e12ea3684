//! `biped scenario`: print an embedded scenario, the starting point for a new file.

use crate::cli::ScenarioArgs;
use anyhow::Result;
use std::process::ExitCode;

pub fn run(args: ScenarioArgs) -> Result<ExitCode> {
    let text = if args.hardware {
        biped_control::scenario::HARDWARE_JSON
    } else {
        biped_control::scenario::PAPER_JSON
    };
    print!("{text}");
    Ok(ExitCode::SUCCESS)
}
