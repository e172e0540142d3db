//! What every screen shares: the bench, the store, the models, the open session and the 3-D
//! view; and the operations behind the buttons (the scripted session calls the same ones).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use fabco_hw::BenchConfig;
use fabco_hw::sim::ParticipantConfig;
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::{FeasibilitySettings, SelectedBackend};

use super::scene_view::SceneView;
use crate::bench_session::BenchSession;
use crate::demonstrate::{DemonstrationSource, SyntheticSource, TeleopInput, TeleopSource};
use crate::domain::Condition;
use crate::dynamics_models::{self, LoadedModels, ModelSet};
use crate::jobs::dynamics::{self as dynamics_job, DynamicsJobSettings};
use crate::jobs::evaluation::{self as evaluation_job, EvaluationSettings};
use crate::jobs::policies::{self as policies_job, PoliciesJobSettings};
use crate::jobs::{JobEnd, TrainingJob};
use crate::starter_models::STARTER_PRESET;
use crate::store::JobKind;
use crate::store::{NewParticipant, ParticipantRow, Store};

/// How the app is started.
#[derive(Debug, Clone)]
pub struct AppOptions {
    /// The study store.
    pub store_path: PathBuf,
    /// The bench parameters.
    pub bench: BenchConfig,
    /// Folders searched for IDM/FDM pairs.
    pub model_roots: Vec<PathBuf>,
    /// Where the app writes models it trains.
    pub models_dir: PathBuf,
    /// Learning backend for scoring and training.
    pub backend: BackendChoice,
    /// MSAA samples of the 3-D view (1 or 4).
    pub msaa: u32,
    /// A scripted session to run.
    pub script: Option<super::script::Script>,
    /// Print frame-time statistics.
    pub frame_stats: bool,
    /// The 3-D view at full quality on any adapter (`--full-quality`).
    pub full_quality: bool,
}

/// Which demonstration source a session uses.
#[derive(Debug, Clone, PartialEq)]
pub enum SourceChoice {
    /// The participant's synthetic demonstrator (simulated bench).
    Synthetic,
    /// Keyboard and mouse.
    Teleoperation,
    /// The real motion capture (OptiTrack over NatNet, `[mocap.natnet]` of the bench).
    MotionCapture,
}

/// A message for the experimenter.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Notice {
    /// True for errors.
    pub is_error: bool,
    /// The words.
    pub text: String,
}

/// Shared state of the app.
pub struct AppState {
    /// Bench parameters.
    pub bench: BenchConfig,
    /// The study store.
    pub store: Store,
    /// Scoring backend.
    pub backend: SelectedBackend,
    /// What was asked for.
    pub backend_choice: BackendChoice,
    /// Searched for models.
    pub model_roots: Vec<PathBuf>,
    /// Where the app writes models.
    pub models_dir: PathBuf,
    /// Models found.
    pub model_sets: Vec<ModelSet>,
    /// The pair chosen in the setup.
    pub selected_model: Option<usize>,
    /// The training job running (or the last one, ended); one at a time.
    pub training: Option<TrainingJob>,
    /// The open session.
    pub session: Option<BenchSession>,
    /// The 3-D view.
    pub scene_view: SceneView,
    /// The last message.
    pub notice: Option<Notice>,
    /// Keyboard/mouse teleoperation this frame.
    pub teleop: TeleopInput,
    /// Feasibility settings.
    pub feasibility: FeasibilitySettings,
    /// The scripted session to run, if any.
    pub script: Option<super::script::Script>,
    /// Print frame-time statistics.
    pub frame_stats: bool,
    /// Full quality of the 3-D view was asked for on the command line (the view's checkbox is
    /// then not offered).
    pub full_quality_forced: bool,
    /// The window clears its background to the panel colour (the real window; see
    /// `FabcoApp::clear_color`), so full-screen panels need not paint it again. Off in tests,
    /// whose renderer clears to transparent.
    pub window_clears_background: bool,
    /// A screen asked for the NASA-TLX questionnaire of (participant id, condition).
    pub tlx_request: Option<(i64, Condition)>,
    /// The operator's go / stop for rollouts on a real arm.
    pub operator: std::sync::Arc<crate::jobs::operator::OperatorPanel>,
    /// A demonstration replayed on the arm (running or the last one).
    pub replay: Option<crate::jobs::replay::ReplayRun>,
    loaded: Option<LoadedModels>,
}

impl std::fmt::Debug for AppState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AppState")
            .field("store", &self.store.path())
            .field("session", &self.session)
            .finish_non_exhaustive()
    }
}

