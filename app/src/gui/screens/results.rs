//! Results of the whole store: Table I of the newest evaluation (success with 95 % intervals
//! and failure reasons per participant and method), feasibility with vs without feedback per
//! participant (mean ± SD, Welch's t-test), the NASA-TLX workload (the table: mean ± SD per
//! subscale and condition, raw and weighted TLX, paired t and Wilcoxon; its figure), and
//! Export, which writes every table, figure and answer into a folder (what `fabco report`
//! writes). Everything is recomputed only when the store or the scale changes.

use super::{Screen, ScreenId};
use crate::domain::Condition;
use crate::gui::state::AppState;
use crate::lerobot::export::{ExportFilter, export_dataset};
use crate::results::{
    FeasibilityRow, ScoringProvenance, TableOne, TransitionPoint, failures_text, feasibility_rows,
    scoring_provenance, success_text, table_one, transition, write_study_tables,
};
use crate::store::QuestionnaireRow;
use crate::tlx::TlxScale;
use crate::tlx::analysis::{WorkloadRow, workload_table};
use crate::tlx::export::write_workload_files;

/// What the screen shows, for one store revision and scale.
struct Computed {
    key: ((u64, i64), TlxScale),
    questionnaires: Vec<QuestionnaireRow>,
    rows: Vec<WorkloadRow>,
    table_one: Option<TableOne>,
    feasibility: Vec<FeasibilityRow>,
    provenance: ScoringProvenance,
    transition: Vec<TransitionPoint>,
}

/// The results screen.
#[derive(Default)]
pub struct ResultsScreen {
    scale: TlxScale,
    export_dir: String,
    computed: Option<Computed>,
}

impl std::fmt::Debug for ResultsScreen {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ResultsScreen")
            .field("scale", &self.scale)
            .finish_non_exhaustive()
    }
}

fn p_text(p: Option<f64>) -> String {
    p.map_or("–".into(), |p| format!("{p:.4}"))
}

impl ResultsScreen {
    /// Recompute the table and the figure when the store or the scale changed.
    fn refresh(&mut self, state: &AppState) -> Result<(), String> {
        let key = (state.store.revision().map_err(|e| e.to_string())?, self.scale);
        if self.computed.as_ref().is_some_and(|c| c.key == key) {
            return Ok(());
        }
        let questionnaires = state.store.questionnaires().map_err(|e| e.to_string())?;
        let table_one = table_one(&state.store).map_err(|e| format!("{e:#}"))?;
        let feasibility = feasibility_rows(&state.store).map_err(|e| format!("{e:#}"))?;
        let provenance =
            scoring_provenance(&state.store, table_one.as_ref()).map_err(|e| format!("{e:#}"))?;
        let transition = transition(&feasibility);
        let rows = workload_table(&questionnaires, self.scale);
        self.computed = Some(Computed {
            key,
            questionnaires,
            rows,
            table_one,
            feasibility,
            provenance,
            transition,
        });
        Ok(())
    }
}

impl ScreenId {
    /// Results of the whole store.
    pub const RESULTS: Self = Self("results");
}

impl Screen for ResultsScreen {
    fn id(&self) -> ScreenId {
        ScreenId::RESULTS
    }

    fn title(&self) -> &'static str {
        "Results"
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &eframe::Frame, state: &mut AppState) -> Option<ScreenId> {
        egui::ScrollArea::vertical().show(ui, |ui| self.contents_ui(ui, state));
        None
    }
}

impl ResultsScreen {
    fn contents_ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        ui.heading("Results");
        if let Err(e) = self.refresh(state) {
            ui.colored_label(ui.visuals().error_fg_color, e);
            return;
        }
        self.export_ui(ui, state);
        let Some(c) = &self.computed else { return };
        table_one_ui(ui, c.table_one.as_ref());
        ui.add_space(8.0);
        feasibility_ui(ui, &c.feasibility);
        provenance_ui(ui, &c.provenance);
        transition_ui(ui, &c.transition);
        ui.add_space(8.0);
        ui.strong("NASA-TLX workload (newest finished questionnaire per participant and condition)");
        ui.horizontal(|ui| {
            ui.label("Scale");
            ui.radio_value(&mut self.scale, TlxScale::Standard, "0-100");
            ui.radio_value(&mut self.scale, TlxScale::Paper, "0-9.5 (the paper)");
        });
        egui::Grid::new("workload")
            .striped(true)
            .num_columns(7)
            .show(ui, |ui| {
                for h in [
                    "",
                    "with feedback",
                    "without feedback",
                    "paired t",
                    "p",
                    "Wilcoxon W+",
                    "p",
                ] {
                    ui.strong(h);
                }
                ui.end_row();
                for r in &c.rows {
                    ui.label(&r.measure);
                    for (mean_sd, n) in [r.side(true), r.side(false)] {
                        ui.label(crate::results::mean_sd_text(mean_sd, n, 2));
                    }
                    ui.label(r.paired_t.map_or("–".into(), |t| format!("{:.2}", t.t)));
                    ui.label(p_text(r.paired_t.map(|t| t.p_two_sided)));
                    ui.label(r.wilcoxon.map_or("–".into(), |w| format!("{:.1}", w.w_plus)));
                    ui.label(p_text(r.wilcoxon.map(|w| w.p_two_sided)));
                    ui.end_row();
                }
            });
        workload_plot_ui(ui, &c.rows, self.scale);
    }
}

