//! The bench's limits: the workspace box, the rotation limits and the TCP speed limits.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::config::BenchConfig;
use crate::pose::Pose;

/// Workspace and rotation limits in the workspace frame (symmetric about the centre).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoseLimits {
    /// Half the box size along x, y, z, metres.
    pub half_size_m: DVec3,
    /// Limits of the fixed-axis Euler angles, radians.
    pub rotation_limit_rad: DVec3,
}

impl PoseLimits {
    /// The limits of a bench configuration.
    pub fn from_config(cfg: &BenchConfig) -> Self {
        Self {
            half_size_m: DVec3::from_array(cfg.workspace.size_m) * 0.5,
            rotation_limit_rad: DVec3::from_array(cfg.workspace.rotation_limit_deg).map(f64::to_radians),
        }
    }

    /// The same limits moved inwards by the given margins.
    pub fn shrunk(&self, margin_m: f64, margin_rad: f64) -> Self {
        Self {
            half_size_m: self.half_size_m - DVec3::splat(margin_m),
            rotation_limit_rad: self.rotation_limit_rad - DVec3::splat(margin_rad),
        }
    }

    /// How far the position is outside the box, metres (0 inside).
    pub fn position_violation_m(&self, pose: &Pose) -> f64 {
        let excess = pose.position_m.abs() - self.half_size_m;
        excess.max_element().max(0.0)
    }

    /// How far the rotation is outside the angle limits, radians (0 inside).
    pub fn rotation_violation_rad(&self, pose: &Pose) -> f64 {
        let excess = pose.euler_xyz_rad().abs() - self.rotation_limit_rad;
        excess.max_element().max(0.0)
    }

    /// True when the pose is inside both limits (a NaN pose is never inside).
    pub fn contains(&self, pose: &Pose) -> bool {
        pose.position_m.is_finite()
            && pose.rotation.is_finite()
            && self.position_violation_m(pose) == 0.0
            && self.rotation_violation_rad(pose) == 0.0
    }

    /// Describe what is violated, for error messages.
    pub fn describe_violation(&self, pose: &Pose) -> String {
        let e = pose.euler_xyz_rad();
        format!(
            "position {:.1?} mm (limits ±{:.1?} mm), rotation {:.1?} deg (limits ±{:.1?} deg)",
            (pose.position_m * 1000.0).to_array(),
            (self.half_size_m * 1000.0).to_array(),
            e.map(f64::to_degrees).to_array(),
            self.rotation_limit_rad.map(f64::to_degrees).to_array(),
        )
    }

    /// The nearest pose inside the limits (position clamped per axis, Euler angles clamped).
    pub fn clamp(&self, pose: &Pose) -> Pose {
        let p = pose.position_m.clamp(-self.half_size_m, self.half_size_m);
        let e = pose
            .euler_xyz_rad()
            .clamp(-self.rotation_limit_rad, self.rotation_limit_rad);
        Pose::from_position_euler(p, e)
    }
}

/// Norm limits of the TCP twist.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpeedLimits {
    /// Linear speed limit, m/s.
    pub linear_mps: f64,
    /// Angular speed limit, rad/s.
    pub angular_radps: f64,
}

impl SpeedLimits {
    /// The limits of a bench configuration.
    pub fn from_config(cfg: &BenchConfig) -> Self {
        Self {
            linear_mps: cfg.arm.tcp_speed_limit_mps,
            angular_radps: cfg.arm.tcp_angular_speed_limit_radps,
        }
    }
}
