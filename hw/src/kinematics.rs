//! Serial-arm kinematics from standard Denavit-Hartenberg parameters (the UR5e by default):
//! forward kinematics, the geometric Jacobian at the TCP, damped least squares and
//! numerical inverse kinematics.

use glam::{DMat3, DMat4, DQuat, DVec3};

use crate::config::ArmConfig;
use crate::error::{HwError, HwResult};

/// Joint angles of a 6-joint arm, radians.
pub type Joints = [f64; 6];

/// Kinematic model: DH chain plus the TCP offset in the flange frame.
#[derive(Debug, Clone)]
pub struct Kinematics {
    d_m: [f64; 6],
    a_m: [f64; 6],
    alpha_rad: [f64; 6],
    tcp_in_flange_m: DVec3,
}

/// The TCP in the robot base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TcpInBase {
    /// Position, metres.
    pub position_m: DVec3,
    /// Orientation of the TCP frame.
    pub rotation: DQuat,
}

impl Kinematics {
    /// Build from the arm configuration.
    pub fn new(cfg: &ArmConfig) -> Self {
        Self {
            d_m: cfg.dh.d_m,
            a_m: cfg.dh.a_m,
            alpha_rad: cfg.dh.alpha_rad,
            tcp_in_flange_m: DVec3::from_array(cfg.tcp_in_flange_m),
        }
    }

    fn link(&self, i: usize, theta: f64) -> DMat4 {
        DMat4::from_rotation_z(theta)
            * DMat4::from_translation(DVec3::new(self.a_m[i], 0.0, self.d_m[i]))
            * DMat4::from_rotation_x(self.alpha_rad[i])
    }

    /// Frames `T_base_from_link_i` for i = 0..=6 (index 0 is the base itself).
    fn frames(&self, q: &Joints) -> [DMat4; 7] {
        let mut out = [DMat4::IDENTITY; 7];
        for i in 0..6 {
            out[i + 1] = out[i] * self.link(i, q[i]);
        }
        out
    }

    /// Forward kinematics of the TCP.
    pub fn tcp_in_base(&self, q: &Joints) -> TcpInBase {
        let flange = self.frames(q)[6];
        let position_m = flange.transform_point3(self.tcp_in_flange_m);
        let rotation = DQuat::from_mat3(&DMat3::from_mat4(flange)).normalize();
        TcpInBase { position_m, rotation }
    }

    /// Geometric Jacobian at the TCP in the base frame: rows vx, vy, vz, wx, wy, wz.
    pub fn jacobian(&self, q: &Joints) -> [[f64; 6]; 6] {
        let frames = self.frames(q);
        let tcp = frames[6].transform_point3(self.tcp_in_flange_m);
        let mut j = [[0.0; 6]; 6];
        for (i, frame) in frames.iter().take(6).enumerate() {
            let z = frame.z_axis.truncate();
            let o = frame.w_axis.truncate();
            let v = z.cross(tcp - o);
            for r in 0..3 {
                j[r][i] = v[r];
                j[r + 3][i] = z[r];
            }
        }
        j
    }

    /// Joint rates for a TCP twist (base frame) by damped least squares:
    /// `qd = Jᵀ (J Jᵀ + λ² I)⁻¹ v`.
    pub fn dls_joint_rates(&self, q: &Joints, twist: &[f64; 6], damping: f64) -> Joints {
        let j = self.jacobian(q);
        let mut a = [[0.0; 6]; 6];
        for r in 0..6 {
            for c in 0..6 {
                a[r][c] = (0..6).map(|k| j[r][k] * j[c][k]).sum::<f64>();
            }
            a[r][r] += damping * damping;
        }
        let y = solve6(a, *twist);
        let mut qd = [0.0; 6];
        for (k, qd_k) in qd.iter_mut().enumerate() {
            *qd_k = (0..6).map(|r| j[r][k] * y[r]).sum();
        }
        qd
    }