impl ResultsScreen {
    /// The export row: every table, figure and answer into a folder (what `fabco report` writes).
    fn export_ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        let questionnaires = self
            .computed
            .as_ref()
            .map(|c| c.questionnaires.clone())
            .unwrap_or_default();
        let mut export = false;
        let mut dataset = false;
        ui.horizontal(|ui| {
            if self.export_dir.is_empty() {
                self.export_dir = "runs/report".into();
            }
            ui.label("Export to");
            ui.text_edit_singleline(&mut self.export_dir);
            export = ui.button("Export (Markdown, PNG, CSV)").clicked();
            dataset = ui
                .button("Export demonstrations (LeRobot v3)")
                .on_hover_text("every accepted and redone demonstration as a LeRobot dataset with per-frame feasibility, in a new folder lerobot[-N] inside the export folder")
                .clicked();
        });
        if dataset {
            let dir = next_free(&std::path::Path::new(&self.export_dir).join("lerobot"));
            let environment = crate::lerobot::export::EnvironmentState::of_bench(&state.bench);
            match export_dataset(&state.store, &ExportFilter::default(), &environment, &dir) {
                Ok(s) => state.notify(
                    false,
                    format!(
                        "wrote {} (LeRobot v3.0): {} episodes, {} frames",
                        s.dir.display(),
                        s.episodes,
                        s.frames
                    ),
                ),
                Err(e) => state.notify(true, e.to_string()),
            }
        }
        if export {
            let dir = std::path::Path::new(&self.export_dir);
            let written = crate::results::study_tables(&state.store)
                .and_then(|tables| write_study_tables(&state.store, &tables, &state.bench, dir))
                .and_then(|(mut files, notes)| {
                    for n in notes {
                        log::warn!("{n}");
                    }
                    files.extend(write_workload_files(
                        &questionnaires,
                        self.scale,
                        crate::tlx::analysis::SdKind::Sample,
                        dir,
                    )?);
                    Ok(files)
                });
            match written {
                Ok(files) => state.notify(
                    false,
                    format!(
                        "wrote {}",
                        files
                            .iter()
                            .map(|p| p.display().to_string())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ),
                Err(e) => state.notify(true, format!("{e:#}")),
            }
        }
    }
}

/// `base`, or `base-2`, `base-3`, ... : the first that does not exist.
fn next_free(base: &std::path::Path) -> std::path::PathBuf {
    (1..)
        .map(|k| {
            if k == 1 {
                base.to_path_buf()
            } else {
                std::path::PathBuf::from(format!("{}-{k}", base.display()))
            }
        })
        .find(|p| !p.exists())
        .unwrap_or_else(|| base.to_path_buf())
}

fn table_one_ui(ui: &mut egui::Ui, t: Option<&TableOne>) {
    let Some(t) = t else {
        ui.label("Table I: no evaluation yet (train the policies, then Evaluate).");
        return;
    };
    ui.strong(format!(
        "Table I: success rate per participant and method (evaluation job {}, 95 % Wilson intervals)",
        t.job_id
    ));
    egui::Grid::new("table-one")
        .striped(true)
        .num_columns(1 + fabco_learning::Method::ALL.len())
        .show(ui, |ui| {
            ui.strong("participant");
            for m in fabco_learning::Method::ALL {
                ui.strong(m.label());
            }
            ui.end_row();
            for p in t.participants() {
                ui.label(p);
                for m in fabco_learning::Method::ALL {
                    match t.cell(p, m) {
                        Some(c) => {
                            let f = failures_text(c);
                            let r = ui.label(success_text(c));
                            if !f.is_empty() {
                                r.on_hover_text(format!("failures: {f}"));
                            }
                        }
                        None => {
                            ui.label("–");
                        }
                    }
                }
                ui.end_row();
            }
        });
}

fn feasibility_ui(ui: &mut egui::Ui, rows: &[FeasibilityRow]) {
    ui.strong("Feasibility with vs without feedback (per-demonstration mean w of accepted demonstrations)");
    if rows.is_empty() {
        ui.label("No accepted demonstrations yet.");
        return;
    }
    feasibility_grid_ui(ui, "feasibility", rows);
}

/// Which models scored the w above, and what Table I's policies learned from; the feasibility
/// under the policies' scoring when it is another.
fn provenance_ui(ui: &mut egui::Ui, p: &ScoringProvenance) {
    for line in p.lines() {
        if p.differs() && line.starts_with("Table I") {
            ui.colored_label(ui.visuals().warn_fg_color, line);
        } else {
            ui.label(line);
        }
    }
    if let Some(rows) = &p.policies_rows {
        ui.strong("Feasibility under the policies' scoring");
        feasibility_grid_ui(ui, "feasibility_policies", rows);
    }
}

