//! Where demonstrations come from: one trait for every source of tracker frames.

use fabco_hw::{Demonstration, HwError, TaskStart, TrackerFrame};
use fabco_learning::FeasibilityReport;
use glam::DVec3;

/// Errors of a source.
#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    /// The bench layer failed (tracker, configuration).
    #[error(transparent)]
    Hw(#[from] HwError),
    /// A source that cannot start.
    #[error("{0}")]
    Unavailable(String),
}

/// Velocities a person asks for with the keyboard and mouse (teleoperation), in the
/// workspace frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TeleopInput {
    /// Linear velocity, m/s.
    pub linear_mps: DVec3,
    /// Angular velocity (rotation vector rate), rad/s.
    pub angular_radps: DVec3,
}

/// A source of demonstrations at the bench. The app polls it every frame with the time since
/// the take began; it returns the tracker frames captured up to then.
pub trait DemonstrationSource {
    /// What it is, for people and for the store ("synthetic participant P1", "teleoperation").
    fn label(&self) -> String;
    /// Name of the tracker behind it (for messages).
    fn tracker_name(&self) -> &str;
    /// Frame rate of its tracker, Hz.
    fn rate_hz(&self) -> f64;
    /// Begin a take from `start`, seeded.
    fn begin(&mut self, start: &TaskStart, seed: u64) -> Result<(), SourceError>;
    /// The frames captured up to `t_secs` since the take began that were not returned yet.
    fn poll(&mut self, t_secs: f64, input: &TeleopInput) -> Result<Vec<TrackerFrame>, SourceError>;
    /// True when the take has ended on the source's side (a synthetic motion is complete).
    fn ended(&self) -> bool;
    /// After the demonstrator decided on a take: what they were shown (`Some` with the
    /// feasibility in the feedback condition, `None` without). Synthetic participants adapt.
    fn after_decision(&mut self, demonstration: &Demonstration, shown: Option<&FeasibilityReport>);
    /// State to save with the attempt so that a resumed session continues from it.
    fn state_json(&self) -> Option<String> {
        None
    }
    /// True when it reads [`TeleopInput`] (the UI then maps keys and mouse to it).
    fn is_teleoperated(&self) -> bool {
        false
    }
}
