//! Session setup: the bench, the dynamics models (trained on the spot when there are none),
//! the participant, the condition in its counterbalanced order, the number of demonstrations
//! and the demonstration source.

use fabco_hw::sim::{ParticipantConfig, SHIPPED_PARTICIPANTS};

use super::{Screen, ScreenId};
use crate::domain::Condition;
use crate::gui::bench_selector::BenchSelector;
use crate::gui::state::{AppState, SourceChoice};
use crate::jobs::arm_run::ArmRun;
use crate::starter_models;
use crate::store::{NewParticipant, ParticipantRow};

/// The setup screen's own state (the form).
#[derive(Debug)]
pub struct SetupScreen {
    bench: BenchSelector,
    /// Selected participant (store id); `None`: the new-participant form.
    participant_id: Option<i64>,
    new_code: String,
    new_name: String,
    new_notes: String,
    /// Index into the shipped synthetic participants; `None`: no synthetic demonstrator.
    new_profile: Option<usize>,
    condition: Option<Condition>,
    demonstrations: usize,
    source: SourceChoice,
    /// The motion capture being connected on a worker for a session to open.
    connecting: Option<PendingMocap>,
}

/// A session waiting for its motion-capture connection (made on a worker, as the arm's runs
/// are, so the window keeps drawing while Motive is slow to answer).
#[derive(Debug)]
struct PendingMocap {
    participant: ParticipantRow,
    condition: Condition,
    demonstrations: usize,
    run: ArmRun<crate::demonstrate::MocapSource>,
}

impl Default for SetupScreen {
    fn default() -> Self {
        Self {
            bench: BenchSelector::default(),
            participant_id: None,
            new_code: String::new(),
            new_name: String::new(),
            new_notes: String::new(),
            new_profile: Some(0),
            condition: None,
            demonstrations: 50,
            source: SourceChoice::Synthetic,
            connecting: None,
        }
    }
}

fn profile_name(i: usize) -> String {
    ParticipantConfig::shipped()
        .get(i)
        .map_or_else(|| "?".into(), |c| format!("{} — {}", c.name, c.description))
}

impl SetupScreen {
    /// Fill the new-participant form with a free code.
    fn suggest_code(&mut self, existing: &[ParticipantRow]) {
        if self.new_code.is_empty() {
            let n = (1..)
                .find(|n| !existing.iter().any(|p| p.code == format!("P{n}")))
                .unwrap_or(1);
            self.new_code = format!("P{n}");
            self.new_profile = Some((n - 1) % SHIPPED_PARTICIPANTS.len());
        }
    }

