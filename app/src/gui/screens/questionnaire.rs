//! NASA-TLX, given by the experimenter: pick a participant and a condition, the six ratings
//! (each committed to the store as it is given), then the 15 pairwise comparisons when the
//! study offers them, then Submit. An interrupted questionnaire opens at its first unanswered
//! item; a finished one is shown with its scores and can only be revised as a new version.
//! Everything works from the keyboard: Tab moves between items, the arrows set a rating, Enter
//! or Space chooses a side of a pair and presses Submit.

use super::{Screen, ScreenId};
use crate::domain::Condition;
use crate::gui::rating_scale::rating_scale;
use crate::gui::state::AppState;
use crate::store::{NextItem, QuestionnaireRow, QuestionnaireSettings};
use crate::tlx::{Subscale, TlxScale};

/// The questionnaire screen. Messages go to the app's notice line ([`AppState::notify`]).
#[derive(Debug, Default)]
pub struct QuestionnaireScreen {
    participant_id: Option<i64>,
    condition: Option<Condition>,
    /// The study's setting for new questionnaires, read from the store once and written
    /// through when changed.
    settings: Option<QuestionnaireSettings>,
    /// The open questionnaire as the store last returned it (every store operation returns the
    /// updated row, so nothing is read back per frame).
    open: Option<QuestionnaireRow>,
}

impl QuestionnaireScreen {
    /// Open the questionnaire of `participant_id` about `condition` (the prompt after a
    /// condition's demonstrations, and the Sessions screen, call this).
    pub fn open_for(&mut self, participant_id: i64, condition: Condition) {
        self.participant_id = Some(participant_id);
        self.condition = Some(condition);
        self.open = None;
    }

