//! `fabco report`: the results of a study store, headless: Table I of the newest evaluation,
//! feasibility with vs without feedback, the NASA-TLX workload table (the paper's Table II
//! layout), its figure and every answer as CSV; the store is only read.

use std::path::Path;

use anyhow::Result;
use fabco_hw::BenchConfig;

use crate::cli::ReportArgs;
use crate::results;
use crate::tlx::analysis::{SdKind, workload_markdown, workload_table_with};
use crate::tlx::export::write_workload_files;

/// Run it.
pub fn run(bench: &BenchConfig, a: &ReportArgs, store_path: &Path) -> Result<()> {
    let store = crate::store::open_for_reading(store_path)?;
    let tables = results::study_tables(&store)?;
    if tables.table1_source.is_some() {
        println!("{}", tables.table1_markdown());
    }
    println!("{}", tables.feasibility_markdown());
    let (mut written, notes) = results::write_study_tables(&store, &tables, bench, &a.out)?;
    for n in notes {
        eprintln!("fabco report: {n}");
    }
    let all = store.questionnaires()?;
    let scale = a.scale;
    let sd = if a.population_sd {
        SdKind::Population
    } else {
        SdKind::Sample
    };
    println!(
        "{}",
        workload_markdown(&workload_table_with(&all, scale, sd), scale)
    );
    println!("The spread is the {}.", sd.label());
    written.extend(write_workload_files(&all, scale, sd, &a.out)?);
    let files = written;
    println!(
        "{} questionnaires -> {}",
        all.len(),
        files
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}
