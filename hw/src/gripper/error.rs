//! What can go wrong with the gripper: its configuration, its serial line, its DYNAMIXEL bytes,
//! its answers, a refused command. The driver returns it; `crate::HwError` converts it
//! (`#[from]`) at the bench's edge.

use thiserror::Error;

/// An error of the gripper driver.
#[derive(Debug, Error, PartialEq)]
pub enum GripperError {
    /// A `[gripper]` value of the bench TOML is out of its range.
    #[error("invalid configuration: `{field}` {reason}")]
    InvalidConfig {
        /// Dotted path of the field, e.g. `gripper.closed_position`.
        field: String,
        /// Why the value is refused.
        reason: String,
    },
    /// Its serial line (the U2D2, or the twin's pseudo-terminal) failed.
    #[error(transparent)]
    Serial(#[from] crate::serial::SerialError),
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

/// Result of the gripper driver.
pub type GripperResult<T> = Result<T, GripperError>;
