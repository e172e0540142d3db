//! Demonstrate: the bench live in 3-D (workspace, grid, vial, the pipette on the interface)
//! with the trail of the take so far, coloured by streaming feasibility in the feedback
//! condition; Start / Stop with the button or the space bar; it stops by itself when the
//! pipette is inserted or at the time limit.

use egui::{Key, Vec2};
use glam::DVec3;

use super::{Screen, ScreenId};
use crate::bench_session::{BenchSession, Phase};
use crate::domain::StopReason;
use crate::feedback_scene::{bench_scene, live_scene};
use crate::gui::state::AppState;
use crate::gui::teleop_keys::teleop_input;

/// Names of what the 3-D view shows on this screen.
const BENCH: &str = "bench";
const LIVE: &str = "live trail";

/// The demonstrate screen.
#[derive(Debug, Default)]
pub struct DemonstrateScreen {
    shown_steps: usize,
}

impl DemonstrateScreen {
    /// Show the bench, or the take so far (redrawn only when a step arrived).
    fn update_scene(&mut self, state: &mut AppState) {
        let Some(session) = &state.session else { return };
        if let Phase::Recording { recording, .. } = &session.phase {
            let steps = recording.steps();
            let fresh = state.scene_view.content() != LIVE;
            if fresh || steps.len() != self.shown_steps {
                let trail: Vec<_> = steps
                    .iter()
                    .filter_map(|s| Some((s.interface?, s.w_in)))
                    .collect();
                let now = recording
                    .latest_poses()
                    .map(|(i, p)| (DVec3::new(i[0], i[1], i[2]), p.position_m));
                let scene = live_scene(&state.bench, &trail, now, session.shows_feedback());
                state.scene_view.set_scene(scene, LIVE, fresh);
                self.shown_steps = steps.len();
            }
        } else if state.scene_view.content() != BENCH {
            state.scene_view.set_scene(bench_scene(&state.bench), BENCH, true);
            state.scene_view.set_auto_rotate(false, true);
        }
    }
}

/// The controls; `Ok(true)` when the experimenter asked for the condition's NASA-TLX.
fn controls_ui(ui: &mut egui::Ui, session: &mut BenchSession, now_secs: f64) -> Result<bool, String> {
    ui.heading(format!("Participant {}", session.participant.code));
    ui.label(
        egui::RichText::new(capitalise(&session.progress_line()))
            .size(18.0)
            .strong(),
    );
    ui.label(format!("source: {}", session.source.label()));
    ui.add_space(8.0);
    let space = ui.input(|i| i.key_pressed(Key::Space)) && !ui.ctx().egui_wants_keyboard_input();
    match &session.phase {
        Phase::Ready => {
            // A live tracker must see both bodies before a take may start.
            let tracking = session.source.tracking();
            let ready = tracking
                .as_ref()
                .is_none_or(crate::demonstrate::LiveTracking::ready);
            if let Some(t) = &tracking {
                tracking_ui(ui, t);
                ui.ctx()
                    .request_repaint_after(std::time::Duration::from_millis(100));
            }
            if ui
                .add_enabled(ready, egui::Button::new("Start demonstration (Space)"))
                .clicked()
                || (space && ready)
            {
                session.start(now_secs).map_err(|e| format!("{e:#}"))?;
            }
            if let Some(saved) = &session.last_saved {
                ui.label(match saved.accepted_index {
                    Some(k) => format!("demonstration {k} saved"),
                    None => format!("attempt saved as {}", saved.status.as_str()),
                });
            }
        }
        Phase::Recording {
            recording,
            started_at_secs,
        } => {
            let t = now_secs - started_at_secs;
            ui.label(format!(
                "recording: {t:.1} s, {} frames, {} steps",
                recording.frame_count(),
                recording.steps().len()
            ));
            ui.label(format!(
                "stops by itself when the pipette is inserted, or after {:.0} s",
                session.time_limit_secs
            ));
            if ui.button("Stop (Space)").clicked() || space {
                session.stop(StopReason::Manual).map_err(|e| format!("{e:#}"))?;
            }
        }
        Phase::Complete => {
            ui.label(format!(
                "All {} demonstrations {} are done.",
                session.progress.target,
                session.condition().label()
            ));
            ui.label(
                "Give the NASA-TLX questionnaire for this condition, then open the other condition in Setup.",
            );
            if ui.button("Open the NASA-TLX questionnaire").clicked() {
                return Ok(true);
            }
        }
        Phase::Review(_) => {}
    }
    if session.source.is_teleoperated() {
        ui.add_space(12.0);
        ui.label("Teleoperation: W/S A/D move, Q/E down/up, I/K J/L tilt, U/O yaw, Shift slow; drag the view to move, scroll for height.");
    }
    Ok(false)
}