    fn models_ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        ui.heading("Dynamics models (IDM + FDM)");
        let training = state.training.as_ref().filter(|j| j.is_running());
        if let Some(st) = training {
            ui.add(egui::ProgressBar::new(st.progress).show_percentage());
            ui.label(&st.stage);
            if !st.backend.is_empty() {
                ui.label(format!("backend: {}", st.backend));
            }
            // The job's events wake the UI; the bar needs no frames in between.
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(500));
            return;
        }
        if state.model_sets.is_empty() {
            ui.colored_label(
                ui.visuals().warn_fg_color,
                "No dynamics models yet. Scoring a demonstration needs an IDM and an FDM learned from the robot's own random motion.",
            );
            let ctx = ui.ctx().clone();
            if ui
                .button(format!(
                    "Collect robot data and train the models ({})",
                    starter_models::time_estimate()
                ))
                .clicked()
                && let Err(e) = state.start_starter_training(move || ctx.request_repaint())
            {
                state.notify(true, format!("{e:#}"));
            }
            ui.label(format!(
                "This runs `{}` on the bench's arm (Bench, above). For better models run `fabco collect --preset quick && fabco train-dynamics --preset quick` in a terminal ({}), then Refresh.",
                starter_models::equivalent_command(),
                starter_models::QUICK_TIME_MEASURED
            ));
        } else {
            let current = state
                .selected_model
                .and_then(|i| state.model_sets.get(i))
                .map_or_else(|| "choose".to_owned(), |s| s.dir.display().to_string());
            let mut chosen = state.selected_model;
            let l = ui.label("Models to score with");
            egui::ComboBox::from_id_salt("models")
                .selected_text(current)
                .width(ui.available_width().min(460.0))
                .show_ui(ui, |ui| {
                    for (i, s) in state.model_sets.iter().enumerate() {
                        ui.selectable_value(&mut chosen, Some(i), s.label());
                    }
                })
                .response
                .labelled_by(l.id);
            state.selected_model = chosen;
            if let Some(s) = state.selected_model.and_then(|i| state.model_sets.get(i)) {
                ui.label(format!("made by: {}", s.made_by));
                ui.label(&s.summary);
            }
        }
        if ui.button("Refresh").clicked() {
            state.refresh_models();
        }
    }

    fn participant_ui(&mut self, ui: &mut egui::Ui, state: &mut AppState, participants: &[ParticipantRow]) {
        ui.heading("Participant");
        let selected_text = self
            .participant_id
            .and_then(|id| participants.iter().find(|p| p.id == id))
            .map_or_else(|| "New participant…".to_owned(), participant_label);
        egui::ComboBox::from_label("Participant")
            .selected_text(selected_text)
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut self.participant_id, None, "New participant…");
                for p in participants {
                    ui.selectable_value(&mut self.participant_id, Some(p.id), participant_label(p));
                }
            });
        if self.participant_id.is_some() {
            return;
        }
        self.suggest_code(participants);
        egui::Grid::new("new participant").num_columns(2).show(ui, |ui| {
            let l = ui.label("Participant ID");
            ui.text_edit_singleline(&mut self.new_code).labelled_by(l.id);
            ui.end_row();
            let l = ui.label("Name (optional)");
            ui.text_edit_singleline(&mut self.new_name).labelled_by(l.id);
            ui.end_row();
            let l = ui.label("Notes");
            ui.text_edit_multiline(&mut self.new_notes).labelled_by(l.id);
            ui.end_row();
            let l = ui.label("Synthetic demonstrator");
            egui::ComboBox::from_id_salt("profile")
                .selected_text(
                    self.new_profile
                        .map_or_else(|| "none (a person demonstrates)".into(), profile_name),
                )
                .width(360.0)
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut self.new_profile, None, "none (a person demonstrates)");
                    for i in 0..SHIPPED_PARTICIPANTS.len() {
                        ui.selectable_value(&mut self.new_profile, Some(i), profile_name(i));
                    }
                })
                .response
                .labelled_by(l.id);
            ui.end_row();
        });
        if ui.button("Create participant").clicked() {
            let p = NewParticipant {
                code: self.new_code.clone(),
                name: Some(self.new_name.clone()),
                notes: self.new_notes.clone(),
                synthetic_profile_toml: self
                    .new_profile
                    .and_then(|i| SHIPPED_PARTICIPANTS.get(i))
                    .map(|(_, t)| (*t).to_owned()),
            };
            match state.create_participant(&p) {
                Ok(row) => {
                    state.notify(false, format!("participant {} created", row.code));
                    self.participant_id = Some(row.id);
                    self.new_code.clear();
                    self.new_name.clear();
                    self.new_notes.clear();
                }
                Err(e) => state.notify(true, format!("{e:#}")),
            }
        }
    }

    fn condition_ui(&mut self, ui: &mut egui::Ui, state: &AppState, p: &ParticipantRow) -> Option<Condition> {
        ui.heading("Condition");
        let order = Condition::counterbalanced_order(p.ordinal);
        ui.label(format!(
            "Counterbalanced order for {}: 1. {}, 2. {}",
            p.code,
            order[0].label(),
            order[1].label()
        ));
        // Suggest the first condition not yet complete.
        // Each condition's progress, read from the store once per frame.
        let progress = order.map(|c| {
            state
                .store
                .session_for(p.id, c)
                .ok()
                .flatten()
                .and_then(|s| state.store.session_progress(s.id).ok())
        });
        let suggested = order
            .into_iter()
            .zip(&progress)
            .find(|(_, pr)| pr.as_ref().is_none_or(|pr| !pr.is_done()))
            .map_or(order[0], |(c, _)| c);
        let mut condition = self.condition.unwrap_or(suggested);
        for (c, pr) in order.into_iter().zip(&progress) {
            let status = match pr {
                Some(pr) => format!(" — {} of {} accepted", pr.accepted, pr.target),
                None => String::new(),
            };
            ui.radio_value(
                &mut condition,
                c,
                format!(
                    "{}{status}",
                    match c {
                        Condition::WithFeedback => "With feasibility feedback",
                        Condition::WithoutFeedback => "Without feedback (control)",
                    }
                ),
            );
        }
        self.condition = Some(condition);
        Some(condition)
    }
}

