//! Inverting the simulated plant: along a pose sequence, the twist command that takes a copy
//! of the simulated arm from each pose to the next. This is the "true" action label of a
//! demonstration on the simulated bench, the yardstick of the IDM's labels.
//!
//! The arm starts at rest at the first pose. At each control step the command is found by
//! Levenberg-Marquardt on the 6-D pose error after one control step (position in metres, rotation
//! as a rotation vector in radians), with a forward-difference Jacobian and a little damping;
//! the arm then executes it, so the next step starts from the state the command really left
//! (its lag, latency and joint rates included). Commands stay within the arm's TCP speed
//! limits (what the safety layer would let through). A transition the arm cannot make within
//! one step (too fast, or past its acceleration limits) leaves a residual: the command is
//! then the best the solver found within the limits, and the residual says by how much it
//! misses. Where the arm is at its acceleration limit several commands give the same motion;
//! the solver keeps the one nearest the finite-difference velocity.

use glam::DVec3;

use super::SimArm;
use crate::kinematics::solve6;
use crate::{BenchConfig, HwResult, Pose, Pose6, RobotArm, SpeedLimits, Twist};

/// Most Levenberg-Marquardt iterations per step.
const MAX_ITERATIONS: usize = 30;
/// Stop when the pose error is below this (metres and radians).
const TOLERANCE: f64 = 1e-10;
/// Forward-difference step of the Jacobian (m/s and rad/s).
const JACOBIAN_STEP: f64 = 1e-6;
/// Initial Levenberg-Marquardt damping, relative to the mean diagonal of J^T J.
const DAMPING: f64 = 1e-6;

/// The commands that reproduce a pose sequence on the simulated arm.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantInversion {
    /// One command per transition t -> t+1: m/s and rad/s, workspace frame.
    pub commands: Vec<[f64; 6]>,
    /// Pose error left after each step with its command, metres plus radians (0: reproduced).
    pub residual: Vec<f64>,
}

/// The error of `arm` after one control step with `command`, against `target`.
fn step_error(arm: &SimArm, command: &[f64; 6], target: &Pose) -> HwResult<[f64; 6]> {
    let mut copy = arm.clone();
    copy.send_twist(Twist::from_array(*command))?;
    copy.step()?;
    let reached = copy.tcp_pose()?;
    let dp: DVec3 = target.position_m - reached.position_m;
    let dr = reached.rotation_to(target);
    Ok([dp.x, dp.y, dp.z, dr.x, dr.y, dr.z])
}

/// `u` with its linear and angular parts scaled down to the speed limits.
fn within(limits: &SpeedLimits, mut u: [f64; 6]) -> [f64; 6] {
    for (range, limit) in [(0..3, limits.linear_mps), (3..6, limits.angular_radps)] {
        let n = u[range.clone()].iter().map(|x| x * x).sum::<f64>().sqrt();
        if n > limit {
            for x in &mut u[range] {
                *x *= limit / n;
            }
        }
    }
    u
}

