//! The built-in simulated bench: the arm, the motion-capture system and the demonstrators.

mod arm;
pub mod demonstrator;
pub mod mocap;

pub use arm::{SimArm, nominal_tool_rotation};
pub use demonstrator::{HandMotion, MotionPhase, Participant, ParticipantConfig, Traits};
pub use mocap::{MotionSource, PoseNoise, SimTracker};

use rand::SeedableRng;

use crate::config::BenchConfig;
use crate::demonstration::{Demonstration, record_demonstration};
use crate::error::HwResult;

/// Capture a synthetic demonstration the way the real bench does: track it with the simulated
/// motion-capture system (noise, dropouts) and resample to the control period.
pub fn capture_demonstration(motion: &HandMotion, bench: &BenchConfig, seed: u64) -> HwResult<Demonstration> {
    let mut tracker = SimTracker::new(motion, &bench.mocap, rand::rngs::StdRng::seed_from_u64(seed))?;
    record_demonstration(&mut tracker, bench.arm.control_period_secs, &bench.mocap)
}
