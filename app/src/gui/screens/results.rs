//! Results of the whole store. Today the NASA-TLX workload: the table (mean ± SD per subscale
//! and condition, raw and weighted TLX, paired t and Wilcoxon), its figure, and Export, which
//! writes the table, the figure and every answer into a folder (what `fabco report` writes).
//! The table and the figure are recomputed only when the store or the scale changes.

use super::{Screen, ScreenId};
use crate::gui::state::AppState;
use crate::store::QuestionnaireRow;
use crate::tlx::TlxScale;
use crate::tlx::analysis::{WorkloadRow, workload_table};
use crate::tlx::chart::workload_chart;
use crate::tlx::export::{FIGURE_SIZE_PX, write_workload_files};

/// What the screen shows, for one store revision and scale.
struct Computed {
    key: ((u64, i64), TlxScale),
    questionnaires: Vec<QuestionnaireRow>,
    rows: Vec<WorkloadRow>,
    figure: Option<egui::TextureHandle>,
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
    p.map_or("-".into(), |p| format!("{p:.4}"))
}

impl ResultsScreen {
    /// Recompute the table and the figure when the store or the scale changed.
    fn refresh(&mut self, ctx: &egui::Context, state: &mut AppState) -> Result<(), String> {
        let key = (state.store.revision().map_err(|e| e.to_string())?, self.scale);
        if self.computed.as_ref().is_some_and(|c| c.key == key) {
            return Ok(());
        }
        let questionnaires = state.store.questionnaires().map_err(|e| e.to_string())?;
        let rows = workload_table(&questionnaires, self.scale);
        let figure = match workload_chart(&rows, self.scale, FIGURE_SIZE_PX.0, FIGURE_SIZE_PX.1) {
            Ok(img) => {
                let image = egui::ColorImage::from_rgba_unmultiplied(
                    [img.width as usize, img.height as usize],
                    &img.rgba,
                );
                Some(ctx.load_texture("workload figure", image, egui::TextureOptions::LINEAR))
            }
            Err(e) => {
                state.notify(true, e);
                None
            }
        };
        self.computed = Some(Computed {
            key,
            questionnaires,
            rows,
            figure,
        });
        Ok(())
    }
}

impl Screen for ResultsScreen {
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
        ui.strong("NASA-TLX workload (newest finished questionnaire per participant and condition)");
        ui.horizontal(|ui| {
            ui.label("Scale");
            ui.radio_value(&mut self.scale, TlxScale::Standard, "0-100");
            ui.radio_value(&mut self.scale, TlxScale::Paper, "0-9.5 (the paper)");
        });
        if let Err(e) = self.refresh(ui.ctx(), state) {
            ui.colored_label(ui.visuals().error_fg_color, e);
            return;
        }
        let Some(c) = &self.computed else { return };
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
                    for ((m, sd), n) in [r.side(true), r.side(false)] {
                        ui.label(if n == 0 {
                            "-".into()
                        } else {
                            format!("{m:.2} ± {sd:.2} (n {n})")
                        });
                    }
                    ui.label(r.paired_t.map_or("-".into(), |t| format!("{:.2}", t.t)));
                    ui.label(p_text(r.paired_t.map(|t| t.p_two_sided)));
                    ui.label(r.wilcoxon.map_or("-".into(), |w| format!("{:.1}", w.w_plus)));
                    ui.label(p_text(r.wilcoxon.map(|w| w.p_two_sided)));
                    ui.end_row();
                }
            });
        if let Some(texture) = &c.figure {
            let w = ui.available_width().min(FIGURE_SIZE_PX.0 as f32);
            let h = w * FIGURE_SIZE_PX.1 as f32 / FIGURE_SIZE_PX.0 as f32;
            ui.image((texture.id(), egui::vec2(w, h)));
        }
        let mut export = false;
        ui.horizontal(|ui| {
            if self.export_dir.is_empty() {
                self.export_dir = "runs/report".into();
            }
            ui.label("Export to");
            ui.text_edit_singleline(&mut self.export_dir);
            export = ui.button("Export (Markdown, PNG, CSV)").clicked();
        });
        if export {
            let dir = std::path::Path::new(&self.export_dir);
            match write_workload_files(&c.questionnaires, self.scale, dir) {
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
