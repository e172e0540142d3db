//! A scripted session: the app drives itself through the bench workflow with the same
//! operations the buttons call (setup → one synthetic demonstration → accept → quit), for
//! the real-window smoke test, screenshots and frame-time measurements. `fabco app --script
//! accept-one` runs it; the app exits 0 when every step succeeded.

use std::time::{Duration, Instant};

use fabco_hw::sim::SHIPPED_PARTICIPANTS;

use super::frame_stats::FrameStats;
use super::state::{AppState, SourceChoice};
use crate::bench_session::Phase;
use crate::store::{Condition, NewParticipant};

/// One step of a script.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScriptStep {
    /// Use the selected models, or train the starter models when there are none.
    EnsureModels,
    /// Create a participant played by a shipped synthetic demonstrator.
    CreateParticipant,
    /// Open their session.
    OpenSession,
    /// Start a take.
    StartDemonstration,
    /// Wait until the take stopped by itself and the feedback view is up.
    AwaitFeedback,
    /// Keep the feedback view up (for a screenshot, and the frame-time measurement).
    HoldFeedback,
    /// Accept the take.
    Accept,
    /// Check the store holds it, then close the window.
    Quit,
}

/// A script and its settings.
#[derive(Debug, Clone)]
pub struct Script {
    /// The steps.
    pub steps: Vec<ScriptStep>,
    /// Condition of the session.
    pub condition: Condition,
    /// Which shipped synthetic participant plays (0-based).
    pub profile: usize,
    /// How long to hold the feedback view, seconds.
    pub hold_feedback_secs: f64,
}

/// Names accepted by [`Script::by_name`].
pub const SCRIPT_NAMES: [&str; 2] = ["accept-one", "accept-one-without-feedback"];

impl Script {
    /// A named script.
    pub fn by_name(name: &str, hold_feedback_secs: f64) -> Option<Self> {
        use ScriptStep as S;
        let condition = match name {
            "accept-one" => Condition::WithFeedback,
            "accept-one-without-feedback" => Condition::WithoutFeedback,
            _ => return None,
        };
        Some(Self {
            steps: vec![
                S::EnsureModels,
                S::CreateParticipant,
                S::OpenSession,
                S::StartDemonstration,
                S::AwaitFeedback,
                S::HoldFeedback,
                S::Accept,
                S::Quit,
            ],
            condition,
            profile: 1,
            hold_feedback_secs,
        })
    }
}

/// What the runner asks of the app after a frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ScriptOutcome {
    /// Keep going.
    Running,
    /// Done; close the window.
    Finished,
    /// Failed with the reason; close the window.
    Failed(String),
}

/// Runs a script, one frame at a time.
#[derive(Debug)]
pub struct ScriptRunner {
    script: Script,
    index: usize,
    step_began: Instant,
    participant_id: Option<i64>,
    saved_id: Option<i64>,
    /// Frame times while holding the feedback view (printed with `--frame-stats`).
    pub hold_stats: FrameStats,
}

fn timeout(step: ScriptStep) -> Duration {
    Duration::from_secs(match step {
        ScriptStep::EnsureModels => 900,
        ScriptStep::AwaitFeedback => 120,
        _ => 30,
    })
}

impl ScriptRunner {
    /// Run `script`.
    pub fn new(script: Script) -> Self {
        Self {
            script,
            index: 0,
            step_began: Instant::now(),
            participant_id: None,
            saved_id: None,
            hold_stats: FrameStats::start("feedback view auto-rotating"),
        }
    }

    /// The step running now.
    pub fn current(&self) -> Option<ScriptStep> {
        self.script.steps.get(self.index).copied()
    }

    fn advance(&mut self) {
        if let Some(s) = self.current() {
            log::info!(
                "script: {s:?} done after {:.1} s",
                self.step_began.elapsed().as_secs_f64()
            );
        }
        self.index += 1;
        self.step_began = Instant::now();
    }

