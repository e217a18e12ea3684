//! `biped scenario`: print an embedded scenario, the starting point for a new file; or, with
//! `--resolved FILE`, a scenario file with what it extends merged in, whole, as a run of it
//! writes it to `scenario.json` (the serialisation of the validated scenario, not the file's
//! text).

use crate::cli::ScenarioArgs;
use anyhow::Result;
use biped_control::Scenario;
use std::process::ExitCode;

pub fn run(args: ScenarioArgs) -> Result<ExitCode> {
    if let Some(path) = &args.resolved {
        let scenario = Scenario::load(Some(path))?;
        // As `OutDir::scenario` writes it, so that the two can be compared byte for byte.
        println!("{}", serde_json::to_string_pretty(&scenario)?);
        return Ok(ExitCode::SUCCESS);
    }
    let text = if args.hardware {
        biped_control::scenario::HARDWARE_JSON
    } else {
        biped_control::scenario::PAPER_JSON
    };
    print!("{text}");
    Ok(ExitCode::SUCCESS)
}
