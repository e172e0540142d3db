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

impl<M: MotionSource + ?Sized> MotionSource for &M {
    fn duration_secs(&self) -> f64 {
        (**self).duration_secs()
    }

    fn sample(&self, t_secs: f64) -> (Pose, Pose, f64) {
        (**self).sample(t_secs)
    }
}

/// The measurement noise of the motion-capture system on a rigid-body pose: Gaussian on each
/// position axis and a small Gaussian rotation vector (workspace frame).
#[derive(Debug, Clone, Copy)]
pub struct PoseNoise {
    position_m: Normal<f64>,
    rotation_rad: Normal<f64>,
}

impl PoseNoise {
    /// The noise of `cfg`; a negative or non-finite standard deviation is an error.
    pub fn new(cfg: &MocapConfig) -> HwResult<Self> {
        Ok(Self {
            position_m: Normal::new(0.0, cfg.position_noise_m).map_err(noise_err)?,
            rotation_rad: Normal::new(0.0, cfg.rotation_noise_deg.to_radians()).map_err(noise_err)?,
        })
    }

    /// `pose` as the cameras would measure it.
    pub fn apply(&self, pose: &Pose, rng: &mut impl Rng) -> Pose {
        let mut draw = |d: &Normal<f64>| DVec3::new(d.sample(rng), d.sample(rng), d.sample(rng));
        let dp = draw(&self.position_m);
        let dr = draw(&self.rotation_rad);
        Pose {
            position_m: pose.position_m + dp,
            rotation: (DQuat::from_scaled_axis(dr) * pose.rotation).normalize(),
        }
    }
}

/// The simulated tracker for one take. It owns its source (pass `&motion` to borrow one).
#[derive(Debug)]
pub struct SimTracker<M> {
    source: M,
    cfg: MocapConfig,
    noise: PoseNoise,
    gripper_noise_m: Normal<f64>,
    rng: StdRng,
    frame: usize,
    frames: usize,
    /// Remaining frames of the current dropout of each body (interface, pipette).
    dropout_left: [usize; 2],
}

impl<M: MotionSource> SimTracker<M> {
    /// Track `source` with the noise and dropouts of `cfg`, seeded.
    pub fn new(source: M, cfg: &MocapConfig, rng: StdRng) -> HwResult<Self> {
        let frames = (source.duration_secs() * cfg.rate_hz).floor() as usize + 1;
        Ok(Self {
            source,
            cfg: cfg.clone(),
            noise: PoseNoise::new(cfg)?,
            gripper_noise_m: Normal::new(0.0, cfg.gripper_noise_m).map_err(noise_err)?,
            rng,
            frame: 0,
            frames,
            dropout_left: [0, 0],
        })
    }

    /// Capture time of the next frame, seconds; `None` once the take has ended. A live view
    /// pulls the frames whose time has come.
    pub fn next_frame_time_secs(&self) -> Option<f64> {
        (self.frame < self.frames).then(|| self.frame as f64 / self.cfg.rate_hz)
    }

    /// The source being tracked.
    pub fn source(&self) -> &M {
        &self.source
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

impl<M: MotionSource> PoseTracker for SimTracker<M> {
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
        let interface = self
            .tracked(0)
            .then(|| self.noise.apply(&interface, &mut self.rng));
        let pipette = self.tracked(1).then(|| self.noise.apply(&pipette, &mut self.rng));
        Ok(Some(TrackerFrame {
            time_secs: t,
            interface,
            pipette,
            gripper_opening_m: Some(opening + self.gripper_noise_m.sample(&mut self.rng)),
        }))
    }
}