impl SetupScreen {
    /// Condition, number of demonstrations, source and the start button.
    fn session_ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) -> Option<ScreenId> {
        let Some(p) = self
            .participant_id
            .and_then(|id| state.store.participant(id).ok())
        else {
            ui.heading("Session");
            ui.label("Create or pick a participant (left) to choose the condition and start a session.");
            return None;
        };
        let condition = self.condition_ui(ui, state, &p);
        ui.separator();
        ui.heading("Demonstrations");
        let existing = condition.and_then(|c| state.store.session_for(p.id, c).ok().flatten());
        match &existing {
            Some(s) => {
                ui.label(format!(
                    "{} per condition (set when the session began)",
                    s.demonstrations_target
                ));
            }
            None => {
                ui.horizontal(|ui| {
                    let l = ui.label("Demonstrations per condition");
                    ui.add(egui::DragValue::new(&mut self.demonstrations).range(1..=500))
                        .labelled_by(l.id);
                });
            }
        }
        ui.label("Source");
        let has_profile = p.synthetic_profile_toml.is_some();
        if !has_profile && self.source == SourceChoice::Synthetic {
            self.source = SourceChoice::Teleoperation;
        }
        ui.add_enabled_ui(has_profile, |ui| {
            ui.radio_value(
                &mut self.source,
                SourceChoice::Synthetic,
                "Synthetic participant (played in real time)",
            );
        });
        ui.radio_value(
            &mut self.source,
            SourceChoice::Teleoperation,
            "Teleoperation (keyboard and mouse)",
        );
        let natnet = state.bench.mocap.tracker == fabco_hw::config::TrackerKind::Natnet;
        if !natnet && self.source == SourceChoice::MotionCapture {
            self.source = SourceChoice::Teleoperation;
        }
        ui.add_enabled_ui(natnet, |ui| {
            ui.radio_value(
                &mut self.source,
                SourceChoice::MotionCapture,
                format!(
                    "Motion capture (OptiTrack at {}; bodies `{}` and `{}`)",
                    state.bench.mocap.natnet.server,
                    state.bench.mocap.natnet.interface_body,
                    state.bench.mocap.natnet.pipette_body
                ),
            );
        });
        ui.separator();
        let condition = condition?;
        let label = match &existing {
            Some(s) => match state.store.session_progress(s.id) {
                Ok(pr) if pr.is_done() => "Open session (complete)".to_owned(),
                Ok(pr) => format!(
                    "Resume session — demonstration {} of {}",
                    pr.next_index(),
                    pr.target
                ),
                Err(_) => "Resume session".to_owned(),
            },
            None => "Start session".to_owned(),
        };
        let ready = state.selected_model.is_some() && self.connecting.is_none();
        let mut go = self.poll_connecting(state);
        if ui.add_enabled(ready, egui::Button::new(label)).clicked() {
            if self.source == SourceChoice::MotionCapture {
                self.connect_mocap(ui.ctx(), state, p.clone(), condition);
            } else {
                match state.open_session(&p, condition, self.demonstrations, &self.source) {
                    Ok(()) => go = Some(ScreenId::BENCH),
                    Err(e) => state.notify(true, format!("{e:#}")),
                }
            }
        }
        if self.connecting.is_some() {
            ui.horizontal(|ui| {
                ui.spinner();
                ui.label("connecting to the motion capture…");
            });
        }
        if !ready {
            ui.label("Train or choose dynamics models first.");
        }
        go
    }
}

