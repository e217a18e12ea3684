//! The simulated biped of Benbrahim & Franklin (1997), section 2, in rapier2d: the only crate
//! of the workspace that imports the physics engine.
//!
//! - [`model`]: the rapier world (links, cart, wheels, ground, joints and knee stops).
//! - [`motor`]: DC motors, gearboxes, current-limiting amplifiers and the PID position loops.
//! - [`mjcf`]: the same robot and cart as a MuJoCo model (MJCF), for `biped export --mjcf`.
//! - [`ledger`]: energy, currents, contact impulses and foot slip summed over a run.
//! - [`gait`]: steps, step length, period and speed measured from ground truth.
//! - [`simulator`]: the `Robot` implementation, encoders, ground truth and drawing.
//! - [`controllers`]: the fixed stand and sway controllers of `biped sim` and the tests.

pub mod controllers;
pub mod gait;
pub mod ledger;
pub mod mjcf;
pub mod model;
pub mod motor;
pub mod simulator;

pub use ledger::{Ledger, PhysicsSummary, WeightBalance};
pub use simulator::{GroundTruth, SimError, Simulator, Skeleton};
