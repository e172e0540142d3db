//! What can go wrong with the gripper: its DYNAMIXEL bytes, its answers, a refused command.
//! [`crate::HwError::Gripper`] carries it above this driver; the serial line's own failures are
//! [`crate::serial::SerialError`].

use thiserror::Error;

/// An error of the gripper driver.
#[derive(Debug, Error, PartialEq)]
pub enum GripperError {
    /// Bytes on the line that are not a DYNAMIXEL Protocol 2.0 packet (length, CRC, layout).
    #[error("Dynamixel packet: {0}")]
    Packet(String),
    /// The gripper answered with its error byte set.
    #[error("gripper: the gripper answered {0}")]
    Status(String),
    /// No status packet came back within the configured timeout.
    #[error("gripper: no status from id {id} on {port} within {timeout_secs} s")]
    NoStatus {
        /// The DYNAMIXEL id asked.
        id: u8,
        /// The serial device.
        port: String,
        /// The configured timeout, seconds.
        timeout_secs: f64,
    },
    /// A status packet of the wrong shape for the instruction it answers.
    #[error("gripper: {0}")]
    UnexpectedStatus(String),
    /// A command outside the gripper's configured bounds; nothing was sent.
    #[error("gripper: {0}")]
    Refused(String),
    /// The gripper's twin could not start.
    #[error("gripper twin: {0}")]
    Twin(String),
}
