//! The robot-arm trait that the simulator, the safety layer and the real UR5e driver implement.

use crate::error::HwResult;
use crate::pose::Pose;
use crate::twist::Twist;

/// What the layers above ask of an arm, instead of matching on its kind. Each driver states its
/// own (`SimArm::CAPABILITIES`, `UrArm::CAPABILITIES`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ArmCapabilities {
    /// A person must say go before each trial or motion: a real arm moves in a room with
    /// people (its twin is treated as the arm it stands in for).
    pub needs_operator_go: bool,
    /// The arm is simulated in this process and steps in lockstep with the caller, faster than
    /// real time (rollouts need no connection and no clock).
    pub steps_in_lockstep: bool,
    /// One controller serves one motion at a time: a job on the arm (robot data, rollouts)
    /// leaves it busy for anything else.
    pub one_motion_at_a_time: bool,
}

/// A robot arm driven by TCP velocity commands at a fixed control period.
///
/// The loop is: read [`RobotArm::tcp_pose`], [`RobotArm::send_twist`], [`RobotArm::step`].
pub trait RobotArm {
    /// Human-readable name for logs ("sim UR5e", "UR5e at 192.168.1.10").
    fn name(&self) -> &str;
    /// What it can and needs (the driver's own).
    fn capabilities(&self) -> ArmCapabilities;
    /// Period of one [`RobotArm::step`], seconds.
    fn control_period_secs(&self) -> f64;
    /// The current TCP pose in the workspace frame.
    fn tcp_pose(&self) -> HwResult<Pose>;
    /// Command a TCP twist for the next control period. Returns the twist actually commanded
    /// (a safety layer may scale it down).
    fn send_twist(&mut self, twist: Twist) -> HwResult<Twist>;
    /// Advance one control period (the simulator integrates; a real arm waits for its cycle).
    fn step(&mut self) -> HwResult<()>;
    /// Move to a pose and come to rest there (episode reset).
    fn move_to(&mut self, pose: &Pose) -> HwResult<()>;
    /// Command a stop.
    fn stop(&mut self) -> HwResult<()> {
        self.send_twist(Twist::ZERO).map(|_| ())
    }
}
