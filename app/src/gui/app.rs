//! The eframe app: the top bar with the screens, a line for messages, the current screen,
//! and the scripted session when one runs.

use std::sync::{Arc, Mutex};

use super::frame_stats::FrameStats;
use super::screens::{
    DemonstrateScreen, EvaluateScreen, FeedbackScreen, QuestionnaireScreen, ResultsScreen, Screen, ScreenId,
    SessionsScreen, SetupScreen, TrainingScreen,
};
use super::script::{ScriptOutcome, ScriptRunner};
use super::state::AppState;
use crate::bench_session::Phase;

/// Where a scripted session's result goes (read by `gui::run` after the window closed).
pub type ScriptResult = Arc<Mutex<Option<Result<(), String>>>>;

/// The app.
pub struct FabcoApp {
    /// Shared state (public for tests that inspect it).
    pub state: AppState,
    screen: ScreenId,
    setup: SetupScreen,
    demonstrate: DemonstrateScreen,
    feedback: FeedbackScreen,
    sessions: SessionsScreen,
    training: TrainingScreen,
    evaluate: EvaluateScreen,
    questionnaire: QuestionnaireScreen,
    results: ResultsScreen,
    script: Option<ScriptRunner>,
    script_result: ScriptResult,
    frame_stats: Option<FrameStats>,
    latency_reported: bool,
}

impl std::fmt::Debug for FabcoApp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FabcoApp")
            .field("screen", &self.screen)
            .field("state", &self.state)
            .finish_non_exhaustive()
    }
}

impl FabcoApp {
    /// The app on `state` (a script and frame statistics come from its options).
    pub fn new(cc: &eframe::CreationContext<'_>, state: AppState, script_result: ScriptResult) -> Self {
        cc.egui_ctx.set_theme(egui::Theme::Light);
        let script = state.script.clone().map(ScriptRunner::new);
        let frame_stats = state.frame_stats.then(|| FrameStats::start("whole session"));
        Self {
            state,
            screen: ScreenId::Setup,
            setup: SetupScreen::default(),
            demonstrate: DemonstrateScreen::default(),
            feedback: FeedbackScreen::default(),
            sessions: SessionsScreen::default(),
            training: TrainingScreen::default(),
            evaluate: EvaluateScreen::default(),
            questionnaire: QuestionnaireScreen::default(),
            results: ResultsScreen::default(),
            script,
            script_result,
            frame_stats,
            latency_reported: false,
        }
    }

    /// The screen shown.
    pub fn screen(&self) -> ScreenId {
        self.screen
    }

    /// Switch screens (what the top bar does).
    pub fn show_screen(&mut self, s: ScreenId) {
        self.screen = s;
    }

    fn top_bar_ui(&mut self, ui: &mut egui::Ui) {
        egui::Panel::top("screens").show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.strong("FABCO bench");
                ui.separator();
                for (id, title) in [
                    (ScreenId::Setup, self.setup.title()),
                    (ScreenId::Bench, "Bench"),
                    (ScreenId::Sessions, self.sessions.title()),
                    (ScreenId::Training, self.training.title()),
                    (ScreenId::Evaluate, self.evaluate.title()),
                    (ScreenId::Questionnaire, self.questionnaire.title()),
                    (ScreenId::Results, self.results.title()),
                ] {
                    let recording = self
                        .state
                        .session
                        .as_ref()
                        .is_some_and(|s| matches!(s.phase, Phase::Recording { .. }));
                    let enabled = !recording || id == ScreenId::Bench;
                    if ui
                        .add_enabled(enabled, egui::Button::selectable(self.screen == id, title))
                        .clicked()
                    {
                        self.screen = id;
                    }
                }
                ui.separator();
                ui.label(format!("store: {}", self.state.store.path().display()));
                ui.label(format!("scoring on {}", self.state.backend.description));
            });
            if let Some(n) = &self.state.notice {
                let color = if n.is_error {
                    ui.visuals().error_fg_color
                } else {
                    ui.visuals().text_color()
                };
                ui.colored_label(color, &n.text);
            }
        });
    }

    fn run_script(&mut self, ctx: &egui::Context) {
        let Some(runner) = &mut self.script else { return };
        match runner.tick(&mut self.state, ctx) {
            // A training script without frame statistics runs on the frames the screen asks for
            // (the job's events, twice a second), as the app does for a user.
            ScriptOutcome::Running if runner.is_training() && !self.state.frame_stats => {}
            ScriptOutcome::Running => ctx.request_repaint(),
            ScriptOutcome::Finished => {
                if self.state.frame_stats {
                    println!("{}", runner.hold_stats.summary());
                }
                self.finish_script(ctx, Ok(()));
            }
            ScriptOutcome::Failed(why) => {
                self.state.notify(true, format!("script failed: {why}"));
                self.finish_script(ctx, Err(why));
            }
        }
    }

    fn finish_script(&mut self, ctx: &egui::Context, result: Result<(), String>) {
        if let Ok(mut r) = self.script_result.lock() {
            *r = Some(result);
        }
        self.script = None;
        ctx.send_viewport_cmd(egui::ViewportCommand::Close);
    }

    fn report_latency(&mut self) {
        let Some(session) = &self.state.session else {
            return;
        };
        match session.review() {
            Some(r) if !self.latency_reported => {
                if let Some(t) = r.stop_began {
                    println!(
                        "feedback latency: {:.1} ms from the stop of a {}-step take to the coloured path drawn ({} frame(s) later)",
                        t.elapsed().as_secs_f64() * 1e3,
                        r.scored.report.as_ref().map_or(0, |rep| rep.pose_w.len()),
                        self.feedback.frames_shown() + 1
                    );
                }
                self.latency_reported = true;
            }
            Some(_) => {}
            None => self.latency_reported = false,
        }
    }
}

