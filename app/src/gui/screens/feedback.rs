//! Feedback, right after a take: the auto-rotating path coloured by feasibility with its
//! colour bar; hover or click a point for its w, the worst axis and which limit broke; the
//! summary; Accept (Enter) or Redo (R / Backspace). In the condition without feedback the
//! path is plain and no feasibility appears anywhere (it is still computed and stored). A
//! take the tracking checks rejected says why and offers only Redo.

use egui::{Key, Vec2};
use fabco_render::ColorMap;
use glam::{DVec3, Vec3};

use super::{Screen, ScreenId};
use crate::bench_session::{BenchSession, Review};
use crate::demonstrate::{StepDiagnosis, diagnose_step};
use crate::feedback_scene::{demonstration_scene, interface_points};
use crate::gui::colour_bar::colour_bar_ui;
use crate::gui::state::AppState;
use crate::gui::view_quality::ViewQuality;

/// What the 3-D view shows on this screen.
const REVIEW: &str = "review";

/// Pick radius around a path point, points.
const PICK_RADIUS: f32 = 14.0;

/// The feedback screen.
#[derive(Debug, Default)]
pub struct FeedbackScreen {
    /// The step clicked (pinned), if any.
    pinned: Option<usize>,
    /// Frames since the review appeared (0 = the frame the take stopped).
    frames_shown: usize,
    latency_reported: bool,
}

impl FeedbackScreen {
    /// With `--frame-stats`, once per review: how long after the take stopped its coloured
    /// path was drawn (call after the frame's `ui`).
    pub fn report_latency(&mut self, state: &AppState) {
        if self.latency_reported {
            return;
        }
        if let Some(r) = state.session.as_ref().and_then(BenchSession::review) {
            if let Some(t) = r.stop_began {
                println!(
                    "feedback latency: {:.1} ms from the stop of a {}-step take to the coloured path drawn ({} frame(s) later)",
                    t.elapsed().as_secs_f64() * 1e3,
                    r.scored.report.as_ref().map_or(0, |rep| rep.pose_w.len()),
                    self.frames_shown + 1
                );
            }
            self.latency_reported = true;
        }
    }
}

fn summary_ui(ui: &mut egui::Ui, session: &BenchSession, review: &Review) {
    let take = &review.scored.take;
    ui.label(format!("stopped: {}", take.stop_reason.label()));
    match &take.demonstration {
        Err(why) => {
            ui.colored_label(
                ui.visuals().error_fg_color,
                "Motion capture lost too much of this take.",
            );
            ui.label(why);
        }
        Ok(d) => {
            ui.label(format!(
                "{} steps in {:.1} s",
                d.len(),
                d.time_secs.last().copied().unwrap_or(0.0)
            ));
            ui.label(format!(
                "tracking: {} of {} frames lost, {} steps untracked",
                d.stats.lost_frames, d.stats.frames, d.stats.invalid_steps
            ));
            if session.shows_feedback()
                && let Some(r) = &review.scored.report
            {
                ui.add_space(6.0);
                ui.label(
                    egui::RichText::new(format!("Mean feasibility w = {:.2}", r.mean_w()))
                        .size(18.0)
                        .strong(),
                );
                ui.label(format!(
                    "steps below w = 0.5: {:.0} %",
                    100.0 * r.share_below_half()
                ));
            }
        }
    }
}

fn diagnosis_ui(ui: &mut egui::Ui, d: &StepDiagnosis) {
    for line in d.lines() {
        ui.label(line);
    }
}

impl Screen for FeedbackScreen {
    fn id(&self) -> ScreenId {
        ScreenId::BENCH
    }

    fn own_panels(&self) -> bool {
        true
    }

