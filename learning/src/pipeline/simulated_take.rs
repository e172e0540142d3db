//! One simulated take: a synthetic participant's planned motion through the simulated motion
//! capture, planned again from a new start when tracking rejects it. The study's
//! demonstrations and the experiments' takes all come from here: one retry loop, one cap.

use fabco_hw::sim::{HandMotion, capture_take};
use fabco_hw::{BenchConfig, Demonstration, HwError, TaskScene, TaskStart, TrackerFrame};
use rand::rngs::StdRng;

use crate::error::LearningResult;

/// Most takes of one demonstration: the take after `MAX_TAKES - 1` rejected ones fails the run
/// with the tracking's reason.
pub const MAX_TAKES: usize = 10;

/// A take the motion-capture checks rejected.
#[derive(Debug, Clone)]
pub struct RejectedTake {
    /// Its frames.
    pub frames: Vec<TrackerFrame>,
    /// Why it was rejected.
    pub reason: String,
}

/// A take the tracking accepted, with the takes rejected before it.
#[derive(Debug, Clone)]
pub struct SimulatedTake {
    /// The participant's planned motion of the accepted take (its habit tags, its true commands).
    pub motion: HandMotion,
    /// The captured demonstration.
    pub demonstration: Demonstration,
    /// Every raw motion-capture frame of the accepted take.
    pub frames: Vec<TrackerFrame>,
    /// The rejected takes before it, in order.
    pub rejected: Vec<RejectedTake>,
}

/// Take a demonstration: draw a start from `scene`, let `plan` make the motion from it (the
/// participant's own habits, or an injected one), capture it with a seed drawn from `rng`, and
/// repeat while the tracking rejects it (each rejection reported to `on_rejected`), at most
/// [`MAX_TAKES`] takes in all.
pub fn simulated_take(
    scene: &TaskScene,
    bench: &BenchConfig,
    rng: &mut StdRng,
    plan: &mut dyn FnMut(&TaskStart, &mut StdRng) -> HandMotion,
    on_rejected: &mut dyn FnMut(&str),
) -> LearningResult<SimulatedTake> {
    let mut rejected = Vec::new();
    loop {
        let start = scene.random_demonstration_start(rng);
        let motion = plan(&start, rng);
        let capture_seed = rand::Rng::random::<u64>(rng);
        let (frames, captured) = capture_take(&motion, bench, capture_seed)?;
        match captured {
            Ok(demonstration) => {
                return Ok(SimulatedTake {
                    motion,
                    demonstration,
                    frames,
                    rejected,
                });
            }
            Err(HwError::DemonstrationRejected(reason)) if rejected.len() + 1 < MAX_TAKES => {
                on_rejected(&reason);
                rejected.push(RejectedTake { frames, reason });
            }
            Err(e) => return Err(e.into()),
        }
    }
}
