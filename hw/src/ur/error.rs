//! What can go wrong with the UR5e: the RTDE exchange, the connection, a stop, the driver's
//! arming, the dashboard, its `[robot.ur5e]` settings. The driver returns it; `crate::HwError`
//! converts it (`#[from]`) where the bench's `RobotArm` answers.

use thiserror::Error;

use super::modes::{RobotMode, SafetyMode};
use super::rtde::RtdeError;

/// An error of the UR5e driver.
#[derive(Debug, Error)]
pub enum UrError {
    /// A value of the bench TOML's section for this driver is out of its range.
    #[error("invalid configuration: `{field}` {reason}")]
    InvalidConfig {
        /// Dotted path of the field.
        field: String,
        /// Why the value is refused.
        reason: String,
    },
    /// The RTDE exchange with the controller failed (bytes, recipe, socket).
    #[error(transparent)]
    Rtde(#[from] RtdeError),
    /// The connection to the robot's controller was lost or never made.
    #[error("robot connection: {0}")]
    Connection(String),
    /// The robot stopped: a protective or emergency stop, the watchdog, or the program ended.
    #[error("robot stopped ({reason}); safety mode {safety_mode}, robot mode {robot_mode}")]
    Stopped {
        /// Why, in words.
        reason: String,
        /// The controller's safety mode when it happened.
        safety_mode: SafetyMode,
        /// The controller's robot mode when it happened.
        robot_mode: RobotMode,
    },
    /// The driver refuses commands until the operator re-arms it.
    #[error("robot not armed: {0}; re-arm from the app (Bench setup) once the cause is cleared")]
    NotArmed(String),
    /// The dashboard server refused or failed a command.
    #[error("robot dashboard: {0}")]
    Dashboard(String),
}

/// Result of the UR5e driver.
pub type UrResult<T> = Result<T, UrError>;
