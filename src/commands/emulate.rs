//! `biped emulate`: a robot behind a pseudo-terminal (the robot of section 2). It prints the path of the
//! robot's end on its first line of stdout, then answers the wire protocol of
//! crates/hw/PROTOCOL.md exactly as a robot does, with a simulator behind it whose robot is
//! `scenarios/hardware.json`'s: not the learning simulator's, but one that differs as a real
//! robot would (masses and lengths off, asymmetry, bending cart bars, backlash, noise,
//! latency). It runs until the host hangs up (exit 0) or SIGINT or SIGTERM (exit 130).

use crate::cli::EmulateArgs;
use anyhow::Result;
use biped_control::Scenario;
use biped_hw::{open_pty, Emulator, EmulatorOptions, Ended};
use std::io::Write;
use std::process::ExitCode;

pub fn run(args: EmulateArgs, _quiet: bool) -> Result<ExitCode> {
    let scenario = match &args.scenario {
        Some(p) => Scenario::load(Some(p))?,
        None => Scenario::hardware(),
    };
    let seed = args.seed.unwrap_or(scenario.seed);
    let options = EmulatorOptions {
        fault_rate: args.fault_rate,
        ..EmulatorOptions::default()
    };
    let mut emulator =
        Emulator::with_options(scenario.robot.clone(), scenario.sim.clone(), seed, options)?;
    let mut pty = open_pty()?;
    let stop = crate::signal::flag();
    {
        let mut stdout = std::io::stdout().lock();
        writeln!(stdout, "{}", pty.slave_path())?;
        stdout.flush()?;
    }
    eprintln!(
        "emulating `{}` (scenario {}, seed {seed}, fault rate {}) on {}",
        scenario.robot.model,
        scenario.name,
        args.fault_rate,
        pty.slave_path()
    );
    let report = emulator.run(&mut pty, &stop)?;
    let ended = match report.ended {
        Ended::HostHungUp => "the host hung up",
        Ended::Stopped => "stopped",
    };
    eprintln!(
        "emulator: {ended}; {}",
        serde_json::to_string(&report.stats)?
    );
    if report.ended == Ended::Stopped {
        return Err(crate::exit::Interrupted {
            outputs: "the emulator stopped".into(),
        }
        .into());
    }
    Ok(ExitCode::SUCCESS)
}
