//! Write the workload results of a store into a folder: `workload.md` (the table), `workload.png`
//! (the figure) and `tlx_answers.csv` (one row per answer). `fabco report` and the Results
//! screen's Export button call this one function.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use super::TlxScale;
use super::analysis::{SdKind, answer_rows, workload_markdown, workload_table_with};
use super::chart::workload_chart;
use crate::store::QuestionnaireRow;

/// Size of the exported figure, pixels.
pub const FIGURE_SIZE_PX: (u32, u32) = (1100, 560);

/// Write the three files into `dir` (created when missing), the table with the SD of `sd`;
/// returns their paths.
pub fn write_workload_files(
    all: &[QuestionnaireRow],
    scale: TlxScale,
    sd: SdKind,
    dir: &Path,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let table = workload_table_with(all, scale, sd);
    let md_path = dir.join("workload.md");
    let text = format!(
        "{}\nThe spread is the {}.\n",
        workload_markdown(&table, scale),
        sd.label()
    );
    std::fs::write(&md_path, text).with_context(|| format!("writing {}", md_path.display()))?;
    let png_path = dir.join("workload.png");
    let figure =
        workload_chart(&table, scale, FIGURE_SIZE_PX.0, FIGURE_SIZE_PX.1).map_err(anyhow::Error::msg)?;
    fabco_render::export::save_png(&figure, &png_path)?;
    let csv_path = dir.join("tlx_answers.csv");
    let mut w =
        csv::Writer::from_path(&csv_path).with_context(|| format!("writing {}", csv_path.display()))?;
    for r in answer_rows(all) {
        w.serialize(r)?;
    }
    w.flush()?;
    Ok(vec![md_path, png_path, csv_path])
}
