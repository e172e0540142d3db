//! Collecting robot-motion data on a bench.

use fabco_hw::{RandomMotion, RobotArm};
use rand::SeedableRng;

use crate::data::RobotDataset;
use crate::error::LearningResult;

/// Run `trajectories` random-motion trajectories on `arm` (a safety-wrapped arm) with the
/// generator `motion`, seeded; `on_trajectory(done)` reports progress.
pub fn collect_random_motion<A: RobotArm>(
    arm: &mut A,
    motion: &RandomMotion,
    trajectories: usize,
    seed: u64,
    on_trajectory: &mut dyn FnMut(usize),
) -> LearningResult<RobotDataset> {
    collect_random_motion_while(arm, motion, trajectories, seed, &mut |done| {
        on_trajectory(done);
        true
    })
}

/// [`collect_random_motion`], stopping after the trajectory for which `go_on(done)` returns
/// false (the operator's stop between trajectories). The trajectories so far are returned.
pub fn collect_random_motion_while<A: RobotArm>(
    arm: &mut A,
    motion: &RandomMotion,
    trajectories: usize,
    seed: u64,
    go_on: &mut dyn FnMut(usize) -> bool,
) -> LearningResult<RobotDataset> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut out = RobotDataset::default();
    for i in 0..trajectories {
        out.trajectories.push(motion.run_trajectory(arm, &mut rng)?);
        if !go_on(i + 1) {
            break;
        }
    }
    Ok(out)
}