impl AppState {
    /// Open the store, pick the backend and find the models.
    pub fn new(o: AppOptions) -> Result<Self> {
        let mut store = Store::open(&o.store_path)
            .with_context(|| format!("opening the study store {}", o.store_path.display()))?;
        let cut_off = store.mark_interrupted_jobs()?;
        if cut_off > 0 {
            log::warn!("{cut_off} training job(s) were cut off when the app last closed; marked interrupted");
        }
        crate::jobs::remove_partial_folders(&o.models_dir);
        let backend = backend::select(o.backend)?;
        let mut s = Self {
            bench: o.bench,
            store,
            backend,
            backend_choice: o.backend,
            model_roots: o.model_roots,
            models_dir: o.models_dir,
            model_sets: Vec::new(),
            selected_model: None,
            training: None,
            session: None,
            scene_view: {
                let mut v = SceneView::new(o.msaa);
                v.set_force_full_quality(o.full_quality);
                v
            },
            notice: None,
            teleop: TeleopInput::default(),
            feasibility: FeasibilitySettings::default(),
            script: o.script,
            frame_stats: o.frame_stats,
            full_quality_forced: o.full_quality,
            window_clears_background: false,
            tlx_request: None,
            operator: std::sync::Arc::default(),
            replay: None,
            loaded: None,
        };
        s.refresh_models();
        Ok(s)
    }

    /// Search the model folders again (keeps the selection when it is still there).
    pub fn refresh_models(&mut self) {
        let mut roots = self.model_roots.clone();
        roots.push(self.models_dir.clone());
        let selected = self
            .selected_model
            .and_then(|i| self.model_sets.get(i))
            .map(|s| s.dir.clone());
        self.model_sets = dynamics_models::discover(&roots);
        self.selected_model = selected
            .and_then(|d| self.model_sets.iter().position(|s| s.dir == d))
            .or_else(|| (!self.model_sets.is_empty()).then_some(0));
    }

    /// `frame` without its fill where the window already cleared to the panel colour
    /// ([`Self::window_clears_background`]): on a software rasteriser every filled pixel costs.
    pub fn panel_frame(&self, frame: egui::Frame) -> egui::Frame {
        if self.window_clears_background {
            frame.fill(egui::Color32::TRANSPARENT)
        } else {
            frame
        }
    }

    /// Tell the experimenter something.
    pub fn notify(&mut self, is_error: bool, text: impl Into<String>) {
        let text = text.into();
        if is_error {
            log::warn!("{text}");
        } else {
            log::info!("{text}");
        }
        self.notice = Some(Notice { is_error, text });
    }

    /// Start training starter models in the background (the Setup screen's first-start button).
    pub fn start_starter_training(&mut self, repaint: impl Fn() + Send + Sync + 'static) -> Result<()> {
        let settings = DynamicsJobSettings::from_preset(STARTER_PRESET, &self.bench, 0);
        self.start_dynamics_training(settings, repaint)
    }

    /// Start a dynamics training job (robot data, IDM, FDM) in the background.
    pub fn start_dynamics_training(
        &mut self,
        settings: DynamicsJobSettings,
        repaint: impl Fn() + Send + Sync + 'static,
    ) -> Result<()> {
        self.start_job(|s| {
            dynamics_job::spawn(
                settings,
                s.bench.clone(),
                s.store.path().to_path_buf(),
                s.models_dir.clone(),
                s.backend_choice,
                repaint,
            )
        })
    }

    /// Start training the four policies of the settings' participants in the background.
    pub fn start_policy_training(
        &mut self,
        settings: PoliciesJobSettings,
        repaint: impl Fn() + Send + Sync + 'static,
    ) -> Result<()> {
        self.start_job(|s| {
            policies_job::spawn(
                settings,
                s.store.path().to_path_buf(),
                s.models_dir.clone(),
                s.bench.arm.control_period_secs,
                s.backend_choice,
                repaint,
            )
        })
    }

    /// Start rolling out a policies job's policies in the background.
    pub fn start_evaluation(
        &mut self,
        settings: EvaluationSettings,
        repaint: impl Fn() + Send + Sync + 'static,
    ) -> Result<()> {
        self.start_job(|s| {
            evaluation_job::spawn(
                settings,
                s.bench.clone(),
                s.store.path().to_path_buf(),
                s.backend_choice,
                std::sync::Arc::clone(&s.operator),
                repaint,
            )
        })
    }

    /// One job at a time: start the one `spawn` makes unless another runs.
    fn start_job(&mut self, spawn: impl FnOnce(&Self) -> Result<TrainingJob>) -> Result<()> {
        if self.training.as_ref().is_some_and(TrainingJob::is_running) {
            bail!("a training is already running: wait for it or cancel it");
        }
        self.training = Some(spawn(self)?);
        Ok(())
    }