fn norm(v: &[f64; 6]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// The commands that make the simulated arm of `cfg` follow `poses` (see the module docs).
pub fn invert_plant(cfg: &BenchConfig, poses: &[Pose6]) -> HwResult<PlantInversion> {
    let mut arm = SimArm::new(cfg)?;
    let mut out = PlantInversion {
        commands: Vec::with_capacity(poses.len().saturating_sub(1)),
        residual: Vec::with_capacity(poses.len().saturating_sub(1)),
    };
    let Some(first) = poses.first() else {
        return Ok(out);
    };
    arm.move_to(&Pose::from_pose6(first)?)?;
    let dt = cfg.arm.control_period_secs;
    let limits = SpeedLimits::from_config(cfg);
    for next in &poses[1..] {
        let target = Pose::from_pose6(next)?;
        let here = arm.tcp_pose()?;
        // Start from the finite-difference velocity.
        let v = (target.position_m - here.position_m) / dt;
        let w = here.rotation_to(&target) / dt;
        let mut u = within(&limits, [v.x, v.y, v.z, w.x, w.y, w.z]);
        let mut e = step_error(&arm, &u, &target)?;
        // Levenberg-Marquardt: the damping grows when a step does not help, shrinks when it does.
        let mut mu = DAMPING;
        for _ in 0..MAX_ITERATIONS {
            if norm(&e) < TOLERANCE {
                break;
            }
            let mut jac = [[0.0; 6]; 6];
            for k in 0..6 {
                let mut probe = u;
                probe[k] += JACOBIAN_STEP;
                let ek = step_error(&arm, &probe, &target)?;
                for (row, j) in jac.iter_mut().enumerate() {
                    j[k] = (ek[row] - e[row]) / JACOBIAN_STEP;
                }
            }
            // Normal equations (J^T J + lambda I) du = -J^T e.
            let mut jtj = [[0.0; 6]; 6];
            let mut rhs = [0.0; 6];
            for i in 0..6 {
                for j in 0..6 {
                    jtj[i][j] = (0..6).map(|r| jac[r][i] * jac[r][j]).sum();
                }
                rhs[i] = -(0..6).map(|r| jac[r][i] * e[r]).sum::<f64>();
            }
            let scale = (0..6).map(|i| jtj[i][i]).sum::<f64>() / 6.0 + 1e-300;
            let mut improved = false;
            while mu < 1e6 {
                let mut damped = jtj;
                for (i, row) in damped.iter_mut().enumerate() {
                    row[i] += mu * scale;
                }
                // Damped normal equations are symmetric positive definite.
                let du = solve6(damped, rhs);
                let candidate = within(&limits, std::array::from_fn(|k| u[k] + du[k]));
                let ec = step_error(&arm, &candidate, &target)?;
                if norm(&ec) < norm(&e) {
                    u = candidate;
                    e = ec;
                    mu = (mu * 0.1).max(1e-12);
                    improved = true;
                    break;
                }
                mu *= 10.0;
            }
            if !improved {
                break;
            }
        }
        arm.send_twist(Twist::from_array(u))?;
        arm.step()?;
        out.commands.push(u);
        out.residual.push(norm(&e));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_inversion_recovers_known_commands() {
        let cfg = BenchConfig::default_sim();
        let mut arm = SimArm::new(&cfg).expect("arm");
        // Smooth commands well inside the speed and acceleration limits.
        let known: Vec<[f64; 6]> = (0..25)
            .map(|t| {
                let s = t as f64 * 0.25;
                [
                    0.04 * s.sin(),
                    0.03 * (0.7 * s).cos(),
                    -0.02 * (0.5 * s).sin(),
                    0.1 * (0.3 * s).sin(),
                    -0.08 * (0.4 * s).cos(),
                    0.05 * s.sin(),
                ]
            })
            .collect();
        let mut poses = vec![arm.tcp_pose().expect("pose").to_pose6()];
        for c in &known {
            arm.send_twist(Twist::from_array(*c)).expect("send");
            arm.step().expect("step");
            poses.push(arm.tcp_pose().expect("pose").to_pose6());
        }
        let inv = invert_plant(&cfg, &poses).expect("invert");
        assert_eq!(inv.commands.len(), known.len());
        for (t, (got, want)) in inv.commands.iter().zip(&known).enumerate() {
            for k in 0..6 {
                assert!(
                    (got[k] - want[k]).abs() < 1e-6,
                    "step {t} axis {k}: {} vs {} (residual {:e})",
                    got[k],
                    want[k],
                    inv.residual[t]
                );
            }
        }
        assert!(inv.residual.iter().all(|r| *r < 1e-8), "{:?}", inv.residual);
    }

    #[test]
    fn a_jump_the_arm_cannot_make_leaves_a_residual() {
        let cfg = BenchConfig::default_sim();
        let arm = SimArm::new(&cfg).expect("arm");
        let start = arm.tcp_pose().expect("pose").to_pose6();
        let mut far = start;
        far[0] += 0.2; // 20 cm in one 0.1 s step from rest: far past the acceleration limit
        let inv = invert_plant(&cfg, &[start, far]).expect("invert");
        assert!(inv.residual[0] > 0.05, "{:?}", inv.residual);
        assert!(invert_plant(&cfg, &[start, [f64::NAN; 6]]).is_err());
    }
}
