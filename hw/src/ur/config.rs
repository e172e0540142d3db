//! Where the UR5e's controller is and how the driver talks to it (`[robot.ur5e]` of the bench
//! TOML).

use serde::{Deserialize, Serialize};

use super::error::{UrError, UrResult};

/// The UR5e controller's address and the driver's timing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Ur5eConfig {
    /// Host name or IP address of the controller (the twin: 127.0.0.1).
    pub host: String,
    /// RTDE port (30004 on a controller).
    pub rtde_port: u16,
    /// Port the control program is sent to (30002, the secondary client interface).
    pub script_port: u16,
    /// Dashboard server port (29999).
    pub dashboard_port: u16,
    /// Output frequency asked of RTDE, Hz (an e-series controller runs at 500 Hz).
    pub rtde_frequency_hz: f64,
    /// The control program stops the arm when the host's counter has not advanced for this
    /// long, seconds.
    pub watchdog_secs: f64,
    /// Connecting, replies and data packages time out after this, seconds.
    pub timeout_secs: f64,
}

impl Default for Ur5eConfig {
    fn default() -> Self {
        Self {
            host: "127.0.0.1".into(),
            rtde_port: super::rtde::RTDE_PORT,
            script_port: super::SCRIPT_PORT,
            dashboard_port: super::dashboard::DASHBOARD_PORT,
            rtde_frequency_hz: 500.0,
            watchdog_secs: 0.1,
            timeout_secs: 1.0,
        }
    }
}

impl Ur5eConfig {
    /// Check the values.
    pub fn validate(&self) -> UrResult<()> {
        let invalid = |field: &str, reason: &str| UrError::InvalidConfig {
            field: format!("robot.ur5e.{field}"),
            reason: reason.to_owned(),
        };
        if self.host.trim().is_empty() {
            return Err(invalid("host", "must name the controller"));
        }
        for (field, port) in [
            ("rtde_port", self.rtde_port),
            ("script_port", self.script_port),
            ("dashboard_port", self.dashboard_port),
        ] {
            if port == 0 {
                return Err(invalid(field, "must be a port number above 0"));
            }
        }
        if !(self.rtde_frequency_hz > 0.0 && self.rtde_frequency_hz <= 500.0) {
            return Err(invalid("rtde_frequency_hz", "must be in (0, 500] Hz"));
        }
        if !(self.watchdog_secs > 0.0 && self.watchdog_secs <= 1.0) {
            return Err(invalid("watchdog_secs", "must be in (0, 1] s"));
        }
        if !(self.timeout_secs > 0.0 && self.timeout_secs.is_finite()) {
            return Err(invalid("timeout_secs", "must be positive"));
        }
        Ok(())
    }

    /// `host:port`.
    pub fn address(&self, port: u16) -> String {
        format!("{}:{port}", self.host)
    }
}
