//! `fabco train-dynamics`: the IDM and FDM on collected robot motion.

use anyhow::{Context, Result};
use fabco_hw::BenchConfig;
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::{DynamicsKind, DynamicsModel, DynamicsPreset, EpochReport, RobotDataset};

use super::{SplitInfo, command_line, dynamics_paths, progress};
use crate::cli::TrainArgs;
use crate::dynamics_models::write_provenance;

/// Run it.
pub fn run(bench: &BenchConfig, a: &TrainArgs, choice: BackendChoice) -> Result<()> {
    let mut preset =
        DynamicsPreset::by_name(a.preset.preset.name())?.with_control_period(bench.arm.control_period_secs);
    if let Some(input) = a.idm_input {
        preset = preset.with_idm_input(input.value());
    }
    println!("IDM: {}", preset.idm.idm_input.describe());
    let (data_path, out) = dynamics_paths(&preset, a.data.as_ref(), a.out.as_ref());
    let data = RobotDataset::load_csv(&data_path).with_context(|| {
        format!(
            "loading robot-motion data (run `fabco collect --preset {}` first?)",
            preset.name
        )
    })?;
    let (train, val) = data.split(preset.validation_fraction, a.split_seed)?;
    println!(
        "{} trajectories: {} train / {} validation (split by trajectory, seed {})",
        data.trajectories.len(),
        train.len(),
        val.len(),
        a.split_seed
    );
    let selected = backend::select(choice)?;
    println!("backend: {}", selected.description);
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    for (kind, mut settings) in [
        (DynamicsKind::Idm, preset.idm.clone()),
        (DynamicsKind::Fdm, preset.fdm.clone()),
    ] {
        if let Some(e) = a.epochs {
            settings.train.epochs = e;
        }
        if let Some(schedule) = a.lr_schedule {
            settings.train.lr_schedule = schedule.value();
        }
        let bar = progress(settings.train.epochs as u64, kind.stem());
        let mut on_epoch = |r: &EpochReport| {
            bar.set_position(r.epoch as u64);
            bar.set_message(format!(
                "train L1 {:.5} val L1 {:.5}{}",
                r.train_loss,
                r.val_loss,
                if r.is_best { " *" } else { "" }
            ));
            fabco_learning::EpochControl::Continue(())
        };
        let model = DynamicsModel::train(kind, &train, &val, &settings, &selected, &mut on_epoch)?;
        bar.finish();
        model.save(&out)?;
        let h = &model.meta.history;
        println!(
            "{}: best validation L1 {:.5} at epoch {} of {} ({} steps, {:.1} s, {:.1} steps/s) -> {}",
            kind.stem(),
            h.best_val_loss,
            h.best_epoch,
            settings.train.epochs,
            h.steps,
            h.wall_secs,
            h.steps as f64 / h.wall_secs.max(1e-9),
            out.display()
        );
    }
    let split = SplitInfo {
        validation_fraction: preset.validation_fraction,
        seed: a.split_seed,
        train_trajectories: train.len(),
        validation_trajectories: val.len(),
    };
    std::fs::write(out.join("split.json"), serde_json::to_string_pretty(&split)?)?;
    write_provenance(
        &out,
        &format!("{} (data: {})", command_line(), data_path.display()),
    )?;
    Ok(())
}
