//! Training: collect robot motion on the bench and train the IDM / FDM (a preset's sizes or
//! custom ones) as a background job, with live loss curves, epochs per second, the time left
//! and Cancel (the models from before stay selected); every job of the store with its curve.

use fabco_learning::{DynamicsPresetName, StudyPresetName};

use super::{Screen, ScreenId};
use crate::domain::Condition;
use crate::gui::loss_plot::loss_plot;
use crate::gui::state::AppState;
use crate::jobs::dynamics::DynamicsJobSettings;
use crate::jobs::policies::PoliciesJobSettings;
use crate::jobs::{Curve, push_epoch};
use crate::store::{JobState, TrainingJobRow};

/// The settings form, as typed (parsed when the job starts).
#[derive(Debug, Clone, PartialEq)]
struct Form {
    preset: DynamicsPresetName,
    trajectories: String,
    idm_hidden: String,
    idm_epochs: String,
    fdm_hidden: String,
    fdm_epochs: String,
    seed: String,
}

fn widths(h: &[usize]) -> String {
    h.iter().map(ToString::to_string).collect::<Vec<_>>().join("-")
}

impl Form {
    fn from_preset(name: DynamicsPresetName, seed: u64) -> Self {
        let p = name.preset();
        Self {
            preset: name,
            trajectories: p.trajectories.to_string(),
            idm_hidden: widths(&p.idm.hidden),
            idm_epochs: p.idm.train.epochs.to_string(),
            fdm_hidden: widths(&p.fdm.hidden),
            fdm_epochs: p.fdm.train.epochs.to_string(),
            seed: seed.to_string(),
        }
    }

    /// The job's settings, or what is wrong with the form.
    fn settings(&self, state: &AppState) -> Result<DynamicsJobSettings, String> {
        let number = |what: &str, text: &str| -> Result<usize, String> {
            text.trim()
                .parse::<usize>()
                .map_err(|_| format!("{what}: `{text}` is not a whole number"))
        };
        let hidden = |what: &str, text: &str| -> Result<Vec<usize>, String> {
            text.split(['-', ',', ' '])
                .filter(|t| !t.is_empty())
                .map(|t| number(what, t))
                .collect()
        };
        let seed = self
            .seed
            .trim()
            .parse::<u64>()
            .map_err(|_| format!("seed: `{}` is not a whole number", self.seed))?;
        let mut s = DynamicsJobSettings::from_preset(self.preset, &state.bench, seed);
        s.preset.trajectories = number("trajectories", &self.trajectories)?;
        s.preset.idm.hidden = hidden("IDM hidden widths", &self.idm_hidden)?;
        s.preset.idm.train.epochs = number("IDM epochs", &self.idm_epochs)?;
        s.preset.fdm.hidden = hidden("FDM hidden widths", &self.fdm_hidden)?;
        s.preset.fdm.train.epochs = number("FDM epochs", &self.fdm_epochs)?;
        s.validate().map_err(|e| format!("{e:#}"))?;
        Ok(s)
    }
}

/// A job of the store with its curves, read when the store changed.
#[derive(Debug, Clone)]
struct StoredJob {
    row: TrainingJobRow,
    curves: Vec<Curve>,
    /// Seconds from the start to the last epoch.
    last_epoch_s: f64,
}

/// A participant with accepted demonstrations per condition.
#[derive(Debug, Clone)]
struct Participant {
    id: i64,
    code: String,
    with_feedback: usize,
    without_feedback: usize,
}

#[derive(Debug, Clone)]
struct History {
    revision: (u64, i64),
    jobs: Vec<StoredJob>,
    participants: Vec<Participant>,
}

/// The policies form.
#[derive(Debug, Clone)]
struct PoliciesForm {
    preset: StudyPresetName,
    chosen: std::collections::BTreeSet<i64>,
    weighting: fabco_learning::WeightingRule,
}

impl Default for PoliciesForm {
    fn default() -> Self {
        Self {
            preset: StudyPresetName::Smoke,
            chosen: Default::default(),
            weighting: fabco_learning::WeightingRule::default(),
        }
    }
}

/// The weighting rules the form offers (the weighting experiment's, with the bench's dilation
/// window), the paper's first.
fn offered_rules(bench: &fabco_hw::BenchConfig) -> [fabco_learning::WeightingRule; 6] {
    use fabco_learning::WeightingRule as R;
    [
        R::W,
        R::Unweighted,
        R::WCalibrated,
        R::THRESHOLD,
        R::Dilated {
            window_steps: fabco_learning::weighting::dilation_window_steps(bench),
        },
        R::DEMO_P10,
    ]
}

