//! What can go wrong with the UR5e: the RTDE exchange, the connection, a stop, the driver's
//! arming, the dashboard. [`crate::HwError::Ur`] carries it above this driver.

use thiserror::Error;

use super::modes::{RobotMode, SafetyMode};
use super::rtde::RtdeError;

/// An error of the UR5e driver.
#[derive(Debug, Error)]
pub enum UrError {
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
