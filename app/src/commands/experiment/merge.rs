//! `fabco experiment merge`: join experiment folders run apart (`--cell K` on several machines,
//! each into its own folder) into one; the report and the figure once every cell is there.

use anyhow::Result;
use fabco_learning::experiment::weighting::{self, Extension, WeightingDesign, report};

use super::weighting::{print_readings, write_figure};
use crate::cli::MergeArgs;

/// Run it.
pub fn run(a: &MergeArgs) -> Result<()> {
    let outcome = weighting::merge(&a.out, &a.inputs)?;
    println!("{} cells copied into {}", outcome.reused, a.out.display());
    if !outcome.missing.is_empty() {
        let design = WeightingDesign::read(&a.out)?
            .ok_or_else(|| anyhow::anyhow!("{} lost its design", a.out.display()))?;
        let full = weighting::extended(&design, &Extension::read_all(&a.out)?);
        let cells = full.cells();
        let named: Vec<String> = outcome
            .missing
            .iter()
            .take(20)
            .filter_map(|i| cells.iter().find(|c| c.index == *i))
            .map(|c| format!("cell {} ({})", c.index, c.describe()))
            .collect();
        anyhow::bail!(
            "{} of {} cells are missing, so no report was written: {}{}; run them (`--cell K`) and merge again",
            outcome.missing.len(),
            cells.len(),
            named.join(", "),
            if outcome.missing.len() > named.len() {
                ", ..."
            } else {
                ""
            }
        );
    }
    if let Some((summary, files)) = outcome.summary {
        let design = WeightingDesign::read(&a.out)?
            .ok_or_else(|| anyhow::anyhow!("{} lost its design", a.out.display()))?;
        let figure = a.out.join(report::FIGURE_FILE);
        write_figure(&design, &summary, &figure)?;
        print_readings(&design, &summary);
        for f in files.iter().chain(std::iter::once(&figure)) {
            println!("wrote {}", f.display());
        }
    }
    Ok(())
}
