//! Evaluate: roll a finished policies job's policies out on the simulated bench (the same
//! seeded starts for every method), with progress; the rollouts of a policy drawn in the 3-D
//! view as paths of the pipette tip coloured by outcome, the failure of each on hover, and a
//! failed trial replayed step by step.

use egui::Vec2;
use fabco_hw::Outcome;
use fabco_learning::{Method, Rollout};
use fabco_render::scene::{Marker, MarkerShape, Path as ScenePath};
use glam::Vec3;

use super::{Screen, ScreenId};
use crate::feedback_scene::{bench_scene, interface_points};
use crate::gui::state::AppState;
use crate::jobs::evaluation::EvaluationSettings;
use crate::jobs::policies::participants_in;
use crate::store::{JobKind, JobState};

/// What the 3-D view shows on this screen.
const ROLLOUTS: &str = "rollouts";

/// Pick radius around a path point, points.
const PICK_RADIUS: f32 = 12.0;

/// Colour of an outcome in the view (sRGB).
pub fn outcome_srgb(o: &Outcome) -> [u8; 3] {
    match o {
        Outcome::Success { .. } => [40, 160, 70],
        Outcome::MissedOpening { .. } => [235, 125, 20],
        Outcome::TouchedWall { .. } => [205, 40, 40],
        Outcome::TooTilted { .. } => [150, 70, 175],
        Outcome::Timeout { .. } => [125, 125, 125],
        Outcome::SafetyStop { .. } => [25, 25, 25],
    }
}

/// The outcome in words, with its numbers.
pub fn outcome_text(o: &Outcome) -> String {
    match o {
        Outcome::Success { steps } => format!("success in {steps} steps"),
        other => format!("{}: {other:?}", other.label()),
    }
}

/// Every rollout of an evaluation job: (participant, method, rollout).
type Rollouts = Vec<(String, Method, Rollout)>;

/// What the 3-D view was built from: (evaluation job, participant, method, hovered trial,
/// replayed trial and step).
type SceneKey = (i64, String, Method, Option<usize>, Option<(usize, usize)>);

/// The store's evaluation jobs and policies jobs, read when the store changed.
#[derive(Debug, Clone, Default)]
struct Cache {
    revision: (u64, i64),
    /// Finished policies jobs: (id, folder).
    policies_jobs: Vec<(i64, std::path::PathBuf)>,
    /// The newest finished evaluation and its rollouts.
    evaluation: Option<(i64, Rollouts)>,
}

/// The evaluate screen.
#[derive(Debug)]
pub struct EvaluateScreen {
    trials: String,
    seed: String,
    policies_job: Option<i64>,
    cache: Option<Cache>,
    /// The policy whose rollouts are drawn.
    shown: Option<(String, Method)>,
    /// A trial replayed, and the step shown.
    replay: Option<(usize, usize)>,
    hovered: Option<usize>,
    scene_key: Option<SceneKey>,
}

impl Default for EvaluateScreen {
    fn default() -> Self {
        Self {
            trials: "30".into(),
            seed: "0".into(),
            policies_job: None,
            cache: None,
            shown: None,
            replay: None,
            hovered: None,
            scene_key: None,
        }
    }
}

/// The jobs of the store; the rollouts of the newest evaluation are read only when that job is
/// new (the store changes with every epoch of a training, the rollouts do not).
fn read_cache(state: &AppState, previous: Option<&Cache>) -> anyhow::Result<Cache> {
    let store = &state.store;
    let revision = store.revision()?;
    let jobs = store.training_jobs()?;
    let policies_jobs = jobs
        .iter()
        .filter(|j| j.kind == JobKind::Policies && j.state == JobState::Finished)
        .filter_map(|j| j.model_dir.clone().map(|d| (j.id, d.into())))
        .collect();
    let newest = jobs
        .iter()
        .find(|j| j.kind == JobKind::Evaluation && j.state == JobState::Finished)
        .map(|j| j.id);
    let evaluation = match (newest, previous.and_then(|c| c.evaluation.as_ref())) {
        (Some(id), Some((known, rollouts))) if *known == id => Some((id, rollouts.clone())),
        (Some(id), _) => Some((id, store.rollouts(id)?)),
        (None, _) => None,
    };
    Ok(Cache {
        revision,
        policies_jobs,
        evaluation,
    })
}

