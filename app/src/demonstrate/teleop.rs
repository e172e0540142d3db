//! Manual teleoperation of the simulated interface: the person moves the interface with the
//! keyboard and mouse (the UI turns them into a [`TeleopInput`]); the simulated motion
//! capture tracks it with its measurement noise, so a demonstration needs no hardware.

use fabco_hw::sim::PoseNoise;
use fabco_hw::{
    BenchConfig, Demonstration, GraspOffset, Pose, PoseLimits, TaskScene, TaskStart, TrackerFrame,
};
use fabco_learning::FeasibilityReport;
use glam::DQuat;
use rand::SeedableRng;
use rand::rngs::StdRng;

use super::source::{DemonstrationSource, SourceError, TeleopInput};

/// Finger opening of the interface while holding the pipette, metres.
const HOLD_OPENING_M: f64 = 0.008;

/// The interface moved by hand.
#[derive(Debug)]
pub struct TeleopSource {
    scene: TaskScene,
    rate_hz: f64,
    noise: PoseNoise,
    /// The interface may leave the workspace by this much (the robot's limits are what the
    /// feasibility judges; a person is not held inside them).
    reach: PoseLimits,
    rng: StdRng,
    grip: Pose,
    grasp: GraspOffset,
    next_frame: usize,
    active: bool,
}

impl TeleopSource {
    /// Teleoperation at `bench`.
    pub fn new(bench: &BenchConfig) -> Result<Self, SourceError> {
        Ok(Self {
            scene: TaskScene::new(bench),
            rate_hz: bench.mocap.rate_hz,
            noise: PoseNoise::new(&bench.mocap)?,
            reach: PoseLimits::from_config(bench).shrunk(-0.1, -0.5),
            rng: StdRng::seed_from_u64(0),
            grip: Pose::IDENTITY,
            grasp: GraspOffset::NOMINAL,
            next_frame: 0,
            active: false,
        })
    }

    /// Where the interface is now.
    pub fn grip(&self) -> Pose {
        self.grip
    }
}

impl DemonstrationSource for TeleopSource {
    fn label(&self) -> String {
        "teleoperation (keyboard and mouse)".into()
    }

    fn tracker_name(&self) -> &str {
        "simulated motion capture (teleoperated interface)"
    }

    fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    fn begin(&mut self, start: &TaskStart, seed: u64) -> Result<(), SourceError> {
        self.grip = start.pose;
        self.grasp = start.grasp;
        self.rng = StdRng::seed_from_u64(seed);
        self.next_frame = 0;
        self.active = true;
        Ok(())
    }

    fn poll(&mut self, t_secs: f64, input: &TeleopInput) -> Result<Vec<TrackerFrame>, SourceError> {
        let mut out = Vec::new();
        if !self.active {
            return Ok(out);
        }
        let dt = 1.0 / self.rate_hz;
        while (self.next_frame as f64) * dt <= t_secs {
            let t = self.next_frame as f64 * dt;
            if self.next_frame > 0 {
                let moved = Pose {
                    position_m: self.grip.position_m + input.linear_mps * dt,
                    rotation: (DQuat::from_scaled_axis(input.angular_radps * dt) * self.grip.rotation)
                        .normalize(),
                };
                // A hand can go past the robot's limits, but not off the bench.
                self.grip = if self.reach.contains(&moved) {
                    moved
                } else {
                    self.reach.clamp(&moved)
                };
            }
            let pipette = self.scene.pipette_pose(&self.grip, &self.grasp);
            out.push(TrackerFrame {
                time_secs: t,
                interface: Some(self.noise.apply(&self.grip, &mut self.rng)),
                pipette: Some(self.noise.apply(&pipette, &mut self.rng)),
                gripper_opening_m: Some(HOLD_OPENING_M),
            });
            self.next_frame += 1;
        }
        Ok(out)
    }

    fn ended(&self) -> bool {
        false
    }

    fn after_decision(&mut self, _demonstration: &Demonstration, _shown: Option<&FeasibilityReport>) {
        self.active = false;
    }

    fn is_teleoperated(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn held_keys_move_the_interface_at_their_speed() {
        let bench = BenchConfig::default_sim();
        let mut src = TeleopSource::new(&bench).expect("source");
        let scene = TaskScene::new(&bench);
        let start = scene.random_demonstration_start(&mut StdRng::seed_from_u64(1));
        src.begin(&start, 3).expect("begin");
        let input = TeleopInput {
            linear_mps: DVec3::new(0.05, 0.0, -0.02),
            angular_radps: DVec3::ZERO,
        };
        let frames = src.poll(1.0, &input).expect("poll");
        assert_eq!(frames.len(), 121, "frames at 0..=1 s at 120 Hz");
        let moved = src.grip().position_m - start.pose.position_m;
        assert!((moved - DVec3::new(0.05, 0.0, -0.02)).length() < 1e-9, "{moved}");
        // Nothing twice.
        assert!(src.poll(1.0, &input).expect("poll").is_empty());
        let first = frames[0].interface.expect("tracked");
        assert!(
            first.position_m.distance(start.pose.position_m) < 0.002,
            "noise only"
        );
    }
}
