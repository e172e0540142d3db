//! Calibration between the motion-capture frame and the robot base: point pairs (the robot
//! carries a marker to N poses; the same point is read in both frames), a least-squares rigid
//! fit (Horn's closed form with unit quaternions, equivalent to Kabsch / Umeyama without
//! scale), the residual of every pair, and a refusal when the points cannot fix a rotation.

use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

use crate::error::{HwError, HwResult};

/// One point seen in both frames, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PointPair {
    /// The marker in the motion-capture frame.
    pub in_mocap_m: [f64; 3],
    /// The same point in the robot base frame (from the arm's forward kinematics).
    pub in_base_m: [f64; 3],
}

/// `p_base = rotation * p_mocap + translation`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BaseFromMocap {
    /// Rotation as a unit quaternion `[x, y, z, w]`.
    pub rotation_xyzw: [f64; 4],
    /// Translation, metres.
    pub translation_m: [f64; 3],
}

impl BaseFromMocap {
    /// No rotation, no translation (the simulated bench's frames coincide).
    pub const IDENTITY: Self = Self {
        rotation_xyzw: [0.0, 0.0, 0.0, 1.0],
        translation_m: [0.0; 3],
    };

    /// The rotation.
    pub fn rotation(&self) -> DQuat {
        DQuat::from_array(self.rotation_xyzw).normalize()
    }

    /// Map a point from the motion-capture frame to the base frame.
    pub fn apply(&self, p_mocap_m: DVec3) -> DVec3 {
        self.rotation() * p_mocap_m + DVec3::from_array(self.translation_m)
    }
}

/// The fit and how well it explains every pair.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RigidFit {
    /// The transform.
    pub base_from_mocap: BaseFromMocap,
    /// |T(p_mocap) - p_base| per pair, metres.
    pub residuals_m: Vec<f64>,
    /// Root mean square of the residuals, metres.
    pub rms_m: f64,
    /// Largest residual, metres.
    pub max_residual_m: f64,
}

impl RigidFit {
    /// Refuse a fit whose largest residual exceeds `bound_m` (a marker that slipped, a pair
    /// read at the wrong pose).
    pub fn accept(self, bound_m: f64) -> HwResult<Self> {
        if self.max_residual_m > bound_m {
            let worst = self
                .residuals_m
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .map_or(0, |(i, _)| i);
            return Err(HwError::Calibration(format!(
                "pair {} is {:.1} mm off the fit (bound {:.1} mm, rms {:.1} mm): check that marker and pose",
                worst + 1,
                self.max_residual_m * 1e3,
                bound_m * 1e3,
                self.rms_m * 1e3
            )));
        }
        Ok(self)
    }
}

