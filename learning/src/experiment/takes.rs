//! One simulated take of the experiment: a participant's planned motion (with an injected
//! habit or none) through the simulated motion capture, made again from a new start when
//! tracking rejects it.

use fabco_hw::sim::{HandMotion, Injection, Participant, capture_take};
use fabco_hw::{BenchConfig, Demonstration, HwError, TaskScene};
use rand::rngs::StdRng;

use crate::error::LearningResult;

/// Most takes of one demonstration.
pub const MAX_TAKES: usize = 10;

/// A take the tracking accepted: the planned motion, the captured demonstration and the
/// number of takes rejected before it. Fails after [`MAX_TAKES`] rejected takes.
pub fn take_with_retries(
    person: &Participant,
    scene: &TaskScene,
    bench: &BenchConfig,
    rng: &mut StdRng,
    injection: Option<&Injection>,
) -> LearningResult<(HandMotion, Demonstration, usize)> {
    let mut rejected = 0;
    loop {
        let start = scene.random_demonstration_start(rng);
        let motion = person.demonstrate_with(scene, &start, rng, injection);
        let (_, captured) = capture_take(&motion, bench, rand::Rng::random(rng))?;
        match captured {
            Ok(d) => return Ok((motion, d, rejected)),
            Err(HwError::DemonstrationRejected(_)) if rejected + 1 < MAX_TAKES => rejected += 1,
            Err(e) => return Err(e.into()),
        }
    }
}
