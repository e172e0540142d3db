//! Why a step of a demonstration is infeasible for the robot: its feasibility, the pose axis
//! with the largest residual, and which of the bench's limits the demonstrated motion broke
//! there (speed, acceleration, angle range, workspace).

use fabco_hw::{BenchConfig, Demonstration, Pose, PoseLimits};
use fabco_learning::FeasibilityReport;
use fabco_learning::feasibility::POSE_AXIS_NAMES;
use glam::DVec3;

/// A limit the demonstrated motion broke at a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LimitBreach {
    /// TCP linear speed above the limit.
    LinearSpeed {
        /// Demonstrated, m/s.
        mps: f64,
        /// Limit, m/s.
        limit_mps: f64,
    },
    /// TCP angular speed above the limit.
    AngularSpeed {
        /// Demonstrated, rad/s.
        radps: f64,
        /// Limit, rad/s.
        limit_radps: f64,
    },
    /// TCP linear acceleration above the limit.
    LinearAcceleration {
        /// Demonstrated, m/s².
        mps2: f64,
        /// Limit, m/s².
        limit_mps2: f64,
    },
    /// TCP angular acceleration above the limit.
    AngularAcceleration {
        /// Demonstrated, rad/s².
        radps2: f64,
        /// Limit, rad/s².
        limit_radps2: f64,
    },
    /// A rotation angle outside its range.
    AngleRange {
        /// "rx", "ry" or "rz".
        axis: &'static str,
        /// The angle, degrees.
        angle_deg: f64,
        /// Its limit, degrees (±).
        limit_deg: f64,
    },
    /// The position outside the workspace box.
    Workspace {
        /// How far outside, metres.
        excess_m: f64,
    },
}

impl LimitBreach {
    /// A line for people.
    pub fn describe(&self) -> String {
        match *self {
            Self::LinearSpeed { mps, limit_mps } => {
                format!("speed {:.0} mm/s > limit {:.0} mm/s", mps * 1e3, limit_mps * 1e3)
            }
            Self::AngularSpeed { radps, limit_radps } => format!(
                "rotation speed {:.0}°/s > limit {:.0}°/s",
                radps.to_degrees(),
                limit_radps.to_degrees()
            ),
            Self::LinearAcceleration { mps2, limit_mps2 } => {
                format!("acceleration {mps2:.2} m/s² > limit {limit_mps2:.2} m/s²")
            }
            Self::AngularAcceleration { radps2, limit_radps2 } => format!(
                "angular acceleration {:.0}°/s² > limit {:.0}°/s²",
                radps2.to_degrees(),
                limit_radps2.to_degrees()
            ),
            Self::AngleRange {
                axis,
                angle_deg,
                limit_deg,
            } => format!("angle {axis} {angle_deg:.1}° outside ±{limit_deg:.0}°"),
            Self::Workspace { excess_m } => format!("{:.0} mm outside the workspace", excess_m * 1e3),
        }
    }
}

/// What the feedback view says about one step.
#[derive(Debug, Clone, PartialEq)]
pub struct StepDiagnosis {
    /// The step (pose index).
    pub step: usize,
    /// Its feasibility w.
    pub w: f64,
    /// The pose axis with the largest residual ("x" ... "rz").
    pub worst_axis: &'static str,
    /// The limits the demonstrated motion broke at this step.
    pub breaches: Vec<LimitBreach>,
}

impl StepDiagnosis {
    /// One line per fact, for a tooltip.
    pub fn lines(&self) -> Vec<String> {
        let mut out = vec![
            format!("step {}: w = {:.2}", self.step + 1, self.w),
            format!("worst axis: {}", self.worst_axis),
        ];
        if self.breaches.is_empty() {
            out.push(if self.w < 0.5 {
                "no limit broken: the robot cannot follow this change of motion (its lag and latency)".into()
            } else {
                "within the robot's limits".into()
            });
        }
        out.extend(self.breaches.iter().map(LimitBreach::describe));
        out
    }
}

fn velocity(demo: &Demonstration, t: usize) -> Option<(DVec3, DVec3)> {
    let a = Pose::from_pose6(demo.interface.get(t)?).ok()?;
    let b = Pose::from_pose6(demo.interface.get(t + 1)?).ok()?;
    let dt = demo.control_period_secs;
    Some(((b.position_m - a.position_m) / dt, a.rotation_to(&b) / dt))
}

/// Diagnose pose `step` of a scored demonstration: the transition leaving it (the last pose:
/// the one entering it), against the limits of `bench`.
pub fn diagnose_step(
    bench: &BenchConfig,
    demo: &Demonstration,
    report: &FeasibilityReport,
    step: usize,
) -> Option<StepDiagnosis> {
    let n = report.transition_w.len();
    if n == 0 || step > n {
        return None;
    }
    let t = step.min(n - 1);
    let arm = &bench.arm;
    let dt = demo.control_period_secs;
    let mut breaches = Vec::new();
    if let Some((v, w)) = velocity(demo, t) {
        if v.length() > arm.tcp_speed_limit_mps * 1.001 {
            breaches.push(LimitBreach::LinearSpeed {
                mps: v.length(),
                limit_mps: arm.tcp_speed_limit_mps,
            });
        }
        if w.length() > arm.tcp_angular_speed_limit_radps * 1.001 {
            breaches.push(LimitBreach::AngularSpeed {
                radps: w.length(),
                limit_radps: arm.tcp_angular_speed_limit_radps,
            });
        }
        let before = if t == 0 {
            Some((DVec3::ZERO, DVec3::ZERO))
        } else {
            velocity(demo, t - 1)
        };
        if let Some((v0, w0)) = before {
            let a = (v - v0).length() / dt;
            let alpha = (w - w0).length() / dt;
            if a > arm.tcp_accel_limit_mps2 * 1.001 {
                breaches.push(LimitBreach::LinearAcceleration {
                    mps2: a,
                    limit_mps2: arm.tcp_accel_limit_mps2,
                });
            }
            if alpha > arm.tcp_angular_accel_limit_radps2 * 1.001 {
                breaches.push(LimitBreach::AngularAcceleration {
                    radps2: alpha,
                    limit_radps2: arm.tcp_angular_accel_limit_radps2,
                });
            }
        }
    }
    let limits = PoseLimits::from_config(bench);
    if let Some(p) = demo.interface.get(t + 1).and_then(|p| Pose::from_pose6(p).ok()) {
        let e = p.euler_xyz_rad();
        for (k, axis) in ["rx", "ry", "rz"].into_iter().enumerate() {
            let limit = limits.rotation_limit_rad[k];
            if e[k].abs() > limit {
                breaches.push(LimitBreach::AngleRange {
                    axis,
                    angle_deg: e[k].to_degrees(),
                    limit_deg: limit.to_degrees(),
                });
            }
        }
        let excess = limits.position_violation_m(&p);
        if excess > 0.0 {
            breaches.push(LimitBreach::Workspace { excess_m: excess });
        }
    }
    Some(StepDiagnosis {
        step,
        w: report.pose_w.get(step).copied().unwrap_or(f64::NAN),
        worst_axis: report.worst_axis(t).map_or("-", |k| POSE_AXIS_NAMES[k]),
        breaches,
    })
}
