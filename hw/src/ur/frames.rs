//! Between the bench's workspace frame and the controller's base frame.
//!
//! The controller reports `actual_TCP_pose` in the base frame as position and rotation vector
//! (axis × angle). The bench's [`Pose`] is in the workspace frame: origin at the workspace
//! centre, axes parallel to the base, rotation relative to the nominal tool-down orientation
//! (the same convention as the simulator). Twists have the same axes in both frames.

use glam::{DQuat, DVec3};

use crate::pose::Pose;
use crate::sim::nominal_tool_rotation;

/// A controller pose `[x, y, z, rx, ry, rz]` (base frame, metres, rotation vector in radians)
/// as a workspace pose.
pub fn workspace_from_base(tcp_in_base: [f64; 6], centre_in_base_m: DVec3) -> Pose {
    let position = DVec3::new(tcp_in_base[0], tcp_in_base[1], tcp_in_base[2]);
    let rotation = DQuat::from_scaled_axis(DVec3::new(tcp_in_base[3], tcp_in_base[4], tcp_in_base[5]));
    Pose {
        position_m: position - centre_in_base_m,
        rotation: (rotation * nominal_tool_rotation().conjugate()).normalize(),
    }
}

/// A workspace pose as a controller pose `[x, y, z, rx, ry, rz]` in the base frame.
pub fn base_from_workspace(pose: &Pose, centre_in_base_m: DVec3) -> [f64; 6] {
    let p = pose.position_m + centre_in_base_m;
    let r = (pose.rotation * nominal_tool_rotation())
        .normalize()
        .to_scaled_axis();
    [p.x, p.y, p.z, r.x, r.y, r.z]
}
