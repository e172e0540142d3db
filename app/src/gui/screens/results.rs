//! Results of the whole store. Today the NASA-TLX workload: the table (mean ± SD per subscale
//! and condition, raw and weighted TLX, paired t and Wilcoxon), its figure, and Export, which
//! writes the table, the figure and every answer into a folder (what `fabco report` writes).

use super::{Screen, ScreenId};
use crate::gui::state::AppState;
use crate::tlx::TlxScale;
use crate::tlx::analysis::{WorkloadRow, workload_table};
use crate::tlx::chart::workload_chart;
use crate::tlx::export::{FIGURE_SIZE_PX, write_workload_files};

/// The results screen.
#[derive(Default)]
pub struct ResultsScreen {
    scale: TlxScale,
    export_dir: String,
    figure: Option<(Vec<WorkloadRow>, TlxScale, egui::TextureHandle)>,
    message: Option<(bool, String)>,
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

impl Screen for ResultsScreen {
    fn title(&self) -> &'static str {
        "Results"
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &eframe::Frame, state: &mut AppState) -> Option<ScreenId> {
        ui.heading("Results");
        let all = match state.store.questionnaires() {
            Ok(q) => q,
            Err(e) => {
                ui.colored_label(ui.visuals().error_fg_color, e.to_string());
                return None;
            }
        };
        ui.strong("NASA-TLX workload (newest finished questionnaire per participant and condition)");
        ui.horizontal(|ui| {
            ui.label("Scale");
            ui.radio_value(&mut self.scale, TlxScale::Standard, "0-100");
            ui.radio_value(&mut self.scale, TlxScale::Paper, "0-9.5 (the paper)");
        });
        let rows = workload_table(&all, self.scale);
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
                for r in &rows {
                    ui.label(&r.measure);
                    for ((m, sd), n) in [(r.with_feedback, r.n_with), (r.without_feedback, r.n_without)] {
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
        let stale = self
            .figure
            .as_ref()
            .is_none_or(|(r, s, _)| *r != rows || *s != self.scale);
        if stale {
            match workload_chart(&rows, self.scale, FIGURE_SIZE_PX.0, FIGURE_SIZE_PX.1) {
                Ok(img) => {
                    let image = egui::ColorImage::from_rgba_unmultiplied(
                        [img.width as usize, img.height as usize],
                        &img.rgba,
                    );
                    let texture =
                        ui.ctx()
                            .load_texture("workload figure", image, egui::TextureOptions::LINEAR);
                    self.figure = Some((rows.clone(), self.scale, texture));
                }
                Err(e) => self.message = Some((true, e)),
            }
        }
        if let Some((_, _, texture)) = &self.figure {
            let w = ui.available_width().min(FIGURE_SIZE_PX.0 as f32);
            let h = w * FIGURE_SIZE_PX.1 as f32 / FIGURE_SIZE_PX.0 as f32;
            ui.image((texture.id(), egui::vec2(w, h)));
        }
        ui.horizontal(|ui| {
            if self.export_dir.is_empty() {
                self.export_dir = "runs/report".into();
            }
            ui.label("Export to");
            ui.text_edit_singleline(&mut self.export_dir);
            if ui.button("Export (Markdown, PNG, CSV)").clicked() {
                self.message = Some(
                    match write_workload_files(&all, self.scale, std::path::Path::new(&self.export_dir)) {
                        Ok(files) => (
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
                        Err(e) => (true, format!("{e:#}")),
                    },
                );
            }
        });
        if let Some((is_error, text)) = &self.message {
            let color = if *is_error {
                ui.visuals().error_fg_color
            } else {
                ui.visuals().text_color()
            };
            ui.colored_label(color, text);
        }
        None
    }
}