/// The training screen.
#[derive(Debug, Default)]
pub struct TrainingScreen {
    form: Option<Form>,
    policies: PoliciesForm,
    history: Option<History>,
    /// The stored job whose curve is shown when no job runs in this session.
    shown: Option<i64>,
}

/// The store's jobs with their curves and the participants' accepted demonstrations. A job that
/// ended and was read before (`previous`) keeps its curves: only new and running jobs are read
/// again when the store changes (every epoch while a job trains).
fn read_history(state: &AppState, previous: Option<&History>) -> crate::store::StoreResult<History> {
    let store = &state.store;
    let revision = store.revision()?;
    let mut jobs = Vec::new();
    for row in store.training_jobs()? {
        let known = previous
            .and_then(|h| h.jobs.iter().find(|j| j.row == row))
            .filter(|j| j.row.state != JobState::Running);
        if let Some(j) = known {
            jobs.push(j.clone());
            continue;
        }
        let epochs = store.training_epochs(row.id)?;
        let last_epoch_s = epochs.iter().map(|e| e.elapsed_s).fold(0.0, f64::max);
        let mut curves = Vec::new();
        for e in &epochs {
            push_epoch(&mut curves, &e.model, e.report());
        }
        jobs.push(StoredJob {
            row,
            curves,
            last_epoch_s,
        });
    }
    let sessions = store.sessions()?;
    let mut participants = Vec::new();
    for p in store.participants()? {
        let mut counts = [0usize; 2];
        for s in sessions.iter().filter(|s| s.participant_id == p.id) {
            counts[usize::from(s.condition == Condition::WithoutFeedback)] +=
                store.session_progress(s.id)?.accepted;
        }
        participants.push(Participant {
            id: p.id,
            code: p.code,
            with_feedback: counts[0],
            without_feedback: counts[1],
        });
    }
    Ok(History {
        revision,
        jobs,
        participants,
    })
}

fn state_label(s: JobState) -> &'static str {
    match s {
        JobState::Running => "running",
        JobState::Finished => "finished",
        JobState::Cancelled => "cancelled",
        JobState::Failed => "failed",
        JobState::Interrupted => "interrupted (app closed)",
    }
}

