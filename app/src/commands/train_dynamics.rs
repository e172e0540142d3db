//! `fabco train-dynamics`: the IDM and FDM on collected robot motion (the pipeline's
//! `train_dynamics_pair`), into a model-set folder that names the data.

use anyhow::{Context, Result};
use fabco_hw::BenchConfig;
use fabco_learning::RobotDataset;
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::pipeline::{ModelSetDir, train_dynamics_pair};

use super::{TerminalProgress, command_line, dynamics_paths};
use crate::cli::TrainArgs;

/// Run it.
pub fn run(bench: &BenchConfig, a: &TrainArgs, choice: BackendChoice) -> Result<()> {
    let mut preset = a
        .preset
        .preset
        .preset()
        .with_control_period(bench.arm.control_period_secs);
    if let Some(input) = a.idm_input {
        preset = preset.with_idm_input(input);
    }
    for settings in [&mut preset.idm, &mut preset.fdm] {
        if let Some(e) = a.epochs {
            settings.train.epochs = e;
        }
        if let Some(schedule) = a.lr_schedule {
            settings.train.lr_schedule = schedule.value();
        }
    }
    println!("IDM: {}", preset.idm.idm_input.describe());
    let (data_path, out) = dynamics_paths(&preset, a.data.as_ref(), a.out.as_ref());
    let data = RobotDataset::load_csv(&data_path).with_context(|| {
        format!(
            "loading robot-motion data (run `fabco collect --preset {}` first?)",
            preset.name
        )
    })?;
    let trajectories = data.trajectories.len();
    let selected = backend::select(choice)?;
    println!("backend: {}", selected.description);
    let mut bars = TerminalProgress::default();
    let set = train_dynamics_pair(data, &preset, a.split_seed, &selected, 0.0, &mut bars)?;
    bars.finish();
    println!(
        "{trajectories} trajectories: {} train / {} validation (split by trajectory, seed {})",
        set.split.train_trajectories, set.split.validation_trajectories, a.split_seed
    );
    let data_abs =
        std::fs::canonicalize(&data_path).with_context(|| format!("resolving {}", data_path.display()))?;
    set.save_beside_data(
        &ModelSetDir::new(&out),
        &format!("{} (data: {})", command_line(), data_path.display()),
        &data_abs,
    )?;
    for (model, settings) in [(&set.idm, &preset.idm), (&set.fdm, &preset.fdm)] {
        let h = &model.meta.history;
        println!(
            "{}: best validation L1 {:.5} at epoch {} of {} ({} steps, {:.1} s, {:.1} steps/s) -> {}",
            model.kind().stem(),
            h.best_val_loss,
            h.best_epoch,
            settings.train.epochs,
            h.steps,
            h.wall_secs,
            h.steps as f64 / h.wall_secs.max(1e-9),
            out.display()
        );
    }
    Ok(())
}
