//! `fabco collect`: random-motion data on the simulated bench.

use anyhow::{Context, Result};
use fabco_hw::{BenchConfig, RandomMotion, RobotArm, open_bench};
use fabco_learning::DynamicsPreset;
use fabco_learning::collect::collect_random_motion;

use super::{progress, run_dir};
use crate::cli::CollectArgs;

/// Run it.
pub fn run(bench: &BenchConfig, a: &CollectArgs) -> Result<()> {
    let preset = DynamicsPreset::by_name(a.preset.preset.name())?;
    let n = a.trajectories.unwrap_or(preset.trajectories);
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| run_dir(&preset.name).join("robot_motion.csv"));
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let mut arm = open_bench(bench)?;
    println!("collecting {n} random-motion trajectories on the {}", arm.name());
    let bar = progress(n as u64, "collect");
    let motion = RandomMotion::new(bench);
    let data = collect_random_motion(&mut arm, &motion, n, a.seed, &mut |done| {
        bar.set_position(done as u64)
    })?;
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
