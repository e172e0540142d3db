//! `fabco tlx-report`: the NASA-TLX workload table of a study store (the paper's Table II
//! layout), its bar chart with ± SD error bars, and every answer as CSV. The store is only read.

use std::path::Path;

use anyhow::{Context, Result};

use crate::cli::TlxReportArgs;
use crate::store::Store;
use crate::tlx::analysis::{answer_rows, workload_markdown, workload_table};
use crate::tlx::chart::workload_chart;

/// Run it.
pub fn run(a: &TlxReportArgs, store_path: &Path) -> Result<()> {
    let store = Store::open(store_path)?;
    let all = store.questionnaires()?;
    let scale = a.scale.value();
    let table = workload_table(&all, scale);
    let markdown = workload_markdown(&table, scale);
    println!("{markdown}");
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let md_path = a.out.join("workload.md");
    std::fs::write(&md_path, &markdown).with_context(|| format!("writing {}", md_path.display()))?;
    let csv_path = a.out.join("tlx_answers.csv");
    let mut w =
        csv::Writer::from_path(&csv_path).with_context(|| format!("writing {}", csv_path.display()))?;
    let rows = answer_rows(&all);
    for r in &rows {
        w.serialize(r)?;
    }
    w.flush()?;
    let png_path = a.out.join("workload.png");
    let figure = workload_chart(&table, scale, 1100, 560).map_err(anyhow::Error::msg)?;
    fabco_render::export::save_png(&figure, &png_path)?;
    println!(
        "{} questionnaires, {} answers -> {}, {}, {}",
        all.len(),
        rows.len(),
        md_path.display(),
        csv_path.display(),
        png_path.display()
    );
    Ok(())
}
