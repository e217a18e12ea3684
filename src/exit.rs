//! Exit codes and the one-line error message (RUNNING.md, "Exit codes"). A command returns
//! `Ok(code)` when it ran (0 done, 1 ran but missed its goal) and `Err` otherwise; the error's
//! chain says which of the other codes applies: 130 when a signal stopped the run, 3 when the
//! environment failed (an output could not be written, the serial link or the robot failed, a
//! port that exists could not be opened, no operator answers), 2 for everything else, which is bad input (a flag, a
//! scenario, a checkpoint, a port that does not exist, an output directory that holds a run).

use biped_hw::HwError;
use biped_report::ReportError;
use biped_robot::RobotError;
use std::fmt;

// 0 (the run did what was asked) is `ExitCode::SUCCESS`.

/// The run finished but missed its goal: the robot fell, learning did not reach the target.
pub const MISSED: u8 = 1;
/// Bad input: nothing was run.
pub const BAD_INPUT: u8 = 2;
/// The environment failed: a full disk, an unwritable directory, a broken serial link.
pub const ENVIRONMENT: u8 = 3;
/// SIGINT or SIGTERM stopped the run (128 + SIGINT, as shells report it).
pub const INTERRUPTED: u8 = 130;

/// A command stopped by a signal after saving what it had.
#[derive(Debug)]
pub struct Interrupted {
    /// Where the saved outputs are, for the message.
    pub outputs: String,
}

impl fmt::Display for Interrupted {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "interrupted by a signal; {}", self.outputs)
    }
}

impl std::error::Error for Interrupted {}

/// An environment failure the libraries do not type for us (the output directory could not
/// be created).
#[derive(Debug)]
pub struct Environment(pub String);

impl fmt::Display for Environment {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Environment {}

/// The exit code for a failed command.
pub fn code_for(err: &anyhow::Error) -> u8 {
    // A signal wins over whatever else the interrupted run reported.
    if err.chain().any(is_interruption) {
        return INTERRUPTED;
    }
    if err.chain().any(is_environment) {
        return ENVIRONMENT;
    }
    BAD_INPUT
}

fn is_interruption(e: &(dyn std::error::Error + 'static)) -> bool {
    e.is::<Interrupted>()
        || matches!(e.downcast_ref(), Some(RobotError::Interrupted(_)))
        || matches!(e.downcast_ref(), Some(HwError::Stopped { .. }))
}

fn is_environment(e: &(dyn std::error::Error + 'static)) -> bool {
    if e.is::<Environment>() {
        return true;
    }
    if let Some(r) = e.downcast_ref::<ReportError>() {
        return matches!(r, ReportError::Write { .. });
    }
    if let Some(r) = e.downcast_ref::<RobotError>() {
        return matches!(
            r,
            RobotError::Link(_) | RobotError::Fault(_) | RobotError::Operator(_)
        );
    }
    match e.downcast_ref::<HwError>() {
        // A port that does not exist is a wrong path; one that exists and fails is the machine's.
        Some(HwError::Open { path, .. }) => std::path::Path::new(path).exists(),
        Some(
            HwError::Io { .. }
            | HwError::HungUp { .. }
            | HwError::Timeout { .. }
            | HwError::TooManyLosses { .. }
            | HwError::RobotFault { .. }
            | HwError::Operator { .. }
            | HwError::Pty { .. },
        ) => true,
        _ => false,
    }
}

/// The error and its causes on one line, each cause said once: library errors often print
/// their source inside their own message too, and a cause already in the line is not repeated.
pub fn message(err: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in err.chain() {
        let text = cause.to_string();
        if line.contains(&text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&text);
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io;

    #[test]
    fn a_full_disk_is_an_environment_failure_said_once() {
        // ENOSPC, as a write to a full disk (or to /dev/full) reports it.
        let e = anyhow::Error::new(ReportError::Write {
            path: "out/summary.json".into(),
            source: io::Error::from_raw_os_error(28),
        });
        assert_eq!(code_for(&e), ENVIRONMENT);
        let text = message(&e.context("cannot save the checkpoint"));
        assert_eq!(text.matches("(os error 28)").count(), 1, "{text}");
        assert!(text.contains("out/summary.json"), "{text}");
    }

    #[test]
    fn interruption_and_bad_input_have_their_codes() {
        let stopped = anyhow::Error::new(biped_control::ControlError::Robot(
            RobotError::Interrupted("signal".into()),
        ));
        assert_eq!(code_for(&stopped), INTERRUPTED);
        assert_eq!(code_for(&anyhow::anyhow!("--only: figure 13")), BAD_INPUT);
        let link = anyhow::Error::new(biped_control::ControlError::Robot(RobotError::Link(
            "robot on /dev/x hung up".into(),
        )));
        assert_eq!(code_for(&link), ENVIRONMENT);
        assert_eq!(message(&link), "robot link: robot on /dev/x hung up");
    }
}