    fn title(&self) -> &'static str {
        "Feedback"
    }

    fn ui(&mut self, ui: &mut egui::Ui, frame: &eframe::Frame, state: &mut AppState) -> Option<ScreenId> {
        let Some(session) = &state.session else {
            return Some(ScreenId::SETUP);
        };
        let Some(review) = session.review() else {
            return Some(ScreenId::BENCH);
        };
        let show = session.shows_feedback();
        let rejected = review.is_rejected();
        let demo = review.scored.take.demonstration.as_ref().ok();
        let report = review.scored.report.as_ref();
        let w = report.filter(|_| show).map(|r| r.pose_w.as_slice());
        self.show_review(&mut state.scene_view, &state.bench, demo, w);
        let (enter, redo_key) = ui.input(|i| {
            (
                i.key_pressed(Key::Enter),
                i.key_pressed(Key::R) || i.key_pressed(Key::Backspace),
            )
        });
        let typing = ui.ctx().egui_wants_keyboard_input();
        let mut accept = false;
        let mut redo = false;
        let pinned = self.pinned;
        let diag_pinned = match (demo, report, pinned) {
            (Some(d), Some(r), Some(k)) if show => diagnose_step(&state.bench, d, r, k),
            _ => None,
        };
        let mut quality_choice = None;
        egui::Panel::right("feedback decision")
            .frame(state.panel_frame(egui::Frame::side_top_panel(ui.style())))
            .default_size(300.0)
            .show(ui, |ui| {
                ui.heading(format!("Participant {}", session.participant.code));
                ui.label(session.progress_line());
                ui.separator();
                summary_ui(ui, session, review);
                ui.separator();
                ui.horizontal(|ui| {
                    if !rejected && ui.button("Accept (Enter)").clicked() {
                        accept = true;
                    }
                    if ui.button("Redo (R)").clicked() {
                        redo = true;
                    }
                });
                if rejected {
                    ui.label("This take cannot be accepted: redo it.");
                }
                if let Some(d) = &diag_pinned {
                    ui.separator();
                    ui.label(egui::RichText::new("Selected point").strong());
                    diagnosis_ui(ui, d);
                }
                if show && !rejected {
                    ui.separator();
                    ui.label("Hover or click the path for the feasibility of a step. Drag to turn, scroll to zoom, right-drag to pan; double-click resumes the rotation.");
                }
                quality_choice = quality_ui(ui, state.scene_view.quality(), state.full_quality_forced);
            });
        if let Some(full) = quality_choice {
            state.scene_view.set_force_full_quality(full);
        }
        let mut hovered_step = None;
        let mut clicked_step = None;
        egui::CentralPanel::default()
            .frame(state.panel_frame(egui::Frame::central_panel(ui.style())))
            .show(ui, |ui| {
                ui.horizontal_top(|ui| {
                    let bar_w = if show && !rejected { 110.0 } else { 0.0 };
                    let size = ui.available_size() - Vec2::new(bar_w, 0.0);
                    let inner =
                        ui.allocate_ui(size, |ui| state.scene_view.ui(ui, frame, Vec2::new(200.0, 150.0)));
                    let view = inner.inner;
                    if show && !rejected {
                        colour_bar_ui(ui, &ColorMap::VIRIDIS, (size.y - 40.0).clamp(80.0, 420.0));
                    }
                    if let (Some(d), true) = (demo, show) {
                        let pts = interface_points(&d.interface);
                        let pick = |pos: egui::Pos2| nearest_step(&state.scene_view, &pts, pos);
                        if let Some(pos) = view.response.hover_pos() {
                            hovered_step = pick(pos);
                        }
                        if view.response.clicked()
                            && let Some(pos) = view.response.interact_pointer_pos()
                        {
                            clicked_step = pick(pos);
                        }
                        if let (Some(k), Some(r)) = (hovered_step, report)
                            && let Some(diag) = diagnose_step(&state.bench, d, r, k)
                        {
                            view.response
                                .clone()
                                .on_hover_ui_at_pointer(|ui| diagnosis_ui(ui, &diag));
                        }
                    }
                });
            });
        if clicked_step.is_some() {
            self.pinned = clicked_step;
        }
        let accept = accept || (enter && !typing && !rejected);
        let redo = redo || (redo_key && !typing);
        save_decision(state, accept, redo)
    }
}

impl FeedbackScreen {
    /// The take's path in the view (coloured by `w` when given), once per take: the view
    /// rotates on its own and the mouse orbits it.
    fn show_review(
        &mut self,
        view: &mut crate::gui::scene_view::SceneView,
        bench: &fabco_hw::BenchConfig,
        demo: Option<&fabco_hw::Demonstration>,
        w: Option<&[f64]>,
    ) {
        if view.content() == REVIEW {
            self.frames_shown += 1;
            return;
        }
        match demo {
            Some(d) => {
                let tip = d.pipette.last().map(|p| DVec3::new(p[0], p[1], p[2]));
                view.set_scene(demonstration_scene(bench, &d.interface, tip, w), REVIEW, true);
            }
            None => view.set_scene(crate::feedback_scene::bench_scene(bench), REVIEW, true),
        }
        view.set_auto_rotate(true, true);
        view.set_mouse_orbits(true);
        self.pinned = None;
        self.frames_shown = 0;
        self.latency_reported = false;
    }
}

/// Accept or redo the take under review as asked, and say what was saved; back to the bench
/// once it is.
fn save_decision(state: &mut AppState, accept: bool, redo: bool) -> Option<ScreenId> {
    let Some(session) = &mut state.session else {
        return None;
    };
    let result = if accept {
        Some(session.accept(&mut state.store))
    } else if redo {
        Some(session.redo(&mut state.store))
    } else {
        None
    };
    match result {
        Some(Ok(saved)) => {
            let text = match saved.accepted_index {
                Some(k) => format!("demonstration {k} of {} saved", session.progress.target),
                None => format!(
                    "attempt kept as {} (not used for learning)",
                    saved.status.as_str()
                ),
            };
            state.notify(false, text);
            Some(ScreenId::BENCH)
        }
        Some(Err(e)) => {
            state.notify(true, format!("not saved: {e:#}"));
            None
        }
        None => None,
    }
}

/// The step whose point is nearest to `pos` on screen, within [`PICK_RADIUS`].
fn nearest_step(view: &crate::gui::scene_view::SceneView, pts: &[Vec3], pos: egui::Pos2) -> Option<usize> {
    pts.iter()
        .enumerate()
        .filter_map(|(k, p)| view.project(*p).map(|s| (k, s.distance(pos))))
        .filter(|(_, d)| *d <= PICK_RADIUS)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(k, _)| k)
}

/// On a software renderer (and unless `--full-quality` was given), the choice of full quality
/// for the 3-D view drawing with `quality`; the new choice when it was changed.
fn quality_ui(ui: &mut egui::Ui, quality: Option<ViewQuality>, forced: bool) -> Option<bool> {
    let q = quality.filter(|q| q.software && !forced)?;
    ui.separator();
    let mut full = q.resolution_scale >= 1.0;
    ui.checkbox(&mut full, "Full-quality 3-D view")
        .on_hover_text(format!(
            "No GPU found: the view draws on the CPU ({}). Full quality is sharper and slower.",
            q.describe()
        ))
        .changed()
        .then_some(full)
}
