//! The robot's gripper: the trait, the ROBOTIS RH-P12-RN(A) over DYNAMIXEL Protocol 2.0
//! ([`rh_p12_rn`], codec in [`dynamixel`]), and its twin on a pseudo-terminal ([`twin`]).

pub mod dynamixel;
mod error;
pub mod rh_p12_rn;
pub mod twin;

use serde::{Deserialize, Serialize};

pub use error::{GripperError, GripperResult};
pub use rh_p12_rn::RhP12Rn;
pub use twin::GripperTwin;

/// A gripper commanded by how far it is closed.
pub trait Gripper {
    /// Human-readable name.
    fn name(&self) -> &str;
    /// Enable or disable the motor's torque.
    fn set_torque(&mut self, on: bool) -> GripperResult<()>;
    /// Command a closure: 0 open, 1 closed; anything outside [0, 1] is refused.
    fn set_closure(&mut self, closure: f64) -> GripperResult<()>;
    /// The present closure, 0 open to 1 closed.
    fn closure(&mut self) -> GripperResult<f64>;
}

/// `[gripper]` of the bench TOML.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GripperConfig {
    /// Connected on this bench (false on the simulated bench).
    pub enabled: bool,
    /// Serial device of the U2D2 (or the twin's pseudo-terminal).
    pub port: String,
    /// Baud rate (the RH-P12-RN(A) ships at 57600).
    pub baud: u32,
    /// DYNAMIXEL id.
    pub id: u8,
    /// Goal position when open, ticks.
    pub open_position: i32,
    /// Goal position when closed, ticks (the RH-P12-RN(A) closes at 1150).
    pub closed_position: i32,
    /// A status packet not back within this is an error, seconds.
    pub timeout_secs: f64,
}

impl Default for GripperConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            port: "/dev/ttyUSB0".into(),
            baud: 57_600,
            id: 1,
            open_position: 0,
            closed_position: 1150,
            timeout_secs: 0.2,
        }
    }
}

impl GripperConfig {
    /// Check the values.
    pub fn validate(&self) -> GripperResult<()> {
        let invalid = |field: &str, reason: &str| GripperError::InvalidConfig {
            field: format!("gripper.{field}"),
            reason: reason.to_owned(),
        };
        if self.closed_position <= self.open_position {
            return Err(invalid("closed_position", "must be above open_position"));
        }
        if self.id > 252 {
            return Err(invalid("id", "DYNAMIXEL ids are 0-252"));
        }
        if !(self.timeout_secs > 0.0 && self.timeout_secs.is_finite()) {
            return Err(invalid("timeout_secs", "must be positive"));
        }
        Ok(())
    }
}
