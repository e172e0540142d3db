//! Every participant's sessions and their progress; continue an interrupted one. Feasibility
//! is listed only for sessions with feedback (the control condition never shows it).

use super::{Screen, ScreenId};
use crate::gui::state::{AppState, SourceChoice};
use crate::store::{AttemptStatus, Condition};

/// The sessions screen.
#[derive(Debug, Default)]
pub struct SessionsScreen;

impl Screen for SessionsScreen {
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
                for s in &sessions {
                    let Some(p) = participants.iter().find(|p| p.id == s.participant_id) else {
                        continue;
                    };
                    let demos = state.store.demonstrations(s.id).unwrap_or_default();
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
        if let Some(request) = tlx {
            state.tlx_request = Some(request);
            return Some(ScreenId::Questionnaire);
        }
        if let Some((p, condition, target)) = open {
            let source = if p.synthetic_profile_toml.is_some() {
                SourceChoice::Synthetic
            } else {
                SourceChoice::Teleoperation
            };
            match state.open_session(&p, condition, target, &source) {
                Ok(()) => return Some(ScreenId::Bench),
                Err(e) => state.notify(true, format!("{e:#}")),
            }
        }
        None
    }
}