    fn chooser_ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let participants = state.store.participants().unwrap_or_default();
        ui.horizontal(|ui| {
            ui.label("Participant");
            let current = participants
                .iter()
                .find(|p| Some(p.id) == self.participant_id)
                .map_or("choose", |p| p.code.as_str());
            egui::ComboBox::from_id_salt("tlx participant")
                .selected_text(current)
                .show_ui(ui, |ui| {
                    for p in &participants {
                        if ui
                            .selectable_label(Some(p.id) == self.participant_id, &p.code)
                            .clicked()
                        {
                            self.participant_id = Some(p.id);
                            self.open = None;
                        }
                    }
                });
            ui.label("Condition");
            for c in Condition::BOTH {
                if ui
                    .selectable_label(self.condition == Some(c), c.label())
                    .clicked()
                {
                    self.condition = Some(c);
                    self.open = None;
                }
            }
        });
        // The study's setting for new questionnaires lives in the store.
        let saved = *self
            .settings
            .get_or_insert_with(|| state.store.questionnaire_settings().unwrap_or_default());
        let mut settings = saved;
        ui.horizontal(|ui| {
            ui.label("Study setting for new questionnaires:");
            ui.radio_value(&mut settings.scale, TlxScale::Standard, "0-100 (steps of 5)");
            ui.radio_value(
                &mut settings.scale,
                TlxScale::Paper,
                "0-9.5 (the paper, steps of 0.5)",
            );
            ui.checkbox(
                &mut settings.pairs_offered,
                "15 pairwise comparisons (weighted TLX)",
            );
        });
        if settings != saved {
            match state.store.set_questionnaire_settings(settings) {
                Ok(()) => self.settings = Some(settings),
                Err(e) => state.notify(true, e.to_string()),
            }
        }
    }

    /// Keep the row a store operation returned, or show its error.
    fn apply(
        &mut self,
        state: &mut AppState,
        result: crate::store::StoreResult<QuestionnaireRow>,
        done: Option<String>,
    ) {
        match result {
            Ok(q) => {
                self.open = Some(q);
                match done {
                    Some(text) => state.notify(false, text),
                    None => state.notice = None,
                }
            }
            Err(e) => state.notify(true, e.to_string()),
        }
    }

    fn form_ui(&mut self, ui: &mut egui::Ui, state: &mut AppState, q: &QuestionnaireRow) {
        let finished = q.finished_at_unix_s.is_some();
        ui.label(format!(
            "Version {} · scale {} · pairs {} · {}",
            q.version,
            q.settings.scale.label(),
            if q.settings.pairs_offered {
                "given"
            } else {
                "not given"
            },
            if finished {
                "finished"
            } else {
                "answers are saved as they are given"
            }
        ));
        let mut changed = None;
        for s in Subscale::ALL {
            ui.add_space(6.0);
            ui.strong(s.label());
            ui.label(s.question());
            let row = egui::Vec2::new(ui.available_width(), 36.0);
            ui.allocate_ui_with_layout(row, egui::Layout::left_to_right(egui::Align::Center), |ui| {
                let (lo, hi) = s.anchors();
                ui.add_sized([64.0, 20.0], egui::Label::new(lo));
                let current = q.ratings.0[s.index()].map(|r| r.position);
                let (_, new) = ui
                    .add_enabled_ui(!finished, |ui| {
                        rating_scale(ui, &format!("{} rating", s.label()), q.settings.scale, current)
                    })
                    .inner;
                ui.add_sized([64.0, 20.0], egui::Label::new(hi));
                // The published form has unnumbered tick marks: the value is shown to the
                // experimenter once the questionnaire is finished, never while rating.
                if finished && let Some(r) = q.ratings.0[s.index()] {
                    ui.monospace(format!("{}", r.value()));
                }
                if let Some(p) = new {
                    changed = Some((s, p));
                }
            });
        }
        let mut chosen = None;
        if q.settings.pairs_offered {
            ui.add_space(8.0);
            ui.strong("Which of the two counted more for your workload?");
            egui::Grid::new("tlx pairs").num_columns(3).show(ui, |ui| {
                for (k, (pair, choice)) in q.pairs.iter().zip(&q.choices).enumerate() {
                    ui.label(format!("{}.", k + 1));
                    for side in [pair.left, pair.right] {
                        let button = egui::Button::selectable(*choice == Some(side), side.label());
                        if ui.add_enabled(!finished, button).clicked() {
                            chosen = Some((k, side));
                        }
                    }
                    ui.end_row();
                }
            });
        }
        if let Some((s, p)) = changed {
            let r = state.store.answer_rating(q.id, s, p);
            self.apply(state, r, None);
        }
        if let Some((k, side)) = chosen {
            let r = state.store.answer_pair(q.id, k, side);
            self.apply(state, r, None);
        }
        ui.add_space(8.0);
        if finished {
            match q.score() {
                Ok(s) => {
                    ui.label(format!(
                        "Raw TLX {:.2}{} ({})",
                        s.raw,
                        s.weighted
                            .map_or(String::new(), |w| format!(", weighted TLX {w:.2}")),
                        s.scale.label()
                    ));
                }
                Err(e) => {
                    ui.colored_label(ui.visuals().error_fg_color, e.to_string());
                }
            }
            if ui.button("Revise (keeps this version)").clicked() {
                let r = state.store.revise_questionnaire(q.id);
                let text = r
                    .as_ref()
                    .ok()
                    .map(|v| format!("version {} opened for editing", v.version));
                self.apply(state, r, text);
            }
        } else {
            ui.horizontal(|ui| {
                if ui.button("Submit").clicked() {
                    let r = state.store.finish_questionnaire(q.id);
                    self.apply(state, r, Some("questionnaire saved".into()));
                }
                match q.next_item() {
                    NextItem::Rating(s) => ui.label(format!("next: {}", s.label())),
                    NextItem::Pair(k) => ui.label(format!("next: pair {} of 15", k + 1)),
                    NextItem::Done => ui.label("all answered"),
                };
            });
        }
    }
}

impl ScreenId {
    /// NASA-TLX questionnaires.
    pub const QUESTIONNAIRE: Self = Self("questionnaire");
}

impl Screen for QuestionnaireScreen {
    fn id(&self) -> ScreenId {
        ScreenId::QUESTIONNAIRE
    }

    fn poll(&mut self, state: &mut AppState) {
        if let Some((participant_id, condition)) = state.tlx_request.take() {
            self.open_for(participant_id, condition);
        }
    }

    fn title(&self) -> &'static str {
        "NASA-TLX"
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &eframe::Frame, state: &mut AppState) -> Option<ScreenId> {
        ui.heading("NASA-TLX");
        self.chooser_ui(ui, state);
        ui.separator();
        let (Some(pid), Some(condition)) = (self.participant_id, self.condition) else {
            ui.label("Choose a participant and a condition.");
            return None;
        };
        match self.open.clone() {
            None => {
                if ui.button("Open questionnaire").clicked() {
                    let settings = self.settings.unwrap_or_default();
                    let r = state
                        .store
                        .open_questionnaire(pid, condition, settings, rand::random::<u64>());
                    self.apply(state, r, None);
                }
            }
            Some(q) => {
                egui::ScrollArea::vertical()
                    .auto_shrink([false, false])
                    .show(ui, |ui| self.form_ui(ui, state, &q));
            }
        }
        None
    }
}
