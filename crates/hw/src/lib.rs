//! The biped's hardware link: the wire protocol to the real robot of Benbrahim & Franklin
//! (1997, section 2: six DC-motor leg joints behind a stack of PID controllers and a local
//! processor board, eight optical encoders), the serial-port `Robot`, and an emulator of the
//! robot's firmware behind a pseudo-terminal.
//!
//! - [`crc`], [`kind`], [`frame`], [`message`]: the protocol of `PROTOCOL.md` (CRC-16, message
//!   types and their payload sizes, framing, message layouts). `frame` and `message` both use
//!   `kind` and not each other.
//! - [`port`]: the byte link both ends are written against; [`pty`]: the pseudo-terminal pair.
//! - [`safety`]: joint targets clamped to the limits, rate-limited, NaN-free before sending.
//! - [`serial_robot`]: `SerialRobot`, the host side, with the paper's operator restart
//!   (section 4.3).
//! - `emulator`: the robot side, a `biped_sim::Simulator` answering the protocol.
//! - `in_process`: `EmulatorLink`, the emulator in the host's process (no pty).
//! - [`error`]: `HwError`, naming the port and what was going on.
//!
//! The emulator and `EmulatorLink` are behind the cargo feature `emulator`, off by default:
//! they need `biped-sim` and so the rapier physics engine, which a host that only drives a
//! real robot does not. The `biped` binary turns it on (`biped emulate`, the in-process
//! emulator of `biped figures`); the tests that need an emulator run with it
//! (`cargo test -p biped-hw --features emulator`, or `cargo test --workspace`, where the
//! binary's dependency turns it on).

pub mod crc;
#[cfg(feature = "emulator")]
pub mod emulator;
pub mod error;
pub mod frame;
#[cfg(feature = "emulator")]
pub mod in_process;
pub mod kind;
pub mod message;
pub mod port;
#[cfg(unix)]
pub mod pty;
pub mod safety;
pub mod serial_robot;

#[cfg(feature = "emulator")]
pub use emulator::{Emulator, EmulatorOptions, EmulatorReport, EmulatorStats, Ended};
pub use error::HwError;
#[cfg(feature = "emulator")]
pub use in_process::EmulatorLink;
pub use kind::MessageKind;
pub use message::PROTOCOL_VERSION;
pub use port::{Port, Received, SerialLink};
#[cfg(unix)]
pub use pty::{open_pty, Pty};
pub use safety::{FilterReport, TargetFilter};
pub use serial_robot::{
    ConsoleOperator, LinkStats, Operator, Pacing, Restart, SerialOptions, SerialRobot,
};
