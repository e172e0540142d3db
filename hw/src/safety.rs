//! The safety layer every command passes through, whatever produced it (tracking policy,
//! learned policy, replayed demonstration).
//!
//! * NaN or infinite commands: the arm is sent a stop and the call returns an error.
//! * Linear and angular speeds are clamped to the TCP speed limits.
//! * Workspace and rotation limits: the layer predicts where a command leads (the command for
//!   one control period, then a stop) with the controller's [`TwistResponse`] model, and
//!   scales the linear and the angular part down (bisection) until the whole predicted motion
//!   stays inside the limits shrunk by a margin. Stopping right away is always admissible by
//!   induction, so a command is never refused, only scaled, and the arm never leaves its limits.

use crate::arm::{ArmCapabilities, RobotArm};
use crate::config::BenchConfig;
use crate::error::{HwError, HwResult};
use crate::limits::{PoseLimits, SpeedLimits};
use crate::pose::Pose;
use crate::twist::{Twist, TwistResponse, clamp_norm, integrate_pose};

/// What the safety layer did to the last command.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SafetyReport {
    /// The command as requested.
    pub requested: Twist,
    /// The command actually sent.
    pub sent: Twist,
    /// Factor applied to the linear part for the workspace limits (1 = untouched).
    pub linear_scale: f64,
    /// Factor applied to the angular part for the rotation limits (1 = untouched).
    pub angular_scale: f64,
    /// True when the speed limits clamped the command.
    pub speed_clamped: bool,
}

/// A [`RobotArm`] wrapper that enforces the bench limits on every command.
#[derive(Debug)]
pub struct SafeArm<A> {
    inner: A,
    limits: PoseLimits,
    guarded: PoseLimits,
    speed: SpeedLimits,
    model: TwistResponse,
    servo_steps: usize,
    max_prediction_steps: usize,
    sent: Twist,
    last: SafetyReport,
}

impl<A: RobotArm> SafeArm<A> {
    /// Wrap `inner` with the limits of `cfg`.
    pub fn new(inner: A, cfg: &BenchConfig) -> Self {
        let limits = PoseLimits::from_config(cfg);
        let guarded = limits.shrunk(
            cfg.workspace.safety_margin_m,
            cfg.workspace.safety_margin_deg.to_radians(),
        );
        let a = &cfg.arm;
        // Long enough to come to rest from full speed: latency + deceleration + 10 lag constants.
        let stop_secs = a.latency_servo_steps as f64 * a.servo_period_secs
            + (a.tcp_speed_limit_mps / a.tcp_accel_limit_mps2)
                .max(a.tcp_angular_speed_limit_radps / a.tcp_angular_accel_limit_radps2)
            + 10.0 * a.lag_time_constant_secs;
        let max_prediction_steps = (stop_secs / a.servo_period_secs).ceil() as usize + 2;
        Self {
            inner,
            limits,
            guarded,
            speed: SpeedLimits::from_config(cfg),
            model: TwistResponse::new(a),
            servo_steps: cfg.servo_steps_per_control(),
            max_prediction_steps,
            sent: Twist::ZERO,
            last: SafetyReport::default(),
        }
    }

    /// The wrapped arm.
    pub fn inner(&self) -> &A {
        &self.inner
    }

    /// The wrapped arm, mutably: for operations that send no motion (re-arming a driver).
    pub fn inner_mut(&mut self) -> &mut A {
        &mut self.inner
    }

    /// The limits the arm is kept in.
    pub fn limits(&self) -> &PoseLimits {
        &self.limits
    }

    /// The speed limits.
    pub fn speed_limits(&self) -> &SpeedLimits {
        &self.speed
    }

    /// What happened to the last command.
    pub fn last_report(&self) -> SafetyReport {
        self.last
    }

