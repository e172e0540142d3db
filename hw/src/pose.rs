//! Poses of the tool centre point (TCP) and their 6-D form.
//!
//! Inside the crate a rotation is a unit quaternion. The paper's 6-D pose is position (m)
//! followed by Euler angles (rad). **Convention:** `euler_xyz_rad = [rx, ry, rz]` are
//! rotations about the *fixed* workspace axes x, then y, then z (roll-pitch-yaw), so that
//! `R = Rz(rz) * Ry(ry) * Rx(rx)`. Angles of a trajectory are unwrapped with
//! [`unwrap_angles`] so that consecutive samples never jump by 2π.
//!
//! Frames: a [`Pose`] is the TCP in the *workspace frame*: origin at the workspace centre,
//! axes parallel to the robot base, and the rotation measured relative to the nominal tool
//! orientation (tool pointing down). The limits of the paper (±30°, ±30°, ±45°) apply to
//! these Euler angles.

use glam::{DQuat, DVec3, EulerRot};
use serde::{Deserialize, Serialize};

use crate::error::{HwResult, ensure_finite};

/// Number of values in a 6-D pose or a 6-D twist.
pub const POSE_DIM: usize = 6;

/// A 6-D pose `[x_m, y_m, z_m, rx_rad, ry_rad, rz_rad]` (see the module docs for the convention).
pub type Pose6 = [f64; POSE_DIM];

/// The TCP pose in the workspace frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// TCP position in the workspace frame, metres.
    pub position_m: DVec3,
    /// TCP rotation relative to the nominal tool orientation, expressed in the workspace frame.
    pub rotation: DQuat,
}

impl Default for Pose {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Pose {
    /// The workspace centre with the nominal orientation.
    pub const IDENTITY: Self = Self {
        position_m: DVec3::ZERO,
        rotation: DQuat::IDENTITY,
    };

    /// A pose from a position and fixed-axis x-y-z Euler angles.
    pub fn from_position_euler(position_m: DVec3, euler_xyz_rad: DVec3) -> Self {
        Self {
            position_m,
            rotation: DQuat::from_euler(EulerRot::ZYX, euler_xyz_rad.z, euler_xyz_rad.y, euler_xyz_rad.x),
        }
    }

    /// Fixed-axis x-y-z Euler angles `[rx, ry, rz]` in radians, each in (-π, π].
    pub fn euler_xyz_rad(&self) -> DVec3 {
        let (z, y, x) = self.rotation.to_euler(EulerRot::ZYX);
        DVec3::new(x, y, z)
    }

    /// The paper's 6-D pose.
    pub fn to_pose6(&self) -> Pose6 {
        let e = self.euler_xyz_rad();
        [
            self.position_m.x,
            self.position_m.y,
            self.position_m.z,
            e.x,
            e.y,
            e.z,
        ]
    }

    /// Parse a 6-D pose; NaN or infinity is an error.
    pub fn from_pose6(p: &Pose6) -> HwResult<Self> {
        ensure_finite("6-D pose", p)?;
        Ok(Self::from_position_euler(
            DVec3::new(p[0], p[1], p[2]),
            DVec3::new(p[3], p[4], p[5]),
        ))
    }

    /// Check that position and rotation are finite and the quaternion has unit length.
    pub fn validate(&self) -> HwResult<()> {
        ensure_finite("pose position", &self.position_m.to_array())?;
        ensure_finite("pose rotation", &self.rotation.to_array())?;
        let n = self.rotation.length();
        if (n - 1.0).abs() > 1e-6 {
            return Err(crate::HwError::NonFinite {
                what: "pose rotation (not a unit quaternion)",
                values: self.rotation.to_array().to_vec(),
            });
        }
        Ok(())
    }

    /// Rotation vector (axis * angle, rad, workspace frame) that takes `self` to `other`.
    pub fn rotation_to(&self, other: &Pose) -> DVec3 {
        let mut d = other.rotation * self.rotation.conjugate();
        if d.w < 0.0 {
            d = -d;
        }
        d.to_scaled_axis()
    }

    /// Euclidean distance between positions, metres.
    pub fn distance_m(&self, other: &Pose) -> f64 {
        self.position_m.distance(other.position_m)
    }

    /// Interpolate position linearly and rotation by slerp, `s` in [0, 1].
    pub fn lerp(&self, other: &Pose, s: f64) -> Pose {
        Pose {
            position_m: self.position_m.lerp(other.position_m, s),
            rotation: self.rotation.slerp(other.rotation, s).normalize(),
        }
    }
}

/// Make the Euler angles (indices 3..6) of a pose sequence continuous: each angle is shifted
/// by a multiple of 2π so that it differs from its predecessor by at most π.
pub fn unwrap_angles(poses: &mut [Pose6]) {
    use std::f64::consts::TAU;
    for i in 1..poses.len() {
        for k in 3..POSE_DIM {
            let prev = poses[i - 1][k];
            let mut cur = poses[i][k];
            let turns = ((prev - cur) / TAU).round();
            cur += turns * TAU;
            poses[i][k] = cur;
        }
    }
}

/// Convert a pose sequence to unwrapped 6-D poses.
pub fn to_unwrapped_pose6(poses: &[Pose]) -> Vec<Pose6> {
    let mut out: Vec<Pose6> = poses.iter().map(Pose::to_pose6).collect();
    unwrap_angles(&mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose6_round_trip_keeps_the_rotation() {
        let e = DVec3::new(0.3, -0.4, 0.7);
        let p = Pose::from_position_euler(DVec3::new(0.1, -0.2, 0.05), e);
        let six = p.to_pose6();
        assert!((six[3] - e.x).abs() < 1e-12);
        assert!((six[4] - e.y).abs() < 1e-12);
        assert!((six[5] - e.z).abs() < 1e-12);
        let back = Pose::from_pose6(&six).expect("finite");
        assert!(back.rotation.angle_between(p.rotation) < 1e-7);
    }

    #[test]
    fn convention_is_fixed_axis_xyz() {
        // A pure rotation about x by 90 deg maps y to z.
        let p = Pose::from_position_euler(DVec3::ZERO, DVec3::new(std::f64::consts::FRAC_PI_2, 0.0, 0.0));
        let y = p.rotation * DVec3::Y;
        assert!((y - DVec3::Z).length() < 1e-12);
        // rz applied after rx about the fixed z axis.
        let p = Pose::from_position_euler(
            DVec3::ZERO,
            DVec3::new(std::f64::consts::FRAC_PI_2, 0.0, std::f64::consts::FRAC_PI_2),
        );
        // y --rx--> z --rz--> z
        assert!((p.rotation * DVec3::Y - DVec3::Z).length() < 1e-12);
        // x --rx--> x --rz--> y
        assert!((p.rotation * DVec3::X - DVec3::Y).length() < 1e-12);
    }

    #[test]
    fn nan_pose_is_rejected() {
        let err = Pose::from_pose6(&[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]).unwrap_err();
        assert!(err.to_string().contains("non-finite"), "{err}");
    }

    #[test]
    fn unwrapping_removes_two_pi_jumps() {
        let mut seq: Vec<Pose6> = [3.0, 3.1, -3.1, -3.0, 3.1]
            .iter()
            .map(|&a| [0.0, 0.0, 0.0, 0.0, 0.0, a])
            .collect();
        unwrap_angles(&mut seq);
        for w in seq.windows(2) {
            assert!((w[1][5] - w[0][5]).abs() < 0.3, "{seq:?}");
        }
        assert!((seq[2][5] - (-3.1 + std::f64::consts::TAU)).abs() < 1e-12);
    }
}