fn feasibility_grid_ui(ui: &mut egui::Ui, id: &str, rows: &[FeasibilityRow]) {
    egui::Grid::new(id).striped(true).num_columns(5).show(ui, |ui| {
        for h in [
            "participant",
            "with feedback",
            "without feedback",
            "Welch t (df)",
            "p",
        ] {
            ui.strong(h);
        }
        ui.end_row();
        for r in rows {
            ui.label(&r.participant);
            for condition in Condition::BOTH {
                let n = r.values(condition).len();
                ui.label(crate::results::mean_sd_text(r.side(condition), n, 3));
            }
            ui.label(
                r.welch
                    .map_or("–".into(), |w| format!("{:.2} ({:.1})", w.t, w.df)),
            );
            ui.label(p_text(r.welch.map(|w| w.p_two_sided)));
            ui.end_row();
        }
    });
}

/// The feasibility transition: mean w over participants per accepted demonstration, a ± SD
/// band, with and without feedback.
fn transition_ui(ui: &mut egui::Ui, points: &[TransitionPoint]) {
    if points.is_empty() {
        return;
    }
    ui.strong("Feasibility over the demonstrations (mean over participants, ± SD band)");
    crate::gui::loss_plot::app_plot("transition", 220.0)
        .x_axis_label("accepted demonstration")
        // Demonstrations are counted: a tick only at whole numbers from 1 on.
        .x_axis_formatter(|mark, _| {
            if mark.value >= 1.0 && mark.value.fract() == 0.0 {
                format!("{}", mark.value as i64)
            } else {
                String::new()
            }
        })
        .include_x(0.5)
        .include_x(points.len() as f64 + 0.5)
        .y_axis_label("mean w")
        .include_y(0.0)
        .include_y(1.0)
        .allow_scroll(false)
        .show(ui, |plot| {
            for (name, colour, with) in [
                ("with feedback", egui::Color32::from_rgb(0, 114, 178), true),
                ("without feedback", egui::Color32::from_rgb(230, 159, 0), false),
            ] {
                let side: Vec<(f64, f64, f64)> = points
                    .iter()
                    .map(|p| {
                        (
                            p.index as f64,
                            if with { p.with_feedback } else { p.without_feedback },
                        )
                    })
                    .filter(|(_, (m, _, n))| *n > 0 && m.is_finite())
                    .map(|(x, (m, sd, _))| (x, m, if sd.is_finite() { sd } else { 0.0 }))
                    .collect();
                if side.is_empty() {
                    continue;
                }
                let xs: Vec<f64> = side.iter().map(|s| s.0).collect();
                let lo: Vec<f64> = side.iter().map(|s| s.1 - s.2).collect();
                let hi: Vec<f64> = side.iter().map(|s| s.1 + s.2).collect();
                plot.add(
                    egui_plot::FilledArea::new(format!("{name} ± SD"), &xs, &lo, &hi)
                        .fill_color(colour.gamma_multiply(0.25)),
                );
                plot.line(
                    egui_plot::Line::new(name, side.iter().map(|s| [s.0, s.1]).collect::<Vec<_>>())
                        .color(colour)
                        .width(2.0),
                );
            }
        });
}

/// The workload figure on screen (egui_plot; the exported PNG is plotters'): per measure a bar
/// per condition, height the mean, a whisker of ± one SD.
fn workload_plot_ui(ui: &mut egui::Ui, rows: &[WorkloadRow], scale: TlxScale) {
    if rows.iter().all(|r| r.side(true).1 == 0 && r.side(false).1 == 0) {
        return;
    }
    let names: Vec<String> = rows.iter().map(|r| r.measure.clone()).collect();
    crate::gui::loss_plot::app_plot("workload-plot", 300.0)
        .y_axis_label(format!("rating, {}", scale.label()))
        .include_y(0.0)
        .include_y(scale.max_value())
        .x_axis_formatter(move |mark, _| {
            let k = mark.value.round();
            if (mark.value - k).abs() < 1e-6 && k >= 0.0 {
                names.get(k as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .allow_scroll(false)
        .show(ui, |plot| {
            for (name, colour, with, offset) in [
                ("with feedback", egui::Color32::from_rgb(0, 114, 178), true, -0.2),
                (
                    "without feedback",
                    egui::Color32::from_rgb(230, 159, 0),
                    false,
                    0.2,
                ),
            ] {
                let mut bars = Vec::new();
                for (k, r) in rows.iter().enumerate() {
                    let ((mean, sd), n) = r.side(with);
                    if n == 0 || !mean.is_finite() {
                        continue;
                    }
                    let x = k as f64 + offset;
                    bars.push(egui_plot::Bar::new(x, mean).width(0.36));
                    if n > 1 && sd.is_finite() {
                        plot.line(
                            egui_plot::Line::new(
                                format!("{name} ± SD"),
                                vec![[x, mean - sd], [x, mean + sd]],
                            )
                            .color(egui::Color32::BLACK)
                            .width(1.5),
                        );
                    }
                }
                plot.bar_chart(egui_plot::BarChart::new(name, bars).color(colour));
            }
        });
}
