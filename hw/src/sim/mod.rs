//! The built-in simulated bench: the arm, the motion-capture system and the demonstrators.

mod arm;
pub mod demonstrator;
mod inversion;
pub mod mocap;

pub use arm::{SimArm, nominal_tool_rotation};
pub use demonstrator::{
    HabitKind, HabitSizes, HandMotion, InjectedHabits, Injection, InjectionPhase, MotionPhase, Participant,
    ParticipantConfig, SHIPPED_PARTICIPANTS, Traits, inject_into_recorded,
};
pub use inversion::{PlantInversion, invert_plant};
pub use mocap::{MotionSource, PoseNoise, SimTracker};

use rand::SeedableRng;

use crate::config::BenchConfig;
use crate::demonstration::{Demonstration, PoseTracker, RecordedTake, TrackerFrame, record_demonstration};
use crate::error::HwResult;

/// Capture a synthetic demonstration the way the real bench does: track it with the simulated
/// motion-capture system (noise, dropouts) and resample to the control period.
pub fn capture_demonstration(motion: &HandMotion, bench: &BenchConfig, seed: u64) -> HwResult<Demonstration> {
    let mut tracker = SimTracker::new(motion, &bench.mocap, rand::rngs::StdRng::seed_from_u64(seed))?;
    record_demonstration(&mut tracker, bench.arm.control_period_secs, &bench.mocap)
}

/// Like [`capture_demonstration`], keeping every raw tracker frame (what the study store
/// keeps) beside the resampled demonstration or the reason tracking rejected it.
pub fn capture_take(
    motion: &HandMotion,
    bench: &BenchConfig,
    seed: u64,
) -> HwResult<(Vec<TrackerFrame>, HwResult<Demonstration>)> {
    let mut tracker = SimTracker::new(motion, &bench.mocap, rand::rngs::StdRng::seed_from_u64(seed))?;
    let mut frames = Vec::new();
    while let Some(f) = tracker.next_frame()? {
        frames.push(f);
    }
    let mut take = RecordedTake::new(tracker.name(), tracker.rate_hz(), &frames);
    let demo = record_demonstration(&mut take, bench.arm.control_period_secs, &bench.mocap);
    Ok((frames, demo))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demonstration::resample_at;
    use crate::task::TaskScene;

    #[test]
    fn a_kept_take_replays_to_the_same_demonstration_and_live_resampling_agrees() {
        let bench = BenchConfig::default_sim();
        let scene = TaskScene::new(&bench);
        let mut rng = rand::rngs::StdRng::seed_from_u64(11);
        let person = Participant::new(ParticipantConfig::shipped().remove(1), &bench);
        let start = scene.random_demonstration_start(&mut rng);
        let motion = person.demonstrate(&scene, &start, &mut rng);
        let direct = capture_demonstration(&motion, &bench, 5).expect("capture");
        let (frames, kept) = capture_take(&motion, &bench, 5).expect("take");
        let kept = kept.expect("tracked");
        assert_eq!(direct, kept);
        assert!(frames.len() > kept.len() * 10, "120 Hz frames, 10 Hz steps");
        let t0 = frames[0].time_secs;
        let gap = bench.mocap.max_interpolation_gap_secs;
        let mut compared = 0;
        for (k, tracked) in kept.tracked.iter().enumerate() {
            let t = t0 + k as f64 * kept.control_period_secs;
            match resample_at(&frames, t, gap) {
                Some((interface, _)) if *tracked => {
                    let p = interface.to_pose6();
                    for axis in 0..3 {
                        assert!((p[axis] - kept.interface[k][axis]).abs() < 1e-12, "step {k}");
                    }
                    compared += 1;
                }
                Some(_) => panic!("step {k}: live resampling found a pose the recording rejected"),
                None => assert!(!tracked || k + 1 == kept.len(), "step {k}"),
            }
        }
        assert!(compared + 1 >= kept.tracked.iter().filter(|t| **t).count());
    }
}
