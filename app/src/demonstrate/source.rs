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

/// What a live motion-capture system sees right now (shown before a take may start).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LiveTracking {
    /// Whether the interface and the pipette were tracked in the newest frame.
    pub seen: [bool; 2],
    /// Frames received.
    pub frames: u64,
    /// Frames in which the interface / the pipette were not tracked.
    pub dropouts: [u64; 2],
    /// The tracker's last error (Motive gone quiet, a body missing).
    pub error: Option<String>,
}

impl LiveTracking {
    /// Both bodies tracked and no error: a take may start.
    pub fn ready(&self) -> bool {
        self.seen == [true, true] && self.error.is_none()
    }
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
    /// A live tracker's state (`None` for simulated sources, which are always ready).
    fn tracking(&self) -> Option<LiveTracking> {
        None
    }
    /// The motion-capture frame → robot base transform that mapped its poses (real tracker).
    fn base_from_mocap(&self) -> Option<fabco_hw::calibration::BaseFromMocap> {
        None
    }
    /// True when it reads [`TeleopInput`] (the UI then maps keys and mouse to it).
    fn is_teleoperated(&self) -> bool {
        false
    }
}
