//! A simulated UR5e under TCP velocity control.
//!
//! Each control period is integrated in servo steps: the commanded twist passes the
//! controller's [`TwistResponse`] (latency, first-order lag, TCP acceleration limits), is mapped
//! to joint rates by damped least squares, joint speed and acceleration limits scale the joint
//! rates (uniformly, so the direction is kept), and the joints are integrated. The pose comes
//! from forward kinematics, so it is exactly what the joints say.

use glam::{DQuat, DVec3};

use crate::arm::{ArmCapabilities, RobotArm};
use crate::config::{ArmConfig, BenchConfig};
use crate::error::HwResult;
use crate::kinematics::{Joints, Kinematics, TcpInBase};
use crate::pose::Pose;
use crate::twist::{Twist, TwistResponse};

/// Orientation of the TCP in the base frame when the workspace rotation is zero: tool z down.
pub fn nominal_tool_rotation() -> DQuat {
    DQuat::from_rotation_x(std::f64::consts::PI)
}

/// The simulated arm.
#[derive(Debug, Clone)]
pub struct SimArm {
    arm: ArmConfig,
    kin: Kinematics,
    centre_in_base_m: DVec3,
    servo_steps: usize,
    /// Joint solution at the workspace centre: the seed of every reset, so that every pose is
    /// reached in the same (elbow-up, wrist-down) branch.
    home_joints_rad: Joints,
    joints_rad: Joints,
    joint_rates_radps: Joints,
    response: TwistResponse,
    command: Twist,
    time_secs: f64,
}

impl SimArm {
    /// A simulated arm resting at the workspace centre.
    pub fn new(cfg: &BenchConfig) -> HwResult<Self> {
        let mut arm = Self {
            arm: cfg.arm.clone(),
            kin: Kinematics::new(&cfg.arm),
            centre_in_base_m: DVec3::from_array(cfg.workspace.centre_in_base_m),
            servo_steps: cfg.servo_steps_per_control(),
            home_joints_rad: cfg.arm.dh.ik_seed_rad,
            joints_rad: cfg.arm.dh.ik_seed_rad,
            joint_rates_radps: [0.0; 6],
            response: TwistResponse::new(&cfg.arm),
            command: Twist::ZERO,
            time_secs: 0.0,
        };
        arm.move_to(&Pose::IDENTITY)?;
        arm.home_joints_rad = arm.joints_rad;
        Ok(arm)
    }

    /// Joint angles, radians.
    pub fn joints_rad(&self) -> Joints {
        self.joints_rad
    }

    /// Simulated time, seconds.
    pub fn time_secs(&self) -> f64 {
        self.time_secs
    }

    /// The actual TCP twist of the controller model.
    pub fn actual_twist(&self) -> Twist {
        self.response.actual()
    }

    fn pose_from_base(&self, tcp: &TcpInBase) -> Pose {
        Pose {
            position_m: tcp.position_m - self.centre_in_base_m,
            rotation: (tcp.rotation * nominal_tool_rotation().conjugate()).normalize(),
        }
    }

    fn base_from_pose(&self, pose: &Pose) -> TcpInBase {
        TcpInBase {
            position_m: pose.position_m + self.centre_in_base_m,
            rotation: (pose.rotation * nominal_tool_rotation()).normalize(),
        }
    }

    /// Stop dead (a protective stop): no joint motion, the command and the controller's
    /// pending response cleared.
    pub fn halt(&mut self) {
        self.joint_rates_radps = [0.0; 6];
        self.response.reset();
        self.command = Twist::ZERO;
    }

    /// Advance one servo period with the current command ([`RobotArm::step`] is
    /// `servo_steps_per_control` of these); the UR twin ticks the arm with it.
    pub fn step_servo(&mut self) {
        let h = self.arm.servo_period_secs;
        let twist = self.response.step(self.command);
        // Midpoint rule: joint rates that realise the twist over the whole servo step, not
        // only at its start (explicit Euler drifts by (w h)^2 per step, which adds up).
        let tw = twist.to_array();
        let qd_start = self
            .kin
            .dls_joint_rates(&self.joints_rad, &tw, self.arm.dls_damping);
        let q_mid: Joints = std::array::from_fn(|k| self.joints_rad[k] + 0.5 * h * qd_start[k]);
        let mut qd = self.kin.dls_joint_rates(&q_mid, &tw, self.arm.dls_damping);
        // Joint speed limits: scale all rates together.
        let speed_scale = (0..6)
            .map(|k| self.arm.joint_speed_limit_radps[k] / qd[k].abs().max(1e-12))
            .fold(1.0_f64, f64::min);
        // Joint acceleration limits: scale the change of rates together.
        let accel_scale = (0..6)
            .map(|k| {
                let dqd = (qd[k] * speed_scale - self.joint_rates_radps[k]).abs();
                self.arm.joint_accel_limit_radps2[k] * h / dqd.max(1e-12)
            })
            .fold(1.0_f64, f64::min);
        for k in 0..6 {
            let target = qd[k] * speed_scale;
            qd[k] = self.joint_rates_radps[k] + (target - self.joint_rates_radps[k]) * accel_scale;
            self.joints_rad[k] += qd[k] * h;
        }
        self.joint_rates_radps = qd;
        self.time_secs += h;
    }
}

impl SimArm {
    /// Its name.
    pub const NAME: &str = "simulated UR5e";

    /// In this process, stepped by the caller: no operator, no connection, no clock.
    pub const CAPABILITIES: ArmCapabilities = ArmCapabilities {
        needs_operator_go: false,
        steps_in_lockstep: true,
        one_motion_at_a_time: false,
    };
}

impl RobotArm for SimArm {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn capabilities(&self) -> ArmCapabilities {
        Self::CAPABILITIES
    }

    fn control_period_secs(&self) -> f64 {
        self.arm.control_period_secs
    }

    fn tcp_pose(&self) -> HwResult<Pose> {
        let pose = self.pose_from_base(&self.kin.tcp_in_base(&self.joints_rad));
        pose.validate()?;
        Ok(pose)
    }

    fn send_twist(&mut self, twist: Twist) -> HwResult<Twist> {
        // A malformed command leaves the arm stopping, not holding the last command.
        self.command = Twist::ZERO;
        self.command = twist.checked("twist command")?;
        Ok(twist)
    }

    fn step(&mut self) -> HwResult<()> {
        for _ in 0..self.servo_steps {
            self.step_servo();
        }
        Ok(())
    }

    fn move_to(&mut self, pose: &Pose) -> HwResult<()> {
        pose.validate()?;
        let target = self.base_from_pose(pose);
        let q = self.kin.inverse(&target, &self.home_joints_rad)?;
        self.joints_rad = q;
        self.joint_rates_radps = [0.0; 6];
        self.response.reset();
        self.command = Twist::ZERO;
        Ok(())
    }
}
