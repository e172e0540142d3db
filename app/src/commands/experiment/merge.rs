//! `fabco experiment merge`: join experiment folders run apart (`--cell K` on several machines,
//! each into its own folder) into one; the report and the figure once every cell is there.

use anyhow::Result;
use fabco_learning::experiment::weighting::{self, WeightingDesign, report};

use super::weighting::{print_readings, write_figure};
use crate::cli::MergeArgs;

/// Run it.
pub fn run(a: &MergeArgs) -> Result<()> {
    let outcome = weighting::merge(&a.out, &a.inputs)?;
    println!(
        "{} cells copied into {}; {} still missing",
        outcome.reused,
        a.out.display(),
        outcome.missing
    );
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