/// Eigen-decomposition of a symmetric matrix by cyclic Jacobi rotations: (eigenvalues,
/// eigenvectors as columns).
fn jacobi_eigen<const N: usize>(mut a: [[f64; N]; N]) -> ([f64; N], [[f64; N]; N]) {
    let mut v = [[0.0; N]; N];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for _sweep in 0..100 {
        let off: f64 = (0..N)
            .flat_map(|i| (0..N).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        if off < 1e-30 {
            break;
        }
        for p in 0..N {
            for q in p + 1..N {
                if a[p][q].abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..N {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..N {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for row in &mut v {
                    let (vkp, vkq) = (row[p], row[q]);
                    row[p] = c * vkp - s * vkq;
                    row[q] = s * vkp + c * vkq;
                }
            }
        }
    }
    (std::array::from_fn(|i| a[i][i]), v)
}

/// The least-squares rigid transform taking the motion-capture points onto the base points.
/// Needs at least three pairs that are not collinear (the spread of the points across their
/// second axis must be at least `min_spread_m`, e.g. 0.02 m).
pub fn fit_rigid(pairs: &[PointPair], min_spread_m: f64) -> HwResult<RigidFit> {
    if pairs.len() < 3 {
        return Err(HwError::Calibration(format!(
            "{} point pair(s): a rigid fit needs at least 3 that are not on one line",
            pairs.len()
        )));
    }
    for (i, p) in pairs.iter().enumerate() {
        if !p.in_mocap_m.iter().chain(&p.in_base_m).all(|v| v.is_finite()) {
            return Err(HwError::Calibration(format!(
                "pair {} has a non-finite coordinate",
                i + 1
            )));
        }
    }
    let n = pairs.len() as f64;
    let a: Vec<DVec3> = pairs.iter().map(|p| DVec3::from_array(p.in_mocap_m)).collect();
    let b: Vec<DVec3> = pairs.iter().map(|p| DVec3::from_array(p.in_base_m)).collect();
    let ca = a.iter().sum::<DVec3>() / n;
    let cb = b.iter().sum::<DVec3>() / n;
    // Spread of the motion-capture points: the second principal axis must be long enough,
    // else the rotation about the points' line is not determined.
    let mut cov = [[0.0; 3]; 3];
    for p in &a {
        let d = (*p - ca).to_array();
        for i in 0..3 {
            for j in 0..3 {
                cov[i][j] += d[i] * d[j] / n;
            }
        }
    }
    let (mut spread, _) = jacobi_eigen(cov);
    spread.sort_by(|x, y| y.total_cmp(x));
    let second_m = spread[1].max(0.0).sqrt();
    if second_m < min_spread_m {
        return Err(HwError::Calibration(format!(
            "the points are (nearly) collinear: they spread {:.1} mm across their line, at least {:.1} mm needed; add poses off the line",
            second_m * 1e3,
            min_spread_m * 1e3
        )));
    }
    // Horn: the quaternion is the eigenvector of the largest eigenvalue of N(S).
    let mut s = [[0.0; 3]; 3];
    for (p, q) in a.iter().zip(&b) {
        let (da, db) = ((*p - ca).to_array(), (*q - cb).to_array());
        for i in 0..3 {
            for j in 0..3 {
                s[i][j] += da[i] * db[j];
            }
        }
    }
    let [[sxx, sxy, sxz], [syx, syy, syz], [szx, szy, szz]] = s;
    let nm = [
        [sxx + syy + szz, syz - szy, szx - sxz, sxy - syx],
        [syz - szy, sxx - syy - szz, sxy + syx, szx + sxz],
        [szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy],
        [sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz],
    ];
    let (values, vectors) = jacobi_eigen(nm);
    let best = (0..4)
        .max_by(|&i, &j| values[i].total_cmp(&values[j]))
        .unwrap_or(0);
    // Horn's quaternion is (w, x, y, z).
    let q = DQuat::from_xyzw(
        vectors[1][best],
        vectors[2][best],
        vectors[3][best],
        vectors[0][best],
    )
    .normalize();
    let t = cb - q * ca;
    let base_from_mocap = BaseFromMocap {
        rotation_xyzw: q.to_array(),
        translation_m: t.to_array(),
    };
    let residuals_m: Vec<f64> = a
        .iter()
        .zip(&b)
        .map(|(p, q)| (base_from_mocap.apply(*p) - *q).length())
        .collect();
    let rms_m = (residuals_m.iter().map(|r| r * r).sum::<f64>() / n).sqrt();
    let max_residual_m = residuals_m.iter().copied().fold(0.0, f64::max);
    Ok(RigidFit {
        base_from_mocap,
        residuals_m,
        rms_m,
        max_residual_m,
    })
}

/// Poses at which the arm carries the marker for a calibration: the corners of a box inside
/// the workspace (`inset` of its half-size from each face) and its centre, tool down.
pub fn calibration_poses(bench: &crate::config::BenchConfig, inset: f64) -> Vec<crate::pose::Pose> {
    let half = DVec3::from_array(bench.workspace.size_m) * 0.5 * (1.0 - inset).clamp(0.1, 1.0);
    let mut poses = vec![crate::pose::Pose::IDENTITY];
    for k in 0..8 {
        let s = |bit: usize| if k & (1 << bit) != 0 { 1.0 } else { -1.0 };
        poses.push(crate::pose::Pose {
            position_m: DVec3::new(s(0) * half.x, s(1) * half.y, s(2) * half.z),
            rotation: DQuat::IDENTITY,
        });
    }
    poses
}

/// Collect point pairs: the arm moves to each pose, stops, and the marker's position is
/// averaged over `frames` frames of the tracked rigid body (`body_id`) in Motive's frame; the
/// same point in the base frame comes from the arm (`marker_in_base` of its TCP pose).
/// `keep_going` is asked before each pose (the operator may stop); the pairs so far are
/// returned then.
pub fn collect_pairs<A: crate::arm::RobotArm>(
    arm: &mut A,
    tracker: &mut crate::natnet::NatNetClient,
    body_id: i32,
    poses: &[crate::pose::Pose],
    frames: usize,
    marker_in_base: &dyn Fn(&crate::pose::Pose) -> DVec3,
    keep_going: &mut dyn FnMut(usize) -> bool,
) -> HwResult<Vec<PointPair>> {
    let mut pairs = Vec::with_capacity(poses.len());
    for (i, pose) in poses.iter().enumerate() {
        if !keep_going(i) {
            break;
        }
        arm.move_to(pose)?;
        arm.stop()?;
        let tcp = arm.tcp_pose()?;
        // Frames sent while the arm moved are not of this pose; then let a few pass (latency).
        tracker.drain()?;
        for _ in 0..frames.min(30) {
            tracker.next_data_frame()?;
        }
        let mut sum = DVec3::ZERO;
        let mut seen = 0usize;
        let mut tries = 0usize;
        while seen < frames {
            tries += 1;
            if tries > 20 * frames.max(1) {
                return Err(HwError::Calibration(format!(
                    "the marker was not tracked at pose {} ({seen} of {frames} frames)",
                    i + 1
                )));
            }
            let f = tracker.next_data_frame()?;
            if let Some(b) = f
                .rigid_bodies
                .iter()
                .find(|b| b.id == body_id && b.tracking_valid)
            {
                sum += DVec3::new(
                    f64::from(b.position_m[0]),
                    f64::from(b.position_m[1]),
                    f64::from(b.position_m[2]),
                );
                seen += 1;
            }
        }
        pairs.push(PointPair {
            in_mocap_m: (sum / seen as f64).to_array(),
            in_base_m: marker_in_base(&tcp).to_array(),
        });
    }
    Ok(pairs)
}
