//! Random robot motion for learning the dynamics models (the paper's data collection): random
//! waypoints inside the limits, a reference moving along the path through them, and the
//! tracking policy pi_track that follows it. Poses and the commands actually sent are recorded.

use glam::DVec3;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::arm::RobotArm;
use crate::config::BenchConfig;
use crate::error::HwResult;
use crate::limits::{PoseLimits, SpeedLimits};
use crate::pose::{Pose, Pose6, unwrap_angles};
use crate::twist::Twist;

/// One recorded trajectory: `poses[t]` was read before `actions[t]` was sent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotTrajectory {
    /// Unwrapped 6-D poses (m, rad), one per control period.
    pub poses: Vec<Pose6>,
    /// Commands actually sent after each pose: `[vx, vy, vz, wx, wy, wz]` (m/s, rad/s).
    pub actions: Vec<[f64; 6]>,
}

/// Peak over mean speed of a minimum-jerk segment (`s(u) = 10u^3 - 15u^4 + 6u^5`).
pub const MINIMUM_JERK_PEAK_TO_MEAN: f64 = 1.875;

/// How the reference moves along one segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Timing {
    /// Constant speed (the paper's reference).
    Constant,
    /// Minimum jerk: at rest at both waypoints, smooth in between.
    MinimumJerk,
}

impl Timing {
    /// Path fraction at time fraction `u` in [0, 1] of a segment.
    pub fn progress(self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        match self {
            Self::Constant => u,
            Self::MinimumJerk => u * u * u * (10.0 - 15.0 * u + 6.0 * u * u),
        }
    }
}

/// The random-motion generator with its tracking policy.
#[derive(Debug, Clone)]
pub struct RandomMotion {
    cfg: BenchConfig,
    waypoint_limits: PoseLimits,
    speed: SpeedLimits,
}

impl RandomMotion {
    /// A generator for the bench `cfg`.
    pub fn new(cfg: &BenchConfig) -> Self {
        let limits = PoseLimits::from_config(cfg);
        let inset = 1.0 - cfg.random_motion.inset_fraction;
        let waypoint_limits = PoseLimits {
            half_size_m: limits.half_size_m * inset,
            rotation_limit_rad: limits.rotation_limit_rad * inset,
        };
        Self {
            cfg: cfg.clone(),
            waypoint_limits,
            speed: SpeedLimits::from_config(cfg),
        }
    }

    /// A uniformly random pose inside the waypoint limits.
    pub fn random_pose(&self, rng: &mut impl Rng) -> Pose {
        let h = self.waypoint_limits.half_size_m;
        let r = self.waypoint_limits.rotation_limit_rad;
        let u = |rng: &mut dyn rand::RngCore, a: f64| rng.random_range(-a..=a);
        Pose::from_position_euler(
            DVec3::new(u(rng, h.x), u(rng, h.y), u(rng, h.z)),
            DVec3::new(u(rng, r.x), u(rng, r.y), u(rng, r.z)),
        )
    }

    /// The reference poses: the path through `waypoints` traversed at `speed_scale` times the
    /// arm's speed limits (translation and rotation weighted by their limits), at constant speed
    /// on each segment.
    pub fn reference(&self, waypoints: &[Pose], speed_scale: f64) -> Vec<Pose> {
        self.reference_timed(waypoints, speed_scale, Timing::Constant)
    }

    /// The reference poses with the given timing of each segment. A minimum-jerk segment starts
    /// and ends at rest and takes 1.875 times as long, so that its peak speed is what the
    /// constant timing would hold throughout.
    pub fn reference_timed(&self, waypoints: &[Pose], speed_scale: f64, timing: Timing) -> Vec<Pose> {
        let n = self.cfg.random_motion.samples_per_trajectory;
        let dt = self.cfg.arm.control_period_secs;
        // Time each segment needs at the speed limits.
        let seg_secs: Vec<f64> = waypoints
            .windows(2)
            .map(|w| {
                let t_lin = w[0].distance_m(&w[1]) / self.speed.linear_mps;
                let t_ang = w[0].rotation_to(&w[1]).length() / self.speed.angular_radps;
                let secs = t_lin.max(t_ang).max(1e-9);
                match timing {
                    Timing::Constant => secs,
                    Timing::MinimumJerk => secs * MINIMUM_JERK_PEAK_TO_MEAN,
                }
            })
            .collect();
        (0..=n)
            .map(|t| {
                let mut s = t as f64 * dt * speed_scale;
                for (i, secs) in seg_secs.iter().enumerate() {
                    if s <= *secs {
                        return waypoints[i].lerp(&waypoints[i + 1], timing.progress(s / secs));
                    }
                    s -= secs;
                }
                *waypoints.last().unwrap_or(&Pose::IDENTITY)
            })
            .collect()
    }

    /// Run one random trajectory on `arm` (which should be a [`crate::SafeArm`]).
    pub fn run_trajectory<A: RobotArm>(&self, arm: &mut A, rng: &mut impl Rng) -> HwResult<RobotTrajectory> {
        let rm = &self.cfg.random_motion;
        let waypoints: Vec<Pose> = (0..rm.waypoints).map(|_| self.random_pose(rng)).collect();
        let smooth = rm.smooth_fraction > 0.0 && rng.random_bool(rm.smooth_fraction);
        let (timing, [lo, hi]) = if smooth {
            (Timing::MinimumJerk, rm.smooth_speed_scale_range)
        } else {
            (Timing::Constant, rm.speed_scale_range)
        };
        let speed_scale = if hi > lo { rng.random_range(lo..=hi) } else { lo };
        let reference = self.reference_timed(&waypoints, speed_scale, timing);
        // A slow, smooth trajectory explores in proportion to its speed.
        let noise_fraction = if smooth {
            rm.exploration_noise_fraction * speed_scale.min(1.0)
        } else {
            rm.exploration_noise_fraction
        };
        arm.move_to(&waypoints[0])?;
        let dt = arm.control_period_secs();
        let n = rm.samples_per_trajectory;
        let mut noise = [0.0_f64; 6];
        let rho = rm.exploration_noise_correlation;
        let innovation = (1.0 - rho * rho).sqrt();
        let mut poses = Vec::with_capacity(n);
        let mut actions = Vec::with_capacity(n);
        for t in 0..n {
            let pose = arm.tcp_pose()?;
            let target = &reference[t + 1];
            let track = Twist::between(&pose, target, dt);
            let mut a = track.to_array();
            for (k, nk) in noise.iter_mut().enumerate() {
                let z: f64 = StandardNormal.sample(rng);
                *nk = rho * *nk + innovation * z;
                let limit = if k < 3 {
                    self.speed.linear_mps
                } else {
                    self.speed.angular_radps
                };
                a[k] = rm.tracking_gain * a[k] + noise_fraction * limit * *nk;
            }
            let sent = arm.send_twist(Twist::from_array(a))?;
            poses.push(pose.to_pose6());
            actions.push(sent.to_array());
            arm.step()?;
        }
        arm.stop()?;
        unwrap_angles(&mut poses);
        Ok(RobotTrajectory { poses, actions })
    }
}
