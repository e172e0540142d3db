//! A synthetic participant played in real time: their planned hand motion for this take,
//! tracked by the simulated motion capture (noise, dropouts), frame by frame as time passes.

use fabco_hw::sim::{HandMotion, Participant, ParticipantConfig, SimTracker, Traits};
use fabco_hw::{BenchConfig, Demonstration, PoseTracker, TaskScene, TaskStart, TrackerFrame};
use fabco_learning::FeasibilityReport;
use rand::SeedableRng;

use super::source::{DemonstrationSource, SourceError, TeleopInput};

/// A synthetic participant as a demonstration source.
#[derive(Debug)]
pub struct SyntheticSource {
    bench: BenchConfig,
    scene: TaskScene,
    person: Participant,
    tracker: Option<SimTracker<HandMotion>>,
}

impl SyntheticSource {
    /// The participant of `config` at the bench, continuing from `saved_traits` (JSON of
    /// [`Traits`]) when a session is resumed.
    pub fn new(
        config: ParticipantConfig,
        bench: &BenchConfig,
        saved_traits: Option<&str>,
    ) -> Result<Self, SourceError> {
        let mut person = Participant::new(config, bench);
        if let Some(json) = saved_traits {
            let traits: Traits = serde_json::from_str(json).map_err(|e| {
                SourceError::Unavailable(format!(
                    "the saved state of {} is unreadable: {e}",
                    person.config.name
                ))
            })?;
            person.restore(traits)?;
        }
        Ok(Self {
            bench: bench.clone(),
            scene: TaskScene::new(bench),
            person,
            tracker: None,
        })
    }

    /// The participant's current traits.
    pub fn traits(&self) -> Traits {
        self.person.current()
    }

    /// The planned motion of the current take.
    pub fn motion(&self) -> Option<&HandMotion> {
        self.tracker.as_ref().map(SimTracker::source)
    }
}

impl DemonstrationSource for SyntheticSource {
    fn label(&self) -> String {
        format!("synthetic participant {}", self.person.config.name)
    }

    fn tracker_name(&self) -> &str {
        "simulated motion capture"
    }

    fn rate_hz(&self) -> f64 {
        self.bench.mocap.rate_hz
    }

    fn begin(&mut self, start: &TaskStart, seed: u64) -> Result<(), SourceError> {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let motion = self.person.demonstrate(&self.scene, start, &mut rng);
        let capture = rand::rngs::StdRng::seed_from_u64(rand::Rng::random(&mut rng));
        self.tracker = Some(SimTracker::new(motion, &self.bench.mocap, capture)?);
        Ok(())
    }

    fn poll(&mut self, t_secs: f64, _input: &TeleopInput) -> Result<Vec<TrackerFrame>, SourceError> {
        let mut out = Vec::new();
        if let Some(tracker) = &mut self.tracker {
            while tracker.next_frame_time_secs().is_some_and(|t| t <= t_secs) {
                match tracker.next_frame()? {
                    Some(f) => out.push(f),
                    None => break,
                }
            }
        }
        Ok(out)
    }

    fn ended(&self) -> bool {
        self.tracker
            .as_ref()
            .is_none_or(|t| t.next_frame_time_secs().is_none())
    }

    fn after_decision(&mut self, demonstration: &Demonstration, shown: Option<&FeasibilityReport>) {
        let Some(tracker) = &self.tracker else { return };
        match shown {
            Some(report) => self.person.see_feedback(
                tracker.source(),
                &demonstration.time_secs,
                &report.pose_w,
                &report.pose_residual(),
            ),
            None => self.person.no_feedback(),
        }
    }

    fn state_json(&self) -> Option<String> {
        serde_json::to_string(&self.person.current()).ok()
    }
}