fn tip_points(r: &Rollout) -> Vec<Vec3> {
    interface_points(&r.pipette)
}

impl EvaluateScreen {
    fn refresh(&mut self, state: &mut AppState) {
        let stale = match (&self.cache, state.store.revision()) {
            (Some(c), Ok(r)) => c.revision != r,
            _ => true,
        };
        if stale {
            match read_cache(state, self.cache.as_ref()) {
                Ok(c) => self.cache = Some(c),
                Err(e) => state.notify(true, format!("{e:#}")),
            }
        }
    }

    fn controls_ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let Some(cache) = &self.cache else { return };
        let running = state.training.as_ref().is_some_and(|j| j.is_running());
        if cache.policies_jobs.is_empty() {
            ui.label(
                "No policies trained in this store to evaluate yet: train the four on the Training screen.",
            );
            return;
        }
        let chosen = self
            .policies_job
            .filter(|id| cache.policies_jobs.iter().any(|(j, _)| j == id))
            .unwrap_or(cache.policies_jobs[0].0);
        let mut pick = chosen;
        ui.add_enabled_ui(!running, |ui| {
            egui::Grid::new("evaluate-form").num_columns(2).show(ui, |ui| {
                let l = ui.label("Policies");
                egui::ComboBox::from_id_salt("evaluate-policies")
                    .selected_text(format!("policies job {chosen}"))
                    .show_ui(ui, |ui| {
                        for (id, _) in &cache.policies_jobs {
                            ui.selectable_value(&mut pick, *id, format!("policies job {id}"));
                        }
                    })
                    .response
                    .labelled_by(l.id);
                ui.end_row();
                for (label, text) in [("Trials per policy", &mut self.trials), ("Seed", &mut self.seed)] {
                    let l = ui.label(label);
                    ui.add(egui::TextEdit::singleline(text).desired_width(80.0))
                        .labelled_by(l.id);
                    ui.end_row();
                }
            });
        });
        self.policies_job = Some(pick);
        let parsed = (
            self.trials.trim().parse::<usize>(),
            self.seed.trim().parse::<u64>(),
        );
        let (Ok(trials), Ok(seed)) = parsed else {
            ui.colored_label(ui.visuals().error_fg_color, "trials and seed are whole numbers");
            return;
        };
        if ui
            .add_enabled(!running && trials > 0, egui::Button::new("Run the evaluation"))
            .clicked()
            && let Some((_, dir)) = cache.policies_jobs.iter().find(|(j, _)| *j == pick)
        {
            let settings = EvaluationSettings {
                policies_job: pick,
                policies_dir: dir.clone(),
                participants: participants_in(dir),
                trials,
                seed,
            };
            let ctx = ui.ctx().clone();
            if let Err(e) = state.start_evaluation(settings, move || ctx.request_repaint()) {
                state.notify(true, format!("{e:#}"));
            }
        }
        if let Some(job) = state.training.as_ref().filter(|j| j.kind == JobKind::Evaluation) {
            ui.add(egui::ProgressBar::new(job.progress).show_percentage());
            ui.label(&job.stage);
            if job.is_running() {
                if ui.button("Cancel").clicked() {
                    job.cancel();
                }
                ui.ctx().request_repaint();
            }
        }
    }

    fn rollouts_ui(&mut self, ui: &mut egui::Ui) {
        let Some((job, rollouts)) = self.cache.as_ref().and_then(|c| c.evaluation.as_ref()) else {
            return;
        };
        ui.separator();
        ui.strong(format!("Evaluation job {job}"));
        let mut policies: Vec<(String, Method)> = Vec::new();
        for (p, m, _) in rollouts {
            if !policies.iter().any(|(q, n)| q == p && n == m) {
                policies.push((p.clone(), *m));
            }
        }
        if self.shown.as_ref().is_none_or(|s| !policies.contains(s)) {
            self.shown = policies.first().cloned();
            self.replay = None;
        }
        for (p, m) in &policies {
            let of: Vec<&Rollout> = rollouts
                .iter()
                .filter(|(q, n, _)| q == p && n == m)
                .map(|(_, _, r)| r)
                .collect();
            let ok = of.iter().filter(|r| r.outcome.is_success()).count();
            let selected = self.shown.as_ref() == Some(&(p.clone(), *m));
            if ui
                .selectable_label(
                    selected,
                    format!("{p} {}: {ok}/{} succeeded", m.label(), of.len()),
                )
                .clicked()
            {
                self.shown = Some((p.clone(), *m));
                self.replay = None;
            }
        }
        let Some((p, m)) = self.shown.clone() else { return };
        ui.separator();
        ui.label(format!("{p} {}: trials (hover a path or a row)", m.label()));
        let trials: Vec<&Rollout> = rollouts
            .iter()
            .filter(|(q, n, _)| *q == p && *n == m)
            .map(|(_, _, r)| r)
            .collect();
        egui::ScrollArea::vertical().max_height(220.0).show(ui, |ui| {
            for (i, r) in trials.iter().enumerate() {
                ui.horizontal(|ui| {
                    let [red, green, blue] = outcome_srgb(&r.outcome);
                    let row = ui.colored_label(
                        egui::Color32::from_rgb(red, green, blue),
                        format!("trial {}: {}", r.trial + 1, r.outcome.label()),
                    );
                    if row.hovered() {
                        self.hovered = Some(i);
                    }
                    row.on_hover_text(outcome_text(&r.outcome));
                    if !r.outcome.is_success()
                        && ui.small_button(format!("Replay trial {}", r.trial + 1)).clicked()
                    {
                        self.replay = Some((i, 0));
                    }
                });
            }
        });
        if let Some((i, step)) = self.replay
            && let Some(r) = trials.get(i)
        {
            ui.separator();
            let last = r.tcp.len().saturating_sub(1);
            let mut k = step.min(last);
            ui.label(format!(
                "Replay of trial {}: {}",
                r.trial + 1,
                outcome_text(&r.outcome)
            ));
            ui.horizontal(|ui| {
                if ui.button("◀ step").clicked() {
                    k = k.saturating_sub(1);
                }
                ui.add(egui::Slider::new(&mut k, 0..=last).text("step"));
                if ui.button("step ▶").clicked() {
                    k = (k + 1).min(last);
                }
            });
            let twist = |v: Option<&[f64; 6]>| {
                v.map_or_else(
                    || "–".to_owned(),
                    |v| format!("v ({:.1}, {:.1}, {:.1}) mm/s", v[0] * 1e3, v[1] * 1e3, v[2] * 1e3),
                )
            };
            ui.label(format!("policy asked: {}", twist(r.requested.get(k))));
            ui.label(format!("safety layer sent: {}", twist(r.sent.get(k))));
            if let Some(tip) = r.pipette.get(k) {
                ui.label(format!(
                    "pipette tip at ({:.1}, {:.1}, {:.1}) mm",
                    tip[0] * 1e3,
                    tip[1] * 1e3,
                    tip[2] * 1e3
                ));
            }
            self.replay = Some((i, k));
        }
    }

    fn update_scene(&mut self, state: &mut AppState) {
        let Some((job, rollouts)) = self.cache.as_ref().and_then(|c| c.evaluation.as_ref()) else {
            return;
        };
        let Some((p, m)) = self.shown.clone() else { return };
        let key = (*job, p.clone(), m, self.hovered, self.replay);
        if self.scene_key.as_ref() == Some(&key) && state.scene_view.content() == ROLLOUTS {
            return;
        }
        let reframe = self
            .scene_key
            .as_ref()
            .is_none_or(|k| (k.0, &k.1, k.2) != (*job, &p, m))
            || state.scene_view.content() != ROLLOUTS;
        let mut scene = bench_scene(&state.bench);
        let trials = rollouts
            .iter()
            .filter(|(q, n, _)| *q == p && *n == m)
            .map(|(_, _, r)| r);
        for (i, r) in trials.enumerate() {
            let mut pts = tip_points(r);
            match self.replay {
                Some((j, _)) if j != i => continue,
                Some((_, k)) => {
                    pts.truncate(k + 1);
                    if let Some(at) = pts.last() {
                        scene.markers.push(Marker {
                            at: *at,
                            shape: MarkerShape::End,
                            size_m: 0.012,
                        });
                    }
                }
                None => {}
            }
            let mut path = ScenePath::muted(pts, outcome_srgb(&r.outcome));
            if self.hovered == Some(i) || self.replay.is_some() {
                path.width_px = 6.0;
            }
            scene.paths.push(path);
        }
        state.scene_view.set_auto_rotate(false, false);
        state.scene_view.set_scene(scene, ROLLOUTS, reframe);
        self.scene_key = Some(key);
    }
}

