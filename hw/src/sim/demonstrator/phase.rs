//! The phases of a demonstration and the minimum-jerk profile every planned movement follows:
//! the vocabulary that the motion, the habits and the adaptation share.

use serde::{Deserialize, Serialize};

/// What a person was doing at a moment of a demonstration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionPhase {
    /// Waiting at the start.
    Rest,
    /// Snapping the pipette upright.
    Snap,
    /// Carrying it to the vial.
    Transport,
    /// Descending to the rim, correcting the aim.
    Approach,
    /// Inserting.
    Insertion,
    /// Holding still at the end.
    Hold,
}

/// The minimum-jerk profile: 0 at `s` = 0, 1 at `s` = 1 (clamped outside), with zero speed
/// and acceleration at both ends.
pub(super) fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}
