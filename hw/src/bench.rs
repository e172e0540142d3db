//! The arm the bench configuration names (`[robot] kind`), behind the safety layer; and what
//! that arm can and is called before it is opened (the drivers' own constants, so the
//! configuration knows no driver).

use crate::arm::{ArmCapabilities, RobotArm};
use crate::config::{BenchConfig, RobotConfig, RobotKind};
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

impl RobotConfig {
    /// What the arm this names can and needs (its driver's [`RobotArm::capabilities`]).
    pub fn capabilities(&self) -> ArmCapabilities {
        match self.kind {
            RobotKind::Simulated => SimArm::CAPABILITIES,
            RobotKind::Ur5e => UrArm::CAPABILITIES,
        }
    }

    /// The arm in a few words, as its driver names it: "simulated UR5e", "UR5e at
    /// 192.168.1.10".
    pub fn describe(&self) -> String {
        match self.kind {
            RobotKind::Simulated => SimArm::NAME.to_owned(),
            RobotKind::Ur5e => UrArm::name_at(&self.ur5e.host),
        }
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

    fn capabilities(&self) -> ArmCapabilities {
        delegate!(self, a => a.capabilities())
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_simulator_steps_alone_while_a_ur5e_waits_for_its_operator() {
        let mut robot = BenchConfig::default_sim().robot;
        let sim = robot.capabilities();
        assert!(sim.steps_in_lockstep && !sim.needs_operator_go && !sim.one_motion_at_a_time);
        assert_eq!(robot.describe(), "simulated UR5e");
        robot.kind = RobotKind::Ur5e;
        robot.ur5e.host = "192.168.1.10".into();
        let ur = robot.capabilities();
        assert!(!ur.steps_in_lockstep && ur.needs_operator_go && ur.one_motion_at_a_time);
        assert_eq!(robot.describe(), "UR5e at 192.168.1.10");
    }

    #[test]
    fn the_opened_arm_states_what_its_configuration_said() {
        let bench = BenchConfig::default_sim();
        let arm = open_bench(&bench).expect("the simulated arm");
        assert_eq!(arm.capabilities(), bench.robot.capabilities());
        assert_eq!(arm.name(), bench.robot.describe());
    }
}