impl ScreenId {
    /// Roll the policies out; rollouts in 3-D.
    pub const EVALUATE: Self = Self("evaluate");
}

impl Screen for EvaluateScreen {
    fn id(&self) -> ScreenId {
        ScreenId::EVALUATE
    }

    fn own_panels(&self) -> bool {
        true
    }

    fn title(&self) -> &'static str {
        "Evaluate"
    }

    fn ui(&mut self, ui: &mut egui::Ui, frame: &eframe::Frame, state: &mut AppState) -> Option<ScreenId> {
        self.refresh(state);
        let previous_hover = self.hovered.take();
        egui::Panel::left("evaluate-controls")
            .frame(state.panel_frame(egui::Frame::side_top_panel(ui.style())))
            .resizable(true)
            .default_size(420.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    ui.heading("Evaluate the policies");
                    self.controls_ui(ui, state);
                    self.rollouts_ui(ui);
                });
            });
        let trials: Vec<(Vec<Vec3>, String)> = match (&self.cache, &self.shown) {
            (
                Some(Cache {
                    evaluation: Some((_, r)),
                    ..
                }),
                Some((p, m)),
            ) if self.replay.is_none() => r
                .iter()
                .filter(|(q, n, _)| q == p && n == m)
                .map(|(_, _, r)| {
                    (
                        tip_points(r),
                        format!("trial {}: {}", r.trial + 1, outcome_text(&r.outcome)),
                    )
                })
                .collect(),
            _ => Vec::new(),
        };
        egui::CentralPanel::default()
            .frame(state.panel_frame(egui::Frame::central_panel(ui.style())))
            .show(ui, |ui| {
                let view = state.scene_view.ui(ui, frame, Vec2::new(200.0, 150.0));
                if let Some(pos) = view.response.hover_pos() {
                    let nearest = trials
                        .iter()
                        .enumerate()
                        .flat_map(|(i, (pts, _))| pts.iter().map(move |p| (i, *p)))
                        .filter_map(|(i, p)| state.scene_view.project(p).map(|s| (i, s.distance(pos))))
                        .filter(|(_, d)| *d <= PICK_RADIUS)
                        .min_by(|a, b| a.1.total_cmp(&b.1))
                        .map(|(i, _)| i);
                    if let Some(i) = nearest {
                        self.hovered = Some(i);
                        let text = trials[i].1.clone();
                        view.response.clone().on_hover_text_at_pointer(text);
                    }
                }
            });
        if self.hovered.is_none() && previous_hover.is_some() {
            ui.ctx().request_repaint();
        }
        self.update_scene(state);
        None
    }
}
