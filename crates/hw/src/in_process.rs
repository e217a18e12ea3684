//! The emulated robot in the host's own process, for the paper's Figure 14 in
//! `biped figures`: a [`Port`] whose other end is an [`Emulator`]'s protocol engine, so that
//! `SerialRobot` drives `scenarios/hardware.json`'s robot, operator dead time on every
//! restart included (section 4.3), with no pseudo-terminal and no second process.
//!
//! The bytes are the wire protocol's, frame for frame, exactly as over a pty; only the line
//! is gone. The emulator answers each complete frame as it is written. Its watchdog reads a
//! clock of this link's own, which moves only by the read timeouts the host waits through:
//! the host's pauses between packets (learning updates, a loaded machine) are not the robot's
//! silence here, so a run is the same run whatever the wall clock did (same seed, same bytes).

use crate::emulator::{Emulator, EmulatorStats};
use crate::port::{Port, Received};
use std::collections::VecDeque;
use std::io;
use std::time::{Duration, Instant};

/// A link straight into an emulator.
pub struct EmulatorLink {
    emulator: Emulator,
    /// Reply bytes not yet read by the host.
    replies: VecDeque<u8>,
    /// When the link was made; the emulator's clock is this plus `waited`.
    origin: Instant,
    /// The read timeouts the host has waited through with nothing to read.
    waited: Duration,
}

impl EmulatorLink {
    /// A link to this emulator, its clock starting now.
    pub fn new(emulator: Emulator) -> EmulatorLink {
        EmulatorLink {
            emulator,
            replies: VecDeque::new(),
            origin: Instant::now(),
            waited: Duration::ZERO,
        }
    }

    /// What the emulator has seen and done so far.
    pub fn emulator_stats(&self) -> EmulatorStats {
        self.emulator.stats()
    }

    fn now(&self) -> Instant {
        self.origin + self.waited
    }
}

impl Port for EmulatorLink {
    fn name(&self) -> &str {
        "in-process emulator"
    }

    fn read_some(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<Received> {
        if self.replies.is_empty() && timeout.is_zero() {
            // A look at the line, not a wait: no idle gap has passed.
            return Ok(Received::TimedOut);
        }
        if self.replies.is_empty() {
            // The host waited the whole timeout on a quiet line: the robot's decoder sees the
            // idle gap and answers any good frame it was holding back behind a false header.
            self.waited += timeout;
            let late = self.emulator.line_idle(self.now());
            if late.is_empty() {
                return Ok(Received::TimedOut);
            }
            self.replies.extend(late);
        }
        let n = buf.len().min(self.replies.len());
        for (slot, byte) in buf.iter_mut().zip(self.replies.drain(..n)) {
            *slot = byte;
        }
        Ok(Received::Bytes(n))
    }

    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        let now = self.now();
        let reply = self.emulator.process(bytes, now);
        self.replies.extend(reply);
        Ok(())
    }
}
