//! SIGINT (Ctrl-C) and SIGTERM: one process-wide flag, set by the handler that `install`
//! puts in place before any command runs. Every command checks it at least once per control
//! period (the simulator and the serial robot are wrapped in `biped_robot::Stoppable` or given
//! the flag), saves what it has, switches torque off, and exits 130.

use anyhow::{Context, Result};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// Install the handler (once; `ctrlc`'s `termination` feature adds SIGTERM to SIGINT).
pub fn install() -> Result<()> {
    let flag = FLAG
        .get_or_init(|| Arc::new(AtomicBool::new(false)))
        .clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst))
        .context("cannot install the SIGINT/SIGTERM handler")
}

/// The flag the handler sets, to hand to the libraries.
pub fn flag() -> Arc<AtomicBool> {
    FLAG.get_or_init(|| Arc::new(AtomicBool::new(false)))
        .clone()
}

/// Whether a signal has asked the run to stop.
pub fn stop_requested() -> bool {
    flag().load(Ordering::SeqCst)
}

/// What a learning run's progress callback answers: stop once a signal has asked for it.
pub fn learning_flow() -> biped_control::learning::Flow {
    if stop_requested() {
        biped_control::learning::Flow::Stop
    } else {
        biped_control::learning::Flow::Continue
    }
}
