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
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut out = RobotDataset::default();
    for i in 0..trajectories {
        out.trajectories.push(motion.run_trajectory(arm, &mut rng)?);
        on_trajectory(i + 1);
    }
    Ok(out)
}
