//! The FABCO bench: poses and twists, the robot-arm trait, the bench limits and the safety
//! layer, the built-in simulated bench (UR5e kinematics and controller model), and the real
//! UR5e driver over RTDE with its digital twin (`ur`).
//!
//! This crate knows nothing of learning, rendering or the UI.

pub mod arm;
pub mod bench;
pub mod calibration;
pub mod config;
pub mod demonstration;
pub mod encoder;
pub mod error;
pub mod gripper;
pub mod infeasibility;
pub mod kinematics;
pub mod limits;
pub mod natnet;
pub mod pose;
pub mod random_motion;
pub mod safety;
pub mod serial;
pub mod sim;
pub mod task;
pub mod twist;
pub mod ur;

pub use arm::{ArmCapabilities, RobotArm};
pub use bench::{BenchArm, open_bench};
pub use config::{BenchConfig, MocapConfig, RobotConfig, RobotKind, SceneConfig, TaskConfig};
pub use demonstration::{
    Demonstration, PoseTracker, RecordedTake, TrackerFrame, TrackingStats, record_demonstration, resample_at,
};
pub use error::{HwError, HwResult};
pub use infeasibility::{ArmLimits, InfeasibilityKind};
pub use limits::{PoseLimits, SpeedLimits};
pub use pose::{POSE_DIM, Pose, Pose6, unwrap_angles};
pub use random_motion::{RandomMotion, RobotTrajectory, Timing};
pub use safety::{SafeArm, SafetyReport};
pub use sim::SimArm;
pub use task::{GraspOffset, InsertionMonitor, Outcome, OutcomeKind, TaskScene, TaskStart};
pub use twist::Twist;

/// The simulated bench as used everywhere: a [`SimArm`] behind the [`SafeArm`] layer.
pub fn sim_bench(cfg: &BenchConfig) -> HwResult<SafeArm<SimArm>> {
    Ok(SafeArm::new(SimArm::new(cfg)?, cfg))
}