    /// Worst violation of the guarded limits along the predicted motion of `command`
    /// (held for one control period, then a stop). `part` selects position or rotation.
    fn predicted_violation(&self, start: &Pose, command: Twist, rotation: bool) -> f64 {
        let mut model = self.model.clone();
        let h = model.servo_period_secs();
        let mut pose = *start;
        let mut worst: f64 = 0.0;
        for i in 0..self.max_prediction_steps {
            let cmd = if i < self.servo_steps {
                command
            } else {
                Twist::ZERO
            };
            let v = model.step(cmd);
            pose = integrate_pose(&pose, &v, h);
            let viol = if rotation {
                self.guarded.rotation_violation_rad(&pose)
            } else {
                self.guarded.position_violation_m(&pose)
            };
            worst = worst.max(viol);
            if i >= self.servo_steps && model.is_at_rest(1e-9) {
                break;
            }
        }
        worst
    }

    /// Largest s in [0, 1] such that `make(s)` does not predict a worse violation than stopping.
    fn admissible_scale(&self, start: &Pose, make: impl Fn(f64) -> Twist, rotation: bool) -> f64 {
        let baseline = self.predicted_violation(start, make(0.0), rotation) + 1e-12;
        if self.predicted_violation(start, make(1.0), rotation) <= baseline {
            return 1.0;
        }
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..24 {
            let mid = 0.5 * (lo + hi);
            if self.predicted_violation(start, make(mid), rotation) <= baseline {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }

    fn send_stop(&mut self) {
        self.sent = Twist::ZERO;
        // Best effort: the error that brought us here is what the caller sees.
        if let Err(e) = self.inner.send_twist(Twist::ZERO) {
            log::error!("stop command failed: {e}");
        }
    }
}

impl<A: RobotArm> RobotArm for SafeArm<A> {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn capabilities(&self) -> ArmCapabilities {
        self.inner.capabilities()
    }

    fn control_period_secs(&self) -> f64 {
        self.inner.control_period_secs()
    }

    fn tcp_pose(&self) -> HwResult<Pose> {
        self.inner.tcp_pose()
    }

    fn send_twist(&mut self, requested: Twist) -> HwResult<Twist> {
        if !requested.is_finite() {
            self.send_stop();
            self.last = SafetyReport {
                requested,
                ..SafetyReport::default()
            };
            return Err(HwError::NonFinite {
                what: "twist command (arm stopped)",
                values: requested.to_array().to_vec(),
            });
        }
        let start = match self.inner.tcp_pose() {
            Ok(p) => p,
            Err(e) => {
                self.send_stop();
                return Err(e);
            }
        };
        let lin = clamp_norm(requested.linear_mps, self.speed.linear_mps);
        let ang = clamp_norm(requested.angular_radps, self.speed.angular_radps);
        let speed_clamped = lin != requested.linear_mps || ang != requested.angular_radps;
        let linear_scale = self.admissible_scale(
            &start,
            |s| Twist {
                linear_mps: lin * s,
                angular_radps: glam::DVec3::ZERO,
            },
            false,
        );
        let angular_scale = self.admissible_scale(
            &start,
            |s| Twist {
                linear_mps: glam::DVec3::ZERO,
                angular_radps: ang * s,
            },
            true,
        );
        let command = Twist {
            linear_mps: lin * linear_scale,
            angular_radps: ang * angular_scale,
        };
        match self.inner.send_twist(command) {
            Ok(sent) => {
                self.sent = sent;
                self.last = SafetyReport {
                    requested,
                    sent,
                    linear_scale,
                    angular_scale,
                    speed_clamped,
                };
                Ok(sent)
            }
            Err(e) => {
                self.send_stop();
                Err(e)
            }
        }
    }

    fn step(&mut self) -> HwResult<()> {
        self.inner.step()?;
        for _ in 0..self.servo_steps {
            self.model.step(self.sent);
        }
        Ok(())
    }

    fn move_to(&mut self, pose: &Pose) -> HwResult<()> {
        pose.validate()?;
        if !self.limits.contains(pose) {
            return Err(HwError::OutsideLimits(self.limits.describe_violation(pose)));
        }
        self.inner.move_to(pose)?;
        self.model.reset();
        self.sent = Twist::ZERO;
        Ok(())
    }
}