impl eframe::App for FabcoApp {
    /// The panel colour, so the form screens' central panel need not fill the whole window
    /// again (`AppState::window_clears_background`): on a software rasteriser (lavapipe) one
    /// full-window fill costs about 25 ms a frame at 1280x720, a clear almost nothing. Only the
    /// real window calls this; kittest clears to transparent.
    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        visuals.panel_fill.to_normalized_gamma_f32()
    }

    fn logic(&mut self, ctx: &egui::Context, _frame: &mut eframe::Frame) {
        // The training job's events are taken every frame, whatever the screen, so a job never
        // waits on a full channel and its models are selected when it finishes.
        self.state.poll_training();
        if let Some(r) = &mut self.state.replay {
            r.poll();
        }
        self.run_script(ctx);
        if let Some(runner) = &self.script {
            if runner.is_training() {
                self.screen = ScreenId::Training;
            } else if self.state.session.is_some() {
                self.screen = ScreenId::Bench;
            }
        }
    }

    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        if let Some(s) = &mut self.frame_stats {
            s.frame();
        }
        self.top_bar_ui(ui);
        let in_review = self
            .state
            .session
            .as_ref()
            .is_some_and(|s| matches!(s.phase, Phase::Review(_)));
        let next = match self.screen {
            // Form screens sit on a central panel (the root ui has no background); the bench
            // screens lay out their own panels.
            ScreenId::Setup => form_screen(ui, frame, &mut self.setup, &mut self.state),
            ScreenId::Sessions => form_screen(ui, frame, &mut self.sessions, &mut self.state),
            ScreenId::Training => form_screen(ui, frame, &mut self.training, &mut self.state),
            ScreenId::Questionnaire => form_screen(ui, frame, &mut self.questionnaire, &mut self.state),
            ScreenId::Results => form_screen(ui, frame, &mut self.results, &mut self.state),
            ScreenId::Evaluate => self.evaluate.ui(ui, frame, &mut self.state),
            ScreenId::Bench if in_review => self.feedback.ui(ui, frame, &mut self.state),
            ScreenId::Bench => self.demonstrate.ui(ui, frame, &mut self.state),
        };
        if self.state.frame_stats && self.screen == ScreenId::Bench && in_review {
            self.report_latency();
        }
        let now_in_review = self
            .state
            .session
            .as_ref()
            .is_some_and(|s| matches!(s.phase, Phase::Review(_)));
        if now_in_review != in_review {
            // The take stopped (or was decided) this frame: draw the next screen right away.
            ui.ctx().request_repaint();
        }
        crate::gui::operator_window::show(ui.ctx(), &self.state);
        if let Some((participant_id, condition)) = self.state.tlx_request.take() {
            self.questionnaire.open_for(participant_id, condition);
        }
        if let Some(s) = next {
            self.screen = s;
        }
    }

    fn on_exit(&mut self) {
        if let Some(s) = &self.frame_stats
            && !s.is_empty()
        {
            println!("{}", s.summary());
        }
    }
}

/// A form screen on a central panel (the root ui has no background of its own). Where the
/// window already cleared to the panel colour the panel paints no fill of its own.
fn form_screen(
    ui: &mut egui::Ui,
    frame: &eframe::Frame,
    screen: &mut dyn Screen,
    state: &mut AppState,
) -> Option<ScreenId> {
    let mut panel = egui::Frame::central_panel(ui.style());
    if state.window_clears_background {
        panel = panel.fill(egui::Color32::TRANSPARENT);
    }
    egui::CentralPanel::default()
        .frame(panel)
        .show(ui, |ui| screen.ui(ui, frame, state))
        .inner
}
