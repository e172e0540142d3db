//! A simulated motion-capture system: samples a continuous hand motion at the tracker rate,
//! adds measurement noise, and loses rigid bodies in bursts (occlusions).

use glam::{DQuat, DVec3};
use rand::Rng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};

use crate::config::MocapConfig;
use crate::demonstration::{PoseTracker, TrackerFrame};
use crate::error::{HwError, HwResult};
use crate::pose::Pose;

/// What is being tracked, as a function of time.
pub trait MotionSource {
    /// Length of the take, seconds.
    fn duration_secs(&self) -> f64;
    /// Interface grip pose, pipette-tip pose and finger opening (m) at time `t_secs`.
    fn sample(&self, t_secs: f64) -> (Pose, Pose, f64);
}

/// The simulated tracker for one take.
#[derive(Debug)]
pub struct SimTracker<'a, M> {
    source: &'a M,
    cfg: MocapConfig,
    rng: StdRng,
    frame: usize,
    frames: usize,
    /// Remaining frames of the current dropout of each body (interface, pipette).
    dropout_left: [usize; 2],
}

impl<'a, M: MotionSource> SimTracker<'a, M> {
    /// Track `source` with the noise and dropouts of `cfg`, seeded.
    pub fn new(source: &'a M, cfg: &MocapConfig, rng: StdRng) -> Self {
        let frames = (source.duration_secs() * cfg.rate_hz).floor() as usize + 1;
        Self {
            source,
            cfg: cfg.clone(),
            rng,
            frame: 0,
            frames,
            dropout_left: [0, 0],
        }
    }

    fn noisy(&mut self, pose: Pose) -> HwResult<Pose> {
        let pos = Normal::new(0.0, self.cfg.position_noise_m).map_err(noise_err)?;
        let rot = Normal::new(0.0, self.cfg.rotation_noise_deg.to_radians()).map_err(noise_err)?;
        let dp = DVec3::new(
            pos.sample(&mut self.rng),
            pos.sample(&mut self.rng),
            pos.sample(&mut self.rng),
        );
        let dr = DVec3::new(
            rot.sample(&mut self.rng),
            rot.sample(&mut self.rng),
            rot.sample(&mut self.rng),
        );
        Ok(Pose {
            position_m: pose.position_m + dp,
            rotation: (DQuat::from_scaled_axis(dr) * pose.rotation).normalize(),
        })
    }

    fn tracked(&mut self, body: usize) -> bool {
        if self.dropout_left[body] > 0 {
            self.dropout_left[body] -= 1;
            return false;
        }
        if self.rng.random::<f64>() < self.cfg.dropout_start_probability {
            // Geometric length with the configured mean (at least one frame).
            let p_end = 1.0 / self.cfg.dropout_mean_frames;
            let mut len = 1;
            while self.rng.random::<f64>() > p_end && len < 10_000 {
                len += 1;
            }
            self.dropout_left[body] = len - 1;
            return false;
        }
        true
    }
}

fn noise_err(e: rand_distr::NormalError) -> HwError {
    HwError::InvalidConfig {
        field: "mocap noise".into(),
        reason: e.to_string(),
    }
}

impl<M: MotionSource> PoseTracker for SimTracker<'_, M> {
    fn name(&self) -> &str {
        "simulated motion capture"
    }

    fn rate_hz(&self) -> f64 {
        self.cfg.rate_hz
    }

    fn next_frame(&mut self) -> HwResult<Option<TrackerFrame>> {
        if self.frame >= self.frames {
            return Ok(None);
        }
        let t = self.frame as f64 / self.cfg.rate_hz;
        self.frame += 1;
        let (interface, pipette, opening) = self.source.sample(t);
        let interface = if self.tracked(0) {
            Some(self.noisy(interface)?)
        } else {
            None
        };
        let pipette = if self.tracked(1) {
            Some(self.noisy(pipette)?)
        } else {
            None
        };
        let g = Normal::new(0.0, self.cfg.gripper_noise_m).map_err(noise_err)?;
        Ok(Some(TrackerFrame {
            time_secs: t,
            interface,
            pipette,
            gripper_opening_m: Some(opening + g.sample(&mut self.rng)),
        }))
    }
}
