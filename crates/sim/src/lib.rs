//! The simulated biped of Benbrahim & Franklin (1997), section 2, in rapier2d: the only crate
//! of the workspace that imports the physics engine.
//!
//! - [`model`]: the rapier world (links, cart, wheels, ground, joints and knee stops).
//! - [`motor`]: DC motors, gearboxes and the PID position loops.
//! - [`simulator`]: the `Robot` implementation, encoders, ground truth and drawing.
//! - [`controllers`]: the fixed stand and sway controllers of `biped sim` and the tests.

pub mod controllers;
pub mod model;
pub mod motor;
pub mod simulator;

pub use simulator::{GroundTruth, SimError, Simulator, Skeleton};
