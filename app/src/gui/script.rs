//! A scripted session: the app drives itself through the bench workflow with the same
//! operations the buttons call (setup → one synthetic demonstration → accept → quit), for
//! the real-window smoke test, screenshots and frame-time measurements. `fabco app --script
//! accept-one` runs it; the app exits 0 when every step succeeded. `--script train-<preset>`
//! starts a dynamics training from the Training screen and holds that screen while it trains
//! (the frame-time measurement beside a training, and the kill-mid-training test).

use std::time::{Duration, Instant};

use fabco_hw::sim::SHIPPED_PARTICIPANTS;
use fabco_learning::DynamicsPresetName;

use super::frame_stats::FrameStats;
use super::screens::ScreenId;
use super::state::{AppState, SourceChoice};
use crate::bench_session::Phase;
use crate::domain::Condition;
use crate::jobs::JobEnd;
use crate::jobs::dynamics::DynamicsJobSettings;
use crate::store::NewParticipant;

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
    /// Start a dynamics training job with the script's preset (the Training screen's button).
    StartTraining,
    /// Hold the Training screen while the job trains, for the hold time or until it ends.
    HoldTraining,
    /// Check the store records the job with its epochs, then close the window.
    QuitTraining,
    /// Hold the script's screen (`show-<screen>`) on the store as it is, for the hold time.
    HoldScreen,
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
    /// How long to hold the feedback view (or the Training screen), seconds.
    pub hold_feedback_secs: f64,
    /// The dynamics preset a training script trains.
    pub training_preset: Option<DynamicsPresetName>,
    /// The screen the script keeps on (a training script: Training; `show-<screen>`: that one;
    /// `None`: the app follows the session).
    pub screen: Option<ScreenId>,
}

/// Names accepted by [`Script::by_name`] (`train-<preset>` for every dynamics preset,
/// `show-<screen>` for every screen of the top bar).
pub const SCRIPT_NAMES: [&str; 4] = [
    "accept-one",
    "accept-one-without-feedback",
    "train-<preset>",
    "show-<screen>",
];

impl Script {
    /// A named script.
    pub fn by_name(name: &str, hold_feedback_secs: f64) -> Option<Self> {
        use ScriptStep as S;
        if let Some(preset) = name.strip_prefix("train-") {
            let preset = DynamicsPresetName::parse(preset).ok()?;
            return Some(Self {
                steps: vec![S::StartTraining, S::HoldTraining, S::QuitTraining],
                condition: Condition::WithFeedback,
                profile: 1,
                hold_feedback_secs,
                training_preset: Some(preset),
                screen: Some(ScreenId::TRAINING),
            });
        }
        if let Some(id) = name.strip_prefix("show-") {
            let screen = super::screens::all()
                .iter()
                .map(|s| s.id())
                .find(|s| s.as_str() == id)?;
            return Some(Self {
                steps: vec![S::HoldScreen],
                condition: Condition::WithFeedback,
                profile: 1,
                hold_feedback_secs,
                training_preset: None,
                screen: Some(screen),
            });
        }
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
            training_preset: None,
            screen: None,
        })
    }

    /// True for a training script (the app shows the Training screen).
    pub fn is_training(&self) -> bool {
        self.training_preset.is_some()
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
    /// Frame times while holding the feedback view or the Training screen (printed with
    /// `--frame-stats`).
    pub hold_stats: FrameStats,
    /// The hold's start was announced on stdout (`script: holding ...`, what a screenshot
    /// script waits for).
    announced_hold: bool,
}

fn timeout(step: ScriptStep) -> Duration {
    Duration::from_secs(match step {
        ScriptStep::EnsureModels => 900,
        ScriptStep::AwaitFeedback => 120,
        ScriptStep::HoldTraining => 3600,
        _ => 30,
    })
}

impl ScriptRunner {
    /// Run `script`.
    pub fn new(script: Script) -> Self {
        let hold = match script.screen {
            _ if script.is_training() => "Training screen while the job trains".to_owned(),
            Some(s) => format!("the {} screen", s.as_str()),
            None => "feedback view auto-rotating".to_owned(),
        };
        Self {
            script,
            index: 0,
            step_began: Instant::now(),
            participant_id: None,
            saved_id: None,
            hold_stats: FrameStats::start(hold),
            announced_hold: false,
        }
    }

