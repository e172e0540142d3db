//! Every participant's sessions and their progress; continue an interrupted one. Feasibility
//! is listed only for sessions with feedback (the control condition never shows it). An
//! accepted demonstration can be replayed on the bench's arm (the simulator, or the UR5e after
//! the operator's go).

use super::{Screen, ScreenId};
use crate::domain::{AttemptStatus, Condition};
use crate::gui::state::{AppState, SourceChoice};

/// The sessions screen.
#[derive(Debug, Default)]
pub struct SessionsScreen {
    /// The demonstration picked for a replay (store id).
    replay_pick: Option<i64>,
}

impl ScreenId {
    /// Every session and its progress.
    pub const SESSIONS: Self = Self("sessions");
}

impl Screen for SessionsScreen {
    fn id(&self) -> ScreenId {
        ScreenId::SESSIONS
    }

    fn title(&self) -> &'static str {
        "Sessions"
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &eframe::Frame, state: &mut AppState) -> Option<ScreenId> {
        ui.heading("Sessions");
        ui.label(format!("store: {}", state.store.path().display()));
        let (participants, sessions) = match (state.store.participants(), state.store.sessions()) {
            (Ok(p), Ok(s)) => (p, s),
            (Err(e), _) | (_, Err(e)) => {
                ui.colored_label(ui.visuals().error_fg_color, e.to_string());
                return None;
            }
        };
        // Each session's attempts, read once a frame for the table and the replay picker.
        let attempts: Vec<Vec<crate::store::DemonstrationRow>> = sessions
            .iter()
            .map(|s| state.store.demonstrations(s.id).unwrap_or_default())
            .collect();
        if sessions.is_empty() {
            ui.label("No sessions yet: start one in Setup.");
        }
        let mut open = None;
        let mut tlx = None;
        egui::Grid::new("sessions")
            .striped(true)
            .num_columns(6)
            .show(ui, |ui| {
                for h in [
                    "participant",
                    "condition",
                    "order",
                    "accepted",
                    "redone / rejected",
                    "",
                ] {
                    ui.label(egui::RichText::new(h).strong());
                }
                ui.end_row();
                for (s, demos) in sessions.iter().zip(&attempts) {
                    let Some(p) = participants.iter().find(|p| p.id == s.participant_id) else {
                        continue;
                    };
                    let accepted: Vec<_> = demos
                        .iter()
                        .filter(|d| d.status == AttemptStatus::Accepted)
                        .collect();
                    let other = demos.len() - accepted.len();
                    ui.label(&p.code);
                    ui.label(s.condition.label());
                    ui.label(s.order_index.to_string());
                    let mean_w =
                        (s.condition == Condition::WithFeedback && !accepted.is_empty()).then(|| {
                            accepted.iter().filter_map(|d| d.mean_w).sum::<f64>() / accepted.len() as f64
                        });
                    ui.label(match mean_w {
                        Some(w) => format!(
                            "{} of {} (mean w {w:.2})",
                            accepted.len(),
                            s.demonstrations_target
                        ),
                        None => format!("{} of {}", accepted.len(), s.demonstrations_target),
                    });
                    ui.label(other.to_string());
                    if s.completed {
                        if ui
                            .button(format!("NASA-TLX {} {}", p.code, s.condition.label()))
                            .clicked()
                        {
                            tlx = Some((p.id, s.condition));
                        }
                    } else if ui
                        .button(format!("Continue {} {}", p.code, s.condition.label()))
                        .clicked()
                    {
                        open = Some((p.clone(), s.condition, s.demonstrations_target));
                    }
                    ui.end_row();
                }
            });
        ui.separator();
        self.replay_ui(ui, state, &sessions, &attempts, &participants);
        if let Some(request) = tlx {
            state.tlx_request = Some(request);
            return Some(ScreenId::QUESTIONNAIRE);
        }
        if let Some((p, condition, target)) = open {
            let source = if p.synthetic_profile_toml.is_some() {
                SourceChoice::Synthetic
            } else {
                SourceChoice::Teleoperation
            };
            match state.open_session(&p, condition, target, &source) {
                Ok(()) => return Some(ScreenId::BENCH),
                Err(e) => state.notify(true, format!("{e:#}")),
            }
        }
        None
    }
}

impl SessionsScreen {
    /// Pick an accepted demonstration and play it on the bench's arm.
    fn replay_ui(
        &mut self,
        ui: &mut egui::Ui,
        state: &mut AppState,
        sessions: &[crate::store::SessionRow],
        attempts: &[Vec<crate::store::DemonstrationRow>],
        participants: &[crate::store::ParticipantRow],
    ) {
        ui.heading("Replay a demonstration on the arm");
        let mut choices: Vec<(i64, String)> = Vec::new();
        for (s, demos) in sessions.iter().zip(attempts) {
            let Some(p) = participants.iter().find(|p| p.id == s.participant_id) else {
                continue;
            };
            for d in demos {
                if let (AttemptStatus::Accepted, Some(i)) = (d.status, d.accepted_index) {
                    choices.push((d.id, format!("{} {} #{i}", p.code, s.condition.label())));
                }
            }
        }
        if choices.is_empty() {
            ui.label("No accepted demonstration yet.");
            return;
        }
        let pick = self
            .replay_pick
            .filter(|id| choices.iter().any(|(c, _)| c == id))
            .unwrap_or(choices[0].0);
        let mut chosen = pick;
        let running = state
            .replay
            .as_ref()
            .is_some_and(crate::jobs::replay::ReplayRun::is_running);
        let arm_busy = state.bench.robot.capabilities().one_motion_at_a_time
            && state
                .training
                .as_ref()
                .is_some_and(crate::jobs::TrainingJob::is_running);
        ui.add_enabled_ui(!running, |ui| {
            let l = ui.label("Demonstration");
            egui::ComboBox::from_id_salt("replay-demonstration")
                .selected_text(
                    choices
                        .iter()
                        .find(|(c, _)| *c == pick)
                        .map_or("", |(_, t)| t.as_str()),
                )
                .show_ui(ui, |ui| {
                    for (id, text) in &choices {
                        ui.selectable_value(&mut chosen, *id, text);
                    }
                })
                .response
                .labelled_by(l.id);
        });
        self.replay_pick = Some(chosen);
        let arm = format!("the {}", state.bench.robot.describe());
        if ui
            .add_enabled(
                !running && !arm_busy,
                egui::Button::new(format!("Replay on {arm}")),
            )
            .clicked()
        {
            let ctx = ui.ctx().clone();
            let started = state
                .store
                .load_demonstration(chosen)
                .map_err(anyhow::Error::from)
                .and_then(|demo| {
                    crate::jobs::replay::ReplayRun::spawn(
                        state.bench.clone(),
                        &demo,
                        std::sync::Arc::clone(&state.operator),
                        move || ctx.request_repaint(),
                    )
                });
            match started {
                Ok(r) => state.replay = Some(r),
                Err(e) => state.notify(true, format!("{e:#}")),
            }
        }
        if arm_busy {
            ui.label("A job is using the arm.");
        }
        if let Some(r) = &state.replay {
            ui.label(r.summary());
            if r.is_running() {
                if ui.button("Cancel the replay").clicked() {
                    r.cancel();
                }
                ui.ctx()
                    .request_repaint_after(std::time::Duration::from_millis(100));
            }
        }
    }
}