    /// Do what the current step needs this frame.
    pub fn tick(&mut self, state: &mut AppState, ctx: &egui::Context) -> ScriptOutcome {
        let Some(step) = self.current() else {
            return ScriptOutcome::Finished;
        };
        if self.step_began.elapsed() > timeout(step) {
            return ScriptOutcome::Failed(format!("{step:?} did not finish within {:?}", timeout(step)));
        }
        match self.step(step, state, ctx) {
            Ok(true) => {
                self.advance();
                if self.current().is_none() {
                    return ScriptOutcome::Finished;
                }
                ScriptOutcome::Running
            }
            Ok(false) => ScriptOutcome::Running,
            Err(e) => ScriptOutcome::Failed(format!("{step:?}: {e:#}")),
        }
    }

    /// One step; `Ok(true)` when it is done.
    fn step(&mut self, step: ScriptStep, state: &mut AppState, ctx: &egui::Context) -> anyhow::Result<bool> {
        use ScriptStep as S;
        match step {
            S::EnsureModels => {
                state.poll_starter();
                if state.selected_model.is_some() {
                    return Ok(true);
                }
                if state.starter.is_none() {
                    let c = ctx.clone();
                    state.start_starter_training(move || c.request_repaint())?;
                }
                if let Some(Err(why)) = state.starter.as_ref().and_then(|s| s.finished.clone()) {
                    anyhow::bail!("{why}");
                }
                Ok(false)
            }
            S::CreateParticipant => {
                let existing = state.store.participants()?;
                let n = (1..)
                    .find(|n| !existing.iter().any(|p| p.code == format!("S{n}")))
                    .unwrap_or(1);
                let profile = SHIPPED_PARTICIPANTS
                    .get(self.script.profile)
                    .ok_or_else(|| anyhow::anyhow!("no shipped participant {}", self.script.profile))?;
                let row = state.create_participant(&NewParticipant {
                    code: format!("S{n}"),
                    name: Some("scripted session".into()),
                    notes: "created by `fabco app --script`".into(),
                    synthetic_profile_toml: Some(profile.1.to_owned()),
                })?;
                self.participant_id = Some(row.id);
                Ok(true)
            }
            S::OpenSession => {
                let id = self
                    .participant_id
                    .ok_or_else(|| anyhow::anyhow!("no participant"))?;
                let p = state.store.participant(id)?;
                state.open_session(&p, self.script.condition, 1, &SourceChoice::Synthetic)?;
                Ok(true)
            }
            S::StartDemonstration => {
                let now = ctx.input(|i| i.time);
                let session = state
                    .session
                    .as_mut()
                    .ok_or_else(|| anyhow::anyhow!("no session"))?;
                session.start(now)?;
                Ok(true)
            }
            S::AwaitFeedback => Ok(state
                .session
                .as_ref()
                .is_some_and(|s| matches!(s.phase, Phase::Review(_)))),
            S::HoldFeedback => {
                self.hold_stats.frame();
                ctx.request_repaint();
                Ok(self.step_began.elapsed().as_secs_f64() >= self.script.hold_feedback_secs)
            }
            S::Accept => {
                let session = state
                    .session
                    .as_mut()
                    .ok_or_else(|| anyhow::anyhow!("no session"))?;
                let saved = session.accept(&mut state.store)?;
                self.saved_id = Some(saved.demonstration_id);
                Ok(true)
            }
            S::Quit => {
                let id = self
                    .saved_id
                    .ok_or_else(|| anyhow::anyhow!("nothing was saved"))?;
                let stored = state.store.load_demonstration(id)?;
                if stored.steps.is_empty() || stored.row.frames == 0 {
                    anyhow::bail!("demonstration {id} is in the store without its steps or frames");
                }
                println!(
                    "script: demonstration {id} stored ({} frames, {} steps, mean w {:.3}) in {}",
                    stored.row.frames,
                    stored.steps.len(),
                    stored.row.mean_w.unwrap_or(f64::NAN),
                    state.store.path().display()
                );
                Ok(true)
            }
        }
    }
}
