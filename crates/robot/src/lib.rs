//! The biped's robot description, shared by the simulator, the hardware link and the learner.
//!
//! - [`params`]: the robot and its cart (section 2 of Benbrahim & Franklin 1997), validated.
//! - [`sim_params`]: what the simulator needs beyond the robot (physics step, contacts, and the
//!   imperfections that make an emulated "hardware" robot differ from the model).
//! - [`robot`]: the `Robot` trait (reset, step, readings) both the simulator and the serial
//!   link implement.
//! - [`kinematics`]: posture, body height and foot positions from encoders, and the leg's
//!   forward and inverse kinematics.
//! - [`joints`]: joint indexing and sign conventions.
//! - [`input`]: reading a command's input files (regular files within a size limit only).
//! - [`overlay`]: scenario files that extend another (`"extends"`) and give only what they
//!   change, resolved into one whole scenario.
//! - [`stop`]: `Stoppable`, a robot that a signal handler can stop at the next control period.
//! - [`validate`]: scenario parsing and range checks with errors naming file and field.

pub mod input;
pub mod joints;
pub mod kinematics;
pub mod overlay;
pub mod params;
pub mod robot;
pub mod sim_params;
pub mod stop;
pub mod validate;

pub use joints::{joint_at, joint_index, JointKind, Leg, ENCODERS, HAND, LEG_JOINTS, SHOULDER};
pub use kinematics::{FootPose, Sensors};
pub use params::RobotParams;
pub use robot::{FailureReason, JointTargets, Readings, Reset, Robot, RobotError, Status};
pub use sim_params::{Push, SimParams, World};
pub use stop::Stoppable;
pub use validate::{parse_json, Check, ScenarioError};
