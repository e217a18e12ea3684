//! `biped export --mjcf FILE`: the scenario's robot and cart as a MuJoCo model (MJCF), written
//! atomically. The model itself is `biped_sim::mjcf`'s; this parses the flags, loads and
//! validates the scenario, and writes the file. Exit 2 for bad input (a scenario, a field the
//! export cannot represent, an existing file without `--force`), 3 when the file cannot be
//! written.

use crate::cli::ExportArgs;
use anyhow::{bail, Context, Result};
use biped_control::Scenario;
use std::process::ExitCode;

/// `biped export`.
pub fn run(args: ExportArgs) -> Result<ExitCode> {
    let scenario = Scenario::load(args.scenario.as_deref())?;
    let source = match &args.scenario {
        Some(p) => format!("the scenario {} (\"{}\")", p.display(), scenario.name),
        None => format!("the embedded scenario \"{}\"", scenario.name),
    };
    let label = args
        .scenario
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "the embedded scenario".to_string());
    let xml = biped_sim::mjcf::to_mjcf(&scenario.robot, &scenario.sim, &source)
        .with_context(|| format!("{label} cannot be exported as MJCF"))?;
    let path = &args.mjcf;
    if path.is_dir() {
        bail!(
            "--mjcf {} is a directory; give the file to write",
            path.display()
        );
    }
    if path.exists() && !args.force {
        bail!(
            "--mjcf {} exists; choose another file, or pass --force to replace it",
            path.display()
        );
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| {
            crate::exit::Environment(format!(
                "cannot create the directory {} for --mjcf: {e}",
                dir.display()
            ))
        })?;
    }
    biped_report::atomic_write(path, xml.as_bytes())?;
    eprintln!(
        "wrote {} (MJCF: the robot and cart of {})",
        path.display(),
        scenario.name
    );
    Ok(ExitCode::SUCCESS)
}
