//! The real arm: a UR5e under TCP velocity control over RTDE, and its digital twin.
//!
//! * [`rtde`]: the RTDE protocol (codec and client), usable on its own;
//! * [`program`]: the URScript control program and its register protocol;
//! * [`arm`]: [`UrArm`], the driver behind [`crate::RobotArm`];
//! * [`dashboard`]: the dashboard server's operator commands;
//! * [`error`]: [`UrError`], what goes wrong with this arm (inside [`crate::HwError::Ur`]);
//! * [`twin`]: [`UrTwin`], an RTDE server, script port and dashboard server on loopback,
//!   backed by the simulator;
//! * [`config`], [`modes`], [`frames`]: its settings, the controller's modes, base ↔ workspace.

pub mod arm;
pub mod config;
pub mod dashboard;
pub mod error;
pub mod frames;
pub mod modes;
pub mod program;
pub mod rtde;
pub mod twin;

pub use arm::{RobotState, UrArm};
pub use config::Ur5eConfig;
pub use dashboard::Dashboard;
pub use error::{UrError, UrResult};
pub use modes::{RobotMode, RuntimeState, SafetyMode};
pub use twin::{TwinClock, TwinOptions, UrTwin};

/// The secondary client interface, where the control program is sent.
pub const SCRIPT_PORT: u16 = 30002;