    /// Say once on stdout that the hold of `what` began (a screenshot script waits for it).
    fn announce_hold(&mut self, what: &str) {
        if !self.announced_hold {
            self.announced_hold = true;
            println!("script: holding {what}");
            let _ = std::io::Write::flush(&mut std::io::stdout());
        }
    }

    /// True when the script trains (the app shows the Training screen).
    pub fn is_training(&self) -> bool {
        self.script.is_training()
    }

    /// The screen the script keeps on, if any.
    pub fn screen(&self) -> Option<ScreenId> {
        self.script.screen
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
                if state.selected_model.is_some() {
                    return Ok(true);
                }
                match state.training.as_ref().map(|j| j.ended.clone()) {
                    None => {
                        let c = ctx.clone();
                        state.start_starter_training(move || c.request_repaint())?;
                    }
                    Some(Some(JobEnd::Failed(why) | JobEnd::Cancelled(why))) => {
                        anyhow::bail!("{why}")
                    }
                    Some(_) => {}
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
                self.announce_hold("the feedback view");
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
            S::StartTraining => {
                let preset = self.script.training_preset.unwrap_or(DynamicsPresetName::Smoke);
                let settings = DynamicsJobSettings::from_preset(preset, &state.bench, 0);
                let c = ctx.clone();
                state.start_dynamics_training(settings, move || c.request_repaint())?;
                Ok(true)
            }
            S::HoldTraining => {
                self.announce_hold("the Training screen");
                self.hold_stats.frame();
                if state.frame_stats {
                    // Measuring frame times: draw as fast as the machine allows (the worst
                    // case for the training beside it). Otherwise the screen repaints on the
                    // job's events and twice a second, as it does for a user.
                    ctx.request_repaint();
                }
                let job = state
                    .training
                    .as_ref()
                    .ok_or_else(|| anyhow::anyhow!("no training job"))?;
                if let Some(JobEnd::Failed(why)) = &job.ended {
                    anyhow::bail!("the training failed: {why}");
                }
                Ok(!job.is_running()
                    || self.step_began.elapsed().as_secs_f64() >= self.script.hold_feedback_secs)
            }
            S::HoldScreen => {
                let what = format!("the {} screen", self.script.screen.map_or("?", ScreenId::as_str));
                self.announce_hold(&what);
                self.hold_stats.frame();
                ctx.request_repaint();
                Ok(self.step_began.elapsed().as_secs_f64() >= self.script.hold_feedback_secs)
            }
            S::QuitTraining => {
                report_training(state)?;
                Ok(true)
            }
        }
    }
}

/// Print what the scripted training job left in the store (its epochs and their rate).
fn report_training(state: &AppState) -> anyhow::Result<()> {
    let job = state
        .training
        .as_ref()
        .ok_or_else(|| anyhow::anyhow!("no training job"))?;
    let id = job
        .job_id
        .ok_or_else(|| anyhow::anyhow!("the job never reached the store"))?;
    let epochs = state.store.training_epochs(id)?;
    if epochs.is_empty() {
        anyhow::bail!("training job {id} has no epoch in the store");
    }
    // The rate of the first network between its first and last epoch (the
    // collection before it not counted), for the comparison with the CLI.
    let first = &epochs[0].model;
    let times: Vec<f64> = epochs
        .iter()
        .filter(|e| &e.model == first)
        .map(|e| e.elapsed_s)
        .collect();
    let rate = match (times.first(), times.last()) {
        (Some(a), Some(b)) if times.len() > 1 && b > a => format!(
            "{:.3} {first} epochs/s over epochs 1-{}",
            (times.len() - 1) as f64 / (b - a),
            times.len()
        ),
        _ => "too few epochs for a rate".to_owned(),
    };
    println!(
        "script: training job {id} recorded {} epoch(s) in {} ({rate}; {})",
        epochs.len(),
        state.store.path().display(),
        job.stage
    );
    Ok(())
}
