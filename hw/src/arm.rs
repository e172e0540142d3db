//! The robot-arm trait that the simulator, the safety layer and the real UR5e driver implement.

use crate::error::HwResult;
use crate::pose::Pose;
use crate::twist::Twist;

/// A robot arm driven by TCP velocity commands at a fixed control period.
///
/// The loop is: read [`RobotArm::tcp_pose`], [`RobotArm::send_twist`], [`RobotArm::step`].
pub trait RobotArm {
    /// Human-readable name for logs ("sim UR5e", "UR5e at 192.168.1.10").
    fn name(&self) -> &str;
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
