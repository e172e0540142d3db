//! Errors of the bench layer.

use thiserror::Error;

/// Everything that can go wrong between the software and the bench (simulated or real).
#[derive(Debug, Error)]
pub enum HwError {
    /// A pose or command carried NaN or infinity; nothing was sent to the arm but a stop.
    #[error("non-finite value in {what}: {values:?}")]
    NonFinite {
        /// Which quantity was malformed.
        what: &'static str,
        /// The offending values, for the log.
        values: Vec<f64>,
    },
    /// A configuration value was out of its valid range.
    #[error("invalid configuration: `{field}` {reason}")]
    InvalidConfig {
        /// Dotted path of the field, e.g. `arm.tcp_speed_limit_mps`.
        field: String,
        /// Why the value is rejected.
        reason: String,
    },
    /// The configuration file could not be read or parsed.
    #[error("cannot read bench configuration {path}: {reason}")]
    ConfigFile {
        /// The file that was read.
        path: String,
        /// What failed.
        reason: String,
    },
    /// A requested pose is outside the workspace or rotation limits.
    #[error("pose outside the bench limits: {0}")]
    OutsideLimits(String),
    /// The kinematics could not reach a requested pose.
    #[error("inverse kinematics failed to reach the pose (residual {residual:.2e})")]
    Unreachable {
        /// Remaining pose error (m + rad).
        residual: f64,
    },
    /// Motion capture lost too much of a demonstration to use it.
    #[error("demonstration rejected: {0}")]
    DemonstrationRejected(String),
    /// A take from a pose tracker (any tracker) cannot be used: time stamps out of order,
    /// too short.
    #[error("pose tracker: {0}")]
    Tracker(String),
    /// The NatNet client (OptiTrack Motive) failed: its bytes, its sockets, Motive's answers.
    #[error(transparent)]
    NatNet(#[from] crate::natnet::NatNetError),
    /// The UR5e driver failed (its RTDE exchange, connection, a stop, arming, dashboard).
    #[error(transparent)]
    Ur(#[from] crate::ur::UrError),
    /// The motion-capture calibration cannot be made or is refused.
    #[error("calibration: {0}")]
    Calibration(String),
    /// A serial line (gripper, encoder) failed.
    #[error(transparent)]
    Serial(#[from] crate::serial::SerialError),
    /// The gripper driver failed: its packets, its answers, a refused command.
    #[error(transparent)]
    Gripper(#[from] crate::gripper::GripperError),
    /// The finger encoder of the hand-held interface failed.
    #[error(transparent)]
    Encoder(#[from] crate::encoder::EncoderError),
    /// A dimension did not match what was expected.
    #[error("wrong dimension for {what}: expected {expected}, got {got}")]
    Dimension {
        /// Which quantity.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Received length.
        got: usize,
    },
}

impl From<crate::ur::rtde::RtdeError> for HwError {
    fn from(e: crate::ur::rtde::RtdeError) -> Self {
        Self::Ur(crate::ur::UrError::Rtde(e))
    }
}

/// Result alias of the bench layer.
pub type HwResult<T> = Result<T, HwError>;

/// Return an error naming `what` when any value is not finite.
pub fn ensure_finite(what: &'static str, values: &[f64]) -> HwResult<()> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(HwError::NonFinite {
            what,
            values: values.to_vec(),
        })
    }
}
