//! The arm the bench configuration names (`[robot] kind`), behind the safety layer.

use crate::arm::RobotArm;
use crate::config::{BenchConfig, RobotKind};
use crate::error::HwResult;
use crate::pose::Pose;
use crate::safety::SafeArm;
use crate::sim::SimArm;
use crate::twist::Twist;
use crate::ur::UrArm;

/// The simulated arm or the UR5e driver.
#[derive(Debug)]
pub enum BenchArm {
    /// The built-in simulator.
    Simulated(Box<SimArm>),
    /// A UR5e (or its twin) over RTDE.
    Ur5e(Box<UrArm>),
}

impl BenchArm {
    /// The UR driver, when the bench drives one (re-arming, the robot's state).
    pub fn ur(&mut self) -> Option<&mut UrArm> {
        match self {
            Self::Ur5e(u) => Some(u),
            Self::Simulated(_) => None,
        }
    }

    /// Whether this is a real arm (or its twin) rather than the built-in simulator.
    pub fn is_real(&self) -> bool {
        matches!(self, Self::Ur5e(_))
    }
}

macro_rules! delegate {
    ($self:ident, $a:ident => $e:expr) => {
        match $self {
            BenchArm::Simulated($a) => $e,
            BenchArm::Ur5e($a) => $e,
        }
    };
}

impl RobotArm for BenchArm {
    fn name(&self) -> &str {
        delegate!(self, a => a.name())
    }

    fn control_period_secs(&self) -> f64 {
        delegate!(self, a => a.control_period_secs())
    }

    fn tcp_pose(&self) -> HwResult<Pose> {
        delegate!(self, a => a.tcp_pose())
    }

    fn send_twist(&mut self, twist: Twist) -> HwResult<Twist> {
        delegate!(self, a => a.send_twist(twist))
    }

    fn step(&mut self) -> HwResult<()> {
        delegate!(self, a => a.step())
    }

    fn move_to(&mut self, pose: &Pose) -> HwResult<()> {
        delegate!(self, a => a.move_to(pose))
    }

    fn stop(&mut self) -> HwResult<()> {
        delegate!(self, a => a.stop())
    }
}

/// Open the arm `cfg.robot` names, always behind [`SafeArm`].
pub fn open_bench(cfg: &BenchConfig) -> HwResult<SafeArm<BenchArm>> {
    let arm = match cfg.robot.kind {
        RobotKind::Simulated => BenchArm::Simulated(Box::new(SimArm::new(cfg)?)),
        RobotKind::Ur5e => BenchArm::Ur5e(Box::new(UrArm::connect(cfg)?)),
    };
    Ok(SafeArm::new(arm, cfg))
}
