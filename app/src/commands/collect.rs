//! `fabco collect`: random-motion data on the bench (the pipeline's collection).

use anyhow::{Context, Result};
use fabco_hw::BenchConfig;
use fabco_learning::LearningError;
use fabco_learning::pipeline::collect_robot_motion;

use super::{TerminalProgress, run_dir};
use crate::cli::CollectArgs;

/// Run it.
pub fn run(bench: &BenchConfig, a: &CollectArgs) -> Result<()> {
    let preset = a.preset.preset.preset();
    let n = a.trajectories.unwrap_or(preset.trajectories);
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| run_dir(&preset.name).join("robot_motion.csv"));
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let mut bar = crate::operator_gate::for_bench(bench, a.unattended)
        .context("reading the operator's go from standard input")?
        .map_or_else(TerminalProgress::default, TerminalProgress::with_operator);
    let data = match collect_robot_motion(bench, n, a.seed, 1.0, &mut bar) {
        Err(LearningError::Cancelled { after_epoch, .. }) => {
            anyhow::bail!(
                "stopped by the operator after {after_epoch} of {n} trajectories; nothing was written"
            )
        }
        other => other?,
    };
    bar.finish();
    data.save_csv(&out)?;
    let samples: usize = data.trajectories.iter().map(|t| t.poses.len()).sum();
    println!(
        "wrote {} trajectories ({samples} samples) to {}",
        data.trajectories.len(),
        out.display()
    );
    Ok(())
}
