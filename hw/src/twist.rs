//! TCP twists (velocity commands) and the Cartesian response model of the arm controller.

use std::collections::VecDeque;

use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

use crate::config::ArmConfig;
use crate::error::{HwError, HwResult};
use crate::pose::Pose;

/// A TCP twist in the workspace frame (axes of the robot base): the paper's 6-D action.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist {
    /// Linear velocity of the TCP point, m/s.
    pub linear_mps: DVec3,
    /// Angular velocity, rad/s.
    pub angular_radps: DVec3,
}

impl Twist {
    /// Zero twist: stop.
    pub const ZERO: Self = Self {
        linear_mps: DVec3::ZERO,
        angular_radps: DVec3::ZERO,
    };

    /// From `[vx, vy, vz, wx, wy, wz]`.
    pub fn from_array(a: [f64; 6]) -> Self {
        Self {
            linear_mps: DVec3::new(a[0], a[1], a[2]),
            angular_radps: DVec3::new(a[3], a[4], a[5]),
        }
    }

    /// As `[vx, vy, vz, wx, wy, wz]`.
    pub fn to_array(&self) -> [f64; 6] {
        [
            self.linear_mps.x,
            self.linear_mps.y,
            self.linear_mps.z,
            self.angular_radps.x,
            self.angular_radps.y,
            self.angular_radps.z,
        ]
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.linear_mps.is_finite() && self.angular_radps.is_finite()
    }

    /// The twist when it is finite, else the error a driver reports (nothing is sent then).
    pub fn checked(self, what: &'static str) -> HwResult<Self> {
        if self.is_finite() {
            Ok(self)
        } else {
            Err(HwError::NonFinite {
                what,
                values: self.to_array().to_vec(),
            })
        }
    }

    /// The twist that moves `from` to `to` in `dt_secs` at constant velocity.
    pub fn between(from: &Pose, to: &Pose, dt_secs: f64) -> Self {
        Self {
            linear_mps: (to.position_m - from.position_m) / dt_secs,
            angular_radps: from.rotation_to(to) / dt_secs,
        }
    }
}

/// Clamp the norm of a vector.
pub fn clamp_norm(v: DVec3, max: f64) -> DVec3 {
    let n = v.length();
    if n > max && n > 0.0 { v * (max / n) } else { v }
}

/// Advance a pose by a constant twist over `dt_secs` (angular velocity in the fixed frame).
pub fn integrate_pose(pose: &Pose, twist: &Twist, dt_secs: f64) -> Pose {
    let dq = DQuat::from_scaled_axis(twist.angular_radps * dt_secs);
    Pose {
        position_m: pose.position_m + twist.linear_mps * dt_secs,
        rotation: (dq * pose.rotation).normalize(),
    }
}

/// How the controller turns commanded twists into the actual TCP twist, one servo step at a
/// time: a delay of `latency_servo_steps`, then a first-order lag with time constant
/// `lag_time_constant_secs` whose change per step is limited by the TCP acceleration limits.
/// Used by the simulated arm, and by the safety layer to predict where a command leads.
#[derive(Debug, Clone)]
pub struct TwistResponse {
    delayed: VecDeque<Twist>,
    actual: Twist,
    servo_period_secs: f64,
    lag_alpha: f64,
    max_dv_linear_mps: f64,
    max_dv_angular_radps: f64,
}

impl TwistResponse {
    /// At rest, with an empty (all-stop) delay line.
    pub fn new(cfg: &ArmConfig) -> Self {
        let h = cfg.servo_period_secs;
        let lag_alpha = if cfg.lag_time_constant_secs > 0.0 {
            1.0 - (-h / cfg.lag_time_constant_secs).exp()
        } else {
            1.0
        };
        Self {
            delayed: std::iter::repeat_n(Twist::ZERO, cfg.latency_servo_steps).collect(),
            actual: Twist::ZERO,
            servo_period_secs: h,
            lag_alpha,
            max_dv_linear_mps: cfg.tcp_accel_limit_mps2 * h,
            max_dv_angular_radps: cfg.tcp_angular_accel_limit_radps2 * h,
        }
    }

    /// The actual twist after the last step.
    pub fn actual(&self) -> Twist {
        self.actual
    }

    /// Servo period, seconds.
    pub fn servo_period_secs(&self) -> f64 {
        self.servo_period_secs
    }

    /// True when the arm is at rest and nothing but stops is in the delay line.
    pub fn is_at_rest(&self, tol: f64) -> bool {
        let small = |t: &Twist| t.linear_mps.length() < tol && t.angular_radps.length() < tol;
        small(&self.actual) && self.delayed.iter().all(small)
    }

    /// Forget all motion (after a reset or a protective stop).
    pub fn reset(&mut self) {
        self.actual = Twist::ZERO;
        for t in &mut self.delayed {
            *t = Twist::ZERO;
        }
    }

    /// One servo step with `command` entering the delay line; returns the actual twist.
    pub fn step(&mut self, command: Twist) -> Twist {
        let target = if self.delayed.is_empty() {
            command
        } else {
            self.delayed.push_back(command);
            self.delayed.pop_front().unwrap_or(command)
        };
        let dv = clamp_norm(
            (target.linear_mps - self.actual.linear_mps) * self.lag_alpha,
            self.max_dv_linear_mps,
        );
        let dw = clamp_norm(
            (target.angular_radps - self.actual.angular_radps) * self.lag_alpha,
            self.max_dv_angular_radps,
        );
        self.actual.linear_mps += dv;
        self.actual.angular_radps += dw;
        self.actual
    }
}
