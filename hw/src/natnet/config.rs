//! Where Motive streams and which rigid bodies the bench tracks (`[mocap.natnet]` of the bench
//! TOML), with the calibration that maps Motive's frame to the robot base.

use serde::{Deserialize, Serialize};

use super::codec::{NatNetError, NatNetResult};
use crate::calibration::BaseFromMocap;

/// The NatNet connection.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NatNetConfig {
    /// The Motive machine.
    pub server: String,
    /// Motive's command port (1510).
    pub command_port: u16,
    /// Multicast (Motive's default) or unicast.
    pub multicast: bool,
    /// Multicast group (239.255.42.99).
    pub multicast_group: String,
    /// Data port for multicast (1511).
    pub data_port: u16,
    /// Local address to bind (0.0.0.0: any interface).
    pub local_address: String,
    /// Motive's name of the hand-held interface's rigid body.
    pub interface_body: String,
    /// Motive's name of the pipette's rigid body.
    pub pipette_body: String,
    /// No frame for this long is an error, seconds.
    pub timeout_secs: f64,
    /// Motive's frame → robot base (from the Calibrate step).
    pub base_from_mocap: BaseFromMocap,
}

impl Default for NatNetConfig {
    fn default() -> Self {
        Self {
            server: "127.0.0.1".into(),
            command_port: 1510,
            multicast: false,
            multicast_group: "239.255.42.99".into(),
            data_port: 1511,
            local_address: "0.0.0.0".into(),
            interface_body: "interface".into(),
            pipette_body: "pipette".into(),
            timeout_secs: 1.0,
            base_from_mocap: BaseFromMocap::IDENTITY,
        }
    }
}

impl NatNetConfig {
    /// Check the values.
    pub fn validate(&self) -> NatNetResult<()> {
        let invalid = |field: &str, reason: &str| NatNetError::InvalidConfig {
            field: format!("mocap.natnet.{field}"),
            reason: reason.to_owned(),
        };
        if self.interface_body.is_empty()
            || self.pipette_body.is_empty()
            || self.interface_body == self.pipette_body
        {
            return Err(invalid(
                "interface_body",
                "the interface and the pipette need two different rigid-body names",
            ));
        }
        if self.command_port == 0 {
            return Err(invalid("command_port", "must be above 0"));
        }
        if !(self.timeout_secs > 0.0 && self.timeout_secs.is_finite()) {
            return Err(invalid("timeout_secs", "must be positive"));
        }
        let q = self.base_from_mocap.rotation_xyzw;
        let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        if !((norm - 1.0).abs() < 1e-6 && self.base_from_mocap.translation_m.iter().all(|x| x.is_finite())) {
            return Err(invalid(
                "base_from_mocap",
                "needs a unit quaternion and a finite translation",
            ));
        }
        Ok(())
    }
}
