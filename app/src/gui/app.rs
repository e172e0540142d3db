//! The eframe app: the top bar with the screens, a line for messages, the current screen,
//! and the scripted session when one runs.

use std::sync::{Arc, Mutex};

use super::frame_stats::FrameStats;
use super::screens::{self, Screen, ScreenId};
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
    /// Every screen, in the top bar's order (`screens::all`).
    screens: Vec<Box<dyn Screen>>,
    script: Option<ScriptRunner>,
    script_result: ScriptResult,
    frame_stats: Option<FrameStats>,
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
            screen: ScreenId::SETUP,
            screens: screens::all(),
            script,
            script_result,
            frame_stats,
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
                let tabs: Vec<(ScreenId, &'static str)> =
                    self.screens.iter().map(|s| (s.id(), s.title())).collect();
                for (id, title) in tabs {
                    let recording = self
                        .state
                        .session
                        .as_ref()
                        .is_some_and(|s| matches!(s.phase, Phase::Recording { .. }));
                    let enabled = !recording || id == ScreenId::BENCH;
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
            if let Some(screen) = runner.screen() {
                self.screen = screen;
            } else if self.state.session.is_some() {
                self.screen = ScreenId::BENCH;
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
        let next = match self.screens.iter_mut().find(|s| s.id() == self.screen) {
            // Form screens sit on a central panel (the root ui has no background); the bench
            // screens lay out their own panels.
            Some(screen) if screen.own_panels() => screen.ui(ui, frame, &mut self.state),
            Some(screen) => form_screen(ui, frame, screen.as_mut(), &mut self.state),
            None => Some(ScreenId::SETUP),
        };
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
        for screen in &mut self.screens {
            screen.poll(&mut self.state);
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
    egui::CentralPanel::default()
        .frame(state.panel_frame(egui::Frame::central_panel(ui.style())))
        .show(ui, |ui| screen.ui(ui, frame, state))
        .inner
}