/// "IDM 0.0213 (epoch 5), FDM 0.0101 (epoch 6)".
fn best_summary(curves: &[Curve]) -> String {
    curves
        .iter()
        .filter_map(|c| {
            c.best()
                .map(|b| format!("{} {:.4} (epoch {})", c.model, b.val_loss, b.epoch))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

impl TrainingScreen {
    fn form_ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let form = self
            .form
            .get_or_insert_with(|| Form::from_preset(crate::starter_models::STARTER_PRESET, 0));
        let running = state.training.as_ref().is_some_and(|j| j.is_running());
        ui.add_enabled_ui(!running, |ui| {
            egui::Grid::new("training-form").num_columns(2).show(ui, |ui| {
                let l = ui.label("Preset");
                let mut chosen = form.preset;
                egui::ComboBox::from_id_salt("training-preset")
                    .selected_text(chosen.as_str())
                    .show_ui(ui, |ui| {
                        for name in DynamicsPresetName::ALL {
                            ui.selectable_value(&mut chosen, name, name.as_str());
                        }
                    })
                    .response
                    .labelled_by(l.id);
                if chosen != form.preset {
                    let seed = form.seed.trim().parse().unwrap_or(0);
                    *form = Form::from_preset(chosen, seed);
                }
                ui.end_row();
                for (label, text) in [
                    ("Trajectories", &mut form.trajectories),
                    ("IDM hidden widths", &mut form.idm_hidden),
                    ("IDM epochs", &mut form.idm_epochs),
                    ("FDM hidden widths", &mut form.fdm_hidden),
                    ("FDM epochs", &mut form.fdm_epochs),
                    ("Seed", &mut form.seed),
                ] {
                    let l = ui.label(label);
                    ui.add(egui::TextEdit::singleline(text).desired_width(180.0))
                        .labelled_by(l.id);
                    ui.end_row();
                }
            });
        });
        let source = if state.bench.robot.capabilities().needs_operator_go {
            format!(
                "Robot data from the {} needs the operator's go at the bench: collect it with `fabco --bench B.toml collect` (it asks before the arm moves) and train on that file with `fabco train-dynamics --data`; this form refuses to move a real arm.",
                state.bench.robot.describe()
            )
        } else {
            "Robot data from the simulated bench, through the same RobotArm path and safety layer as the real arm.".to_owned()
        };
        ui.label(format!(
            "{source} Trains on {} (its own device on the training thread).",
            state.backend.description
        ));
        let settings = form.settings(state);
        ui.horizontal(|ui| {
            let can_start = !running && settings.is_ok();
            if ui
                .add_enabled(can_start, egui::Button::new("Start training"))
                .clicked()
                && let Ok(s) = settings.clone()
            {
                let ctx = ui.ctx().clone();
                match state.start_dynamics_training(s, move || ctx.request_repaint()) {
                    Ok(()) => self.shown = None,
                    Err(e) => state.notify(true, format!("{e:#}")),
                }
            }
            let cancelling = state.training.as_ref().is_some_and(|j| j.cancel_requested());
            if ui
                .add_enabled(running && !cancelling, egui::Button::new("Cancel"))
                .clicked()
                && let Some(job) = &state.training
            {
                job.cancel();
            }
        });
        if let Err(why) = settings {
            ui.colored_label(ui.visuals().error_fg_color, why);
        }
    }

    fn live_ui(&mut self, ui: &mut egui::Ui, state: &AppState) -> bool {
        let Some(job) = &state.training else {
            return false;
        };
        ui.strong(&job.title);
        if !job.backend.is_empty() {
            ui.label(format!("backend: {}", job.backend));
        }
        ui.add(egui::ProgressBar::new(job.progress).show_percentage());
        ui.label(&job.stage);
        if job.is_running() {
            let rate = job
                .epochs_per_s()
                .map_or_else(|| "measuring speed".to_owned(), |r| format!("{r:.1} epochs/s"));
            let eta = job
                .eta_s()
                .map_or_else(String::new, |s| format!(", about {s:.0} s left"));
            ui.label(format!("{rate}{eta} ({:.0} s so far)", job.elapsed_s()));
            if job.cancel_requested() {
                ui.label("cancelling: stops after the epoch in progress");
            }
            // Every event of the job wakes the UI; between events only the clock above changes,
            // so twice a second is enough and leaves the cores to the training.
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(500));
        }
        loss_plot(ui, "live-curves", &job.curves, 300.0);
        if !job.curves.is_empty() {
            ui.label(format!("kept checkpoints: {}", best_summary(&job.curves)));
        }
        true
    }

    /// Read the jobs and participants again when the store changed.
    fn refresh(&mut self, ui: &mut egui::Ui, state: &AppState) {
        let stale = match (&self.history, state.store.revision()) {
            (Some(h), Ok(r)) => h.revision != r,
            _ => true,
        };
        if stale {
            match read_history(state, self.history.as_ref()) {
                Ok(h) => self.history = Some(h),
                Err(e) => {
                    ui.colored_label(ui.visuals().error_fg_color, e.to_string());
                }
            }
        }
    }

    fn policies_ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        ui.heading("Policies: FABCO, FABCO w/o weighting, FABCO w/o FB, BCO");
        let Some(history) = &self.history else { return };
        let form = &mut self.policies;
        let running = state.training.as_ref().is_some_and(|j| j.is_running());
        let Some(dynamics) = state
            .selected_model
            .and_then(|i| state.model_sets.get(i))
            .map(|m| m.dir.clone())
        else {
            ui.label("Train or choose dynamics models first: they label and weight the demonstrations.");
            return;
        };
        ui.label(format!(
            "Per participant, from the accepted demonstrations in the store (with feedback: FABCO and w/o weighting; without: w/o FB and BCO), labelled and weighted by {}.",
            dynamics.display()
        ));
        ui.add_enabled_ui(!running, |ui| {
            ui.horizontal(|ui| {
                let l = ui.label("Policy sizes");
                egui::ComboBox::from_id_salt("policies-preset")
                    .selected_text(form.preset.as_str())
                    .show_ui(ui, |ui| {
                        for name in StudyPresetName::ALL {
                            ui.selectable_value(&mut form.preset, name, name.as_str());
                        }
                    })
                    .response
                    .labelled_by(l.id);
                let l = ui.label("Weighting of FABCO and w/o FB");
                egui::ComboBox::from_id_salt("policies-weighting")
                    .selected_text(form.weighting.name())
                    .show_ui(ui, |ui| {
                        for rule in offered_rules(&state.bench) {
                            let text = if rule == fabco_learning::WeightingRule::W {
                                "w (the paper's)".to_owned()
                            } else {
                                rule.name()
                            };
                            ui.selectable_value(&mut form.weighting, rule, text);
                        }
                    })
                    .response
                    .labelled_by(l.id);
            });
            if history.participants.is_empty() {
                ui.label("No participants yet.");
            }
            for p in &history.participants {
                let usable = p.with_feedback >= 2 && p.without_feedback >= 2;
                let mut on = form.chosen.contains(&p.id) && usable;
                let text = format!(
                    "{}: {} accepted with feedback, {} without",
                    p.code, p.with_feedback, p.without_feedback
                );
                let r = ui.add_enabled(usable, egui::Checkbox::new(&mut on, text));
                if r.changed() {
                    if on {
                        form.chosen.insert(p.id);
                    } else {
                        form.chosen.remove(&p.id);
                    }
                }
            }
        });
        let participants: Vec<i64> = history
            .participants
            .iter()
            .filter(|p| form.chosen.contains(&p.id))
            .map(|p| p.id)
            .collect();
        if ui
            .add_enabled(
                !running && !participants.is_empty(),
                egui::Button::new("Train the four policies"),
            )
            .clicked()
        {
            let settings = PoliciesJobSettings {
                weighting: form.weighting,
                ..PoliciesJobSettings::from_preset(form.preset, participants, dynamics, state.feasibility)
            };
            let ctx = ui.ctx().clone();
            let started = state.start_policy_training(settings, move || ctx.request_repaint());
            match started {
                Ok(()) => self.shown = None,
                Err(e) => state.notify(true, format!("{e:#}")),
            }
        }
    }

    fn history_ui(&mut self, ui: &mut egui::Ui, show_curve: bool) {
        let Some(history) = &self.history else { return };
        if show_curve {
            let shown = self
                .shown
                .and_then(|id| history.jobs.iter().find(|j| j.row.id == id))
                .or_else(|| history.jobs.first());
            if let Some(j) = shown {
                ui.strong(format!("Job {} ({})", j.row.id, state_label(j.row.state)));
                loss_plot(ui, "stored-curves", &j.curves, 300.0);
            }
        }
        ui.add_space(8.0);
        ui.heading("Jobs in the store");
        if history.jobs.is_empty() {
            ui.label("No training jobs yet.");
            return;
        }
        let mut show = None;
        egui::Grid::new("training-jobs")
            .striped(true)
            .num_columns(7)
            .show(ui, |ui| {
                for h in [
                    "job",
                    "state",
                    "backend",
                    "epochs",
                    "best validation L1",
                    "time",
                    "models",
                ] {
                    ui.label(egui::RichText::new(h).strong());
                }
                ui.end_row();
                for j in &history.jobs {
                    if ui.button(format!("Job {}", j.row.id)).clicked() {
                        show = Some(j.row.id);
                    }
                    ui.label(state_label(j.row.state));
                    ui.label(&j.row.backend);
                    ui.label(j.curves.iter().map(|c| c.epochs.len()).sum::<usize>().to_string());
                    ui.label(best_summary(&j.curves));
                    ui.label(format!("{:.1} s", j.last_epoch_s));
                    ui.label(
                        j.row
                            .model_dir
                            .as_deref()
                            .or(j.row.message.as_deref())
                            .unwrap_or(""),
                    );
                    ui.end_row();
                }
            });
        if show.is_some() {
            self.shown = show;
        }
    }
}

impl ScreenId {
    /// Robot data, dynamics models and their curves.
    pub const TRAINING: Self = Self("training");
}

impl Screen for TrainingScreen {
    fn id(&self) -> ScreenId {
        ScreenId::TRAINING
    }

    fn title(&self) -> &'static str {
        "Training"
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &eframe::Frame, state: &mut AppState) -> Option<ScreenId> {
        self.refresh(ui, state);
        egui::ScrollArea::vertical().show(ui, |ui| {
            ui.heading("Dynamics models (IDM + FDM) from random robot motion");
            self.form_ui(ui, state);
            ui.separator();
            self.policies_ui(ui, state);
            ui.separator();
            let live_id = state.training.as_ref().and_then(|j| j.job_id);
            let live = (self.shown.is_none() || self.shown == live_id) && self.live_ui(ui, state);
            self.history_ui(ui, !live);
        });
        None
    }
}