/// Which bodies the motion capture sees, and its dropouts so far.
fn tracking_ui(ui: &mut egui::Ui, t: &crate::demonstrate::LiveTracking) {
    let mark = |seen: bool| if seen { "tracked" } else { "NOT TRACKED" };
    let text = format!(
        "motion capture: interface {}, pipette {}; {} frames, dropouts {} / {}",
        mark(t.seen[0]),
        mark(t.seen[1]),
        t.frames,
        t.dropouts[0],
        t.dropouts[1]
    );
    if t.ready() {
        ui.label(text);
    } else {
        ui.colored_label(ui.visuals().warn_fg_color, text);
        ui.label(
            t.error
                .as_deref()
                .unwrap_or("Bring both bodies into the cameras' view to start."),
        );
    }
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().collect::<String>() + c.as_str())
        .unwrap_or_default()
}

impl Screen for DemonstrateScreen {
    fn id(&self) -> ScreenId {
        ScreenId::BENCH
    }

    fn own_panels(&self) -> bool {
        true
    }

    fn title(&self) -> &'static str {
        "Demonstrate"
    }

    fn ui(&mut self, ui: &mut egui::Ui, frame: &eframe::Frame, state: &mut AppState) -> Option<ScreenId> {
        let now = ui.input(|i| i.time);
        let side_frame = state.panel_frame(egui::Frame::side_top_panel(ui.style()));
        let central_frame = state.panel_frame(egui::Frame::central_panel(ui.style()));
        let Some(session) = &mut state.session else {
            // The form screens' margin (this screen draws its own panels once a session is open).
            return egui::Frame::central_panel(ui.style())
                .fill(egui::Color32::TRANSPARENT)
                .show(ui, |ui| {
                    ui.label("No session is open: choose a participant and a condition in Setup.");
                    (ui.button("Go to setup").clicked()).then_some(ScreenId::SETUP)
                })
                .inner;
        };
        let mut error = None;
        let mut open_tlx = false;
        egui::Panel::left("demonstrate controls")
            .frame(side_frame)
            .default_size(300.0)
            .show(ui, |ui| match controls_ui(ui, session, now) {
                Ok(tlx) => open_tlx = tlx,
                Err(e) => error = Some(e),
            });
        if open_tlx {
            state.tlx_request = Some((session.participant.id, session.condition()));
            return Some(ScreenId::QUESTIONNAIRE);
        }
        let recording = matches!(session.phase, Phase::Recording { .. });
        let teleop = session.source.is_teleoperated() && recording;
        self.update_scene(state);
        state.scene_view.set_mouse_orbits(!teleop);
        let mut drag = Vec2::ZERO;
        egui::CentralPanel::default().frame(central_frame).show(ui, |ui| {
            let view = state.scene_view.ui(ui, frame, Vec2::new(200.0, 150.0));
            if teleop {
                drag = view.response.drag_delta();
            }
        });
        if let Some(session) = &mut state.session
            && recording
        {
            let input = if teleop {
                ui.input(|i| teleop_input(i, drag, i.stable_dt))
            } else {
                state.teleop
            };
            if let Err(e) = session.tick(now, &input) {
                error = Some(format!("{e:#}"));
            }
            ui.ctx().request_repaint();
        }
        if let Some(e) = error {
            state.notify(true, e);
        }
        None
    }
}
