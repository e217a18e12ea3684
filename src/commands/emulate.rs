//! `biped emulate`: a robot behind a pseudo-terminal (the robot of section 2). It prints the path of the
//! robot's end on its first line of stdout, then answers the wire protocol of
//! crates/hw/PROTOCOL.md exactly as a robot does, with a simulator behind it whose robot is
//! `scenarios/hardware.json`'s: not the learning simulator's, but one that differs as a real
//! robot would (masses and lengths off, asymmetry, bending cart bars, backlash, noise,
//! latency). It runs until the host hangs up (exit 0) or SIGINT or SIGTERM (exit 130); with
//! `--serve` it serves host after host on the same port until a signal, each host meeting
//! the robot as the emulator boots it (the same scenario and seed), so that a host's run
//! gives the same bytes whether it is the first or the fifth.

use crate::cli::EmulateArgs;
use anyhow::Result;
use biped_control::Scenario;
use biped_hw::{open_pty, Emulator, EmulatorOptions, EmulatorReport, Ended};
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
    let boot = || {
        Emulator::with_options(
            scenario.robot.clone(),
            scenario.sim.clone(),
            seed,
            options.clone(),
        )
    };
    // Checked before the port is printed: a bad scenario or option is bad input.
    let mut first = Some(boot()?);
    let mut pty = open_pty()?;
    let stop = crate::signal::flag();
    {
        let mut stdout = std::io::stdout().lock();
        writeln!(stdout, "{}", pty.slave_path())?;
        stdout.flush()?;
    }
    eprintln!(
        "emulating `{}` (scenario {}, seed {seed}, fault rate {}) on {}{}",
        scenario.robot.model,
        scenario.name,
        args.fault_rate,
        pty.slave_path(),
        if args.serve {
            ", serving host after host"
        } else {
            ""
        }
    );
    let said =
        |report: &EmulatorReport| -> Result<String> { Ok(serde_json::to_string(&report.stats)?) };
    let report = if args.serve {
        let path = pty.slave_path().to_string();
        let mut hosts = 0u64;
        let mut on_hang_up = |report: &EmulatorReport| {
            hosts += 1;
            let stats = said(report).unwrap_or_default();
            eprintln!("emulator: host {hosts} hung up; {stats}; serving the next host on {path}");
        };
        let mut boot_next = || match first.take() {
            Some(e) => Ok(e),
            None => boot(),
        };
        Emulator::serve(&mut pty, &stop, &mut boot_next, &mut on_hang_up)?
    } else {
        let mut emulator = first.take().expect("booted above");
        emulator.run(&mut pty, &stop)?
    };
    let ended = match report.ended {
        Ended::HostHungUp => "the host hung up",
        Ended::Stopped => "stopped",
    };
    eprintln!("emulator: {ended}; {}", said(&report)?);
    if report.ended == Ended::Stopped {
        return Err(crate::exit::Interrupted {
            outputs: "the emulator stopped".into(),
        }
        .into());
    }
    Ok(ExitCode::SUCCESS)
}