impl SetupScreen {
    /// Connect the motion capture on a worker; the session opens when it answers.
    fn connect_mocap(
        &mut self,
        ctx: &egui::Context,
        state: &mut AppState,
        participant: ParticipantRow,
        condition: Condition,
    ) {
        let (bench, ctx) = (state.bench.clone(), ctx.clone());
        let connect = move |_: &_| Ok(crate::demonstrate::MocapSource::connect(&bench)?);
        match ArmRun::spawn("fabco-mocap-connect", move || ctx.request_repaint(), connect) {
            Ok(run) => {
                self.connecting = Some(PendingMocap {
                    participant,
                    condition,
                    demonstrations: self.demonstrations,
                    run,
                });
            }
            Err(e) => state.notify(true, format!("{e:#}")),
        }
    }

    /// Open the session whose motion capture answered; the bench screen when it opened.
    fn poll_connecting(&mut self, state: &mut AppState) -> Option<ScreenId> {
        let pending = self.connecting.as_mut()?;
        pending.run.poll();
        let answer = pending.run.result.take()?;
        let p = self.connecting.take()?;
        let opened = answer.map_err(anyhow::Error::msg).and_then(|source| {
            state.open_session_from(&p.participant, p.condition, p.demonstrations, Box::new(source))
        });
        match opened {
            Ok(()) => Some(ScreenId::BENCH),
            Err(e) => {
                state.notify(true, format!("{e:#}"));
                None
            }
        }
    }
}

fn participant_label(p: &ParticipantRow) -> String {
    match &p.name {
        Some(n) => format!("{} — {n}", p.code),
        None => p.code.clone(),
    }
}

impl ScreenId {
    /// Bench, participant, condition, models.
    pub const SETUP: Self = Self("setup");
}

impl Screen for SetupScreen {
    fn id(&self) -> ScreenId {
        ScreenId::SETUP
    }

    fn title(&self) -> &'static str {
        "Setup"
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &eframe::Frame, state: &mut AppState) -> Option<ScreenId> {
        let participants = match state.store.participants() {
            Ok(p) => p,
            Err(e) => {
                ui.colored_label(ui.visuals().error_fg_color, format!("{e}"));
                return None;
            }
        };
        if self.participant_id.is_none()
            && self.new_code.is_empty()
            && let Some(resume) = first_open_session(state, &participants)
        {
            self.participant_id = Some(resume.0);
            self.condition = Some(resume.1);
        }
        let mut go = None;
        egui::ScrollArea::vertical().show(ui, |ui| {
            ui.columns(2, |cols| {
                let [left, right] = cols else { return };
                self.bench.ui(left, state);
                left.separator();
                self.models_ui(left, state);
                left.separator();
                self.participant_ui(left, state, &participants);
                go = self.session_ui(right, state);
            });
        });
        go
    }
}

/// The first participant with an incomplete session (to resume after a restart).
fn first_open_session(state: &AppState, participants: &[ParticipantRow]) -> Option<(i64, Condition)> {
    let sessions = state.store.sessions().ok()?;
    sessions
        .iter()
        .filter(|s| !s.completed)
        .find(|s| participants.iter().any(|p| p.id == s.participant_id))
        .map(|s| (s.participant_id, s.condition))
}