    /// Take the training job's news; select its models when it finishes (a cancelled or failed
    /// job leaves the selection as it was).
    pub fn poll_training(&mut self) {
        let Some(job) = &mut self.training else { return };
        let was_running = job.is_running();
        if !job.poll() || !was_running {
            return;
        }
        match job.ended.clone() {
            Some(JobEnd::Finished(dir)) if job.kind == JobKind::Policies => {
                self.notify(false, format!("the four policies are trained: {}", dir.display()));
            }
            Some(JobEnd::Finished(_)) if job.kind == JobKind::Evaluation => {
                self.notify(false, "evaluation done: Table I is on the Results screen");
            }
            Some(JobEnd::Finished(dir)) => {
                self.refresh_models();
                self.selected_model = self.model_sets.iter().position(|s| s.dir == dir);
                self.notify(
                    false,
                    format!("dynamics models ready and selected: {}", dir.display()),
                );
            }
            Some(JobEnd::Cancelled(why)) => self.notify(
                false,
                format!("training cancelled ({why}); the models from before stay selected"),
            ),
            Some(JobEnd::Failed(why)) => self.notify(true, format!("training failed: {why}")),
            None => {}
        }
    }

    /// The selected models, loaded (and registered in the store) once.
    pub fn selected_models(&mut self) -> Result<LoadedModels> {
        let Some(set) = self.selected_model.and_then(|i| self.model_sets.get(i)).cloned() else {
            bail!("no dynamics models: train them first (the setup screen offers it)");
        };
        if let Some(l) = self.loaded.as_ref().filter(|l| l.set.dir == set.dir) {
            return Ok(l.clone());
        }
        let loaded =
            dynamics_models::load_and_register(&set, &self.backend, self.feasibility, &mut self.store)
                .with_context(|| format!("loading the dynamics models in {}", set.dir.display()))?;
        self.loaded = Some(loaded.clone());
        Ok(loaded)
    }

    /// Create a participant.
    pub fn create_participant(&mut self, p: &NewParticipant) -> Result<ParticipantRow> {
        if let Some(toml) = &p.synthetic_profile_toml {
            ParticipantConfig::from_toml_str(toml, "synthetic profile")?;
        }
        Ok(self.store.create_participant(p)?)
    }

    /// Open (or resume) `participant`'s session in `condition` and go to the bench.
    pub fn open_session(
        &mut self,
        participant: &ParticipantRow,
        condition: Condition,
        demonstrations: usize,
        source: &SourceChoice,
    ) -> Result<()> {
        let participant = self.store.participant(participant.id)?;
        let source: Box<dyn DemonstrationSource> = match source {
            SourceChoice::Synthetic => {
                let Some(toml) = &participant.synthetic_profile_toml else {
                    bail!(
                        "participant {} has no synthetic demonstrator; choose teleoperation",
                        participant.code
                    );
                };
                let cfg =
                    ParticipantConfig::from_toml_str(toml, &format!("participant {}", participant.code))?;
                Box::new(SyntheticSource::new(
                    cfg,
                    &self.bench,
                    participant.synthetic_state_json.as_deref(),
                )?)
            }
            SourceChoice::Teleoperation => Box::new(TeleopSource::new(&self.bench)?),
            SourceChoice::MotionCapture => Box::new(crate::demonstrate::MocapSource::connect(&self.bench)?),
        };
        self.open_session_with(participant, condition, demonstrations, source)
    }

    /// Open (or resume) `participant`'s session in `condition` with a source made already (the
    /// Setup screen connects the motion capture on a worker, then calls this).
    pub fn open_session_from(
        &mut self,
        participant: &ParticipantRow,
        condition: Condition,
        demonstrations: usize,
        source: Box<dyn DemonstrationSource>,
    ) -> Result<()> {
        let participant = self.store.participant(participant.id)?;
        self.open_session_with(participant, condition, demonstrations, source)
    }

    /// Open the session of `participant` (as the store has it now) with `source`.
    fn open_session_with(
        &mut self,
        participant: ParticipantRow,
        condition: Condition,
        demonstrations: usize,
        source: Box<dyn DemonstrationSource>,
    ) -> Result<()> {
        if self
            .session
            .as_ref()
            .is_some_and(|s| matches!(s.phase, crate::bench_session::Phase::Recording { .. }))
        {
            bail!("a take is being recorded; stop it first");
        }
        let models = self.selected_models()?;
        let session = BenchSession::open(
            &mut self.store,
            &self.bench,
            participant,
            condition,
            demonstrations,
            source,
            models,
        )?;
        self.session = Some(session);
        Ok(())
    }
}