    /// Numerical inverse kinematics from `seed`: damped least squares with a step limit,
    /// which converges from far-away seeds where plain Newton steps diverge.
    pub fn inverse(&self, target: &TcpInBase, seed: &Joints) -> HwResult<Joints> {
        let mut q = *seed;
        let mut residual = f64::INFINITY;
        for _ in 0..2000 {
            let cur = self.tcp_in_base(&q);
            let dp = target.position_m - cur.position_m;
            let mut dr = target.rotation * cur.rotation.conjugate();
            if dr.w < 0.0 {
                dr = -dr;
            }
            let dw = dr.to_scaled_axis();
            residual = dp.length() + dw.length();
            if residual < 1e-11 {
                return Ok(q);
            }
            let e = [dp.x, dp.y, dp.z, dw.x, dw.y, dw.z];
            let damping = if residual > 1e-3 { 0.05 } else { 1e-4 };
            let mut dq = self.dls_joint_rates(&q, &e, damping);
            let norm = dq.iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm > 0.2 {
                dq = dq.map(|v| v * 0.2 / norm);
            }
            for k in 0..6 {
                q[k] += dq[k];
            }
        }
        if residual < 1e-7 {
            Ok(q)
        } else {
            Err(HwError::Unreachable { residual })
        }
    }
}

/// Solve a 6x6 linear system by Gaussian elimination with partial pivoting.
/// The matrix is symmetric positive definite in every use here (J Jᵀ + λ² I).
pub(crate) fn solve6(mut a: [[f64; 6]; 6], mut b: [f64; 6]) -> [f64; 6] {
    for col in 0..6 {
        let pivot = (col..6)
            .max_by(|&x, &y| a[x][col].abs().total_cmp(&a[y][col].abs()))
            .unwrap_or(col);
        a.swap(col, pivot);
        b.swap(col, pivot);
        let p = a[col][col];
        if p.abs() < 1e-300 {
            continue;
        }
        for row in col + 1..6 {
            let f = a[row][col] / p;
            if f != 0.0 {
                for k in col..6 {
                    a[row][k] -= f * a[col][k];
                }
                b[row] -= f * b[col];
            }
        }
    }
    let mut x = [0.0; 6];
    for row in (0..6).rev() {
        let s: f64 = (row + 1..6).map(|k| a[row][k] * x[k]).sum();
        x[row] = if a[row][row].abs() < 1e-300 {
            0.0
        } else {
            (b[row] - s) / a[row][row]
        };
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::BenchConfig;

    fn kin() -> (Kinematics, Joints) {
        let cfg = BenchConfig::default_sim();
        (Kinematics::new(&cfg.arm), cfg.arm.dh.ik_seed_rad)
    }

    #[test]
    fn zero_configuration_matches_ur5e_geometry() {
        let cfg = BenchConfig::default_sim();
        let mut arm = cfg.arm.clone();
        arm.tcp_in_flange_m = [0.0; 3];
        let k = Kinematics::new(&arm);
        let t = k.tcp_in_base(&[0.0; 6]);
        // UR5e at zero: flange at x = a2 + a3, y = -(d4 + d6), z = d1 - d5.
        let expect = DVec3::new(-0.425 - 0.3922, -(0.1333 + 0.0996), 0.1625 - 0.0997);
        assert!((t.position_m - expect).length() < 1e-9, "{:?}", t.position_m);
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let (k, q) = kin();
        let j = k.jacobian(&q);
        let h = 1e-7;
        for c in 0..6 {
            let mut qp = q;
            qp[c] += h;
            let a = k.tcp_in_base(&q);
            let b = k.tcp_in_base(&qp);
            let dv = (b.position_m - a.position_m) / h;
            let mut dr = b.rotation * a.rotation.conjugate();
            if dr.w < 0.0 {
                dr = -dr;
            }
            let dw = dr.to_scaled_axis() / h;
            for r in 0..3 {
                assert!((j[r][c] - dv[r]).abs() < 1e-5, "v {r} {c}");
                assert!((j[r + 3][c] - dw[r]).abs() < 1e-5, "w {r} {c}");
            }
        }
    }

    #[test]
    fn inverse_kinematics_reaches_forward_kinematics() {
        let (k, seed) = kin();
        let mut q = seed;
        q[0] += 0.2;
        q[2] -= 0.3;
        q[4] += 0.1;
        let target = k.tcp_in_base(&q);
        let sol = k.inverse(&target, &seed).expect("reachable");
        let got = k.tcp_in_base(&sol);
        assert!((got.position_m - target.position_m).length() < 1e-8);
        assert!(got.rotation.angle_between(target.rotation) < 1e-6);
    }
}
