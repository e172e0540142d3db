//! `fabco experiment`: one file per part.

pub mod detect;
pub mod merge;
pub mod weighting;

use anyhow::{Context, Result};
use fabco_hw::BenchConfig;
use fabco_hw::sim::HabitSizes;
use fabco_learning::backend::BackendChoice;

use crate::cli::{ExperimentArgs, ExperimentWhat};

/// Run the part `a` names.
pub fn run(bench: &BenchConfig, a: &ExperimentArgs, choice: BackendChoice) -> Result<()> {
    match &a.what {
        ExperimentWhat::Weighting(w) => weighting::run(bench, w, choice),
        ExperimentWhat::Merge(m) => merge::run(m),
        ExperimentWhat::Detect(d) => detect::run(bench, d, choice),
    }
}

/// `sizes` with each `NAME=VALUE` of `edits` applied (a field of `[injected_habits.sizes]`);
/// an unknown name or a value that is not a positive number is an error naming it.
pub fn edited_sizes(mut sizes: HabitSizes, edits: &[String]) -> Result<HabitSizes> {
    for e in edits {
        let (name, value) = e
            .split_once('=')
            .with_context(|| format!("--size `{e}` is not NAME=VALUE (for example acceleration_mps2=12)"))?;
        let value: f64 = value
            .trim()
            .parse()
            .with_context(|| format!("--size {name}: `{value}` is not a number"))?;
        let mut table = serde_json::to_value(sizes)?;
        let fields = table.as_object_mut().context("sizes as a table")?;
        if !fields.contains_key(name.trim()) {
            anyhow::bail!(
                "--size: unknown habit size `{name}` (use {})",
                fields.keys().cloned().collect::<Vec<_>>().join(", ")
            );
        }
        fields.insert(name.trim().to_owned(), serde_json::json!(value));
        sizes = serde_json::from_value(table)?;
    }
    sizes.validate("--size", "sizes")?;
    Ok(sizes)
}
