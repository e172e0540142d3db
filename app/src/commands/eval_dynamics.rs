//! `fabco eval-dynamics`: held-out errors of the IDM and FDM per dimension.

use anyhow::{Result, bail};
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::pipeline::ModelSetDir;
use fabco_learning::{DynamicsKind, DynamicsModel, RobotDataset};

use super::dynamics_paths;
use crate::cli::EvalArgs;

/// Run it.
pub fn run(a: &EvalArgs, choice: BackendChoice) -> Result<()> {
    let preset = a.preset.preset.preset();
    let (default_data, dir) = dynamics_paths(&preset, a.data.as_ref(), a.models.as_ref());
    let set = ModelSetDir::new(&dir);
    let (manifest, _) = set.read_manifest()?;
    let Some(split) = manifest.split.clone() else {
        bail!(
            "{} does not record the split its models were trained on (made by `fabco train-dynamics` or `fabco study`?)",
            dir.display()
        );
    };
    // The data as given, else the data the manifest names, else the preset's default path.
    let (data, data_path) = match (&a.data, &manifest.robot_motion) {
        (None, Some(_)) => (set.load_robot_motion(&manifest)?, dir.clone()),
        _ => (RobotDataset::load_csv(&default_data)?, default_data),
    };
    let (train, val) = data.split(split.validation_fraction, split.seed)?;
    if train.len() != split.train_trajectories || val.len() != split.validation_trajectories {
        bail!(
            "{} does not split like the data the models were trained on ({} / {} trajectories, expected {} / {})",
            data_path.display(),
            train.len(),
            val.len(),
            split.train_trajectories,
            split.validation_trajectories
        );
    }
    let selected = backend::select(choice)?;
    let mut evals = Vec::new();
    for kind in [DynamicsKind::Idm, DynamicsKind::Fdm] {
        let model = DynamicsModel::load(&dir, kind, &selected.device)?;
        let e = model.evaluate(&val)?;
        let (unit_t, unit_r, what) = match kind {
            DynamicsKind::Idm => ("mm/s", "deg/s", "action"),
            DynamicsKind::Fdm => ("mm", "deg", "next pose"),
        };
        println!(
            "\n{} on {} validation trajectories ({} rows): {what} error",
            kind.stem().to_uppercase(),
            val.len(),
            e.rows
        );
        println!(
            "{:>10} {:>12} {:>12} {:>14}",
            "dim", "L1 (norm.)", "MAE", "mean |ref|"
        );
        let names = match kind {
            DynamicsKind::Idm => ["vx", "vy", "vz", "wx", "wy", "wz"],
            DynamicsKind::Fdm => ["x", "y", "z", "rx", "ry", "rz"],
        };
        let mae = e.mae_mm_deg();
        let reference = e.reference_mm_deg();
        for k in 0..6 {
            let unit = if k < 3 { unit_t } else { unit_r };
            println!(
                "{:>10} {:>12.5} {:>8.3} {unit:<5} {:>8.3} {unit}",
                names[k], e.l1_normalized[k], mae[k], reference[k]
            );
        }
        evals.push(e);
    }
    let idm = DynamicsModel::load(&dir, DynamicsKind::Idm, &selected.device)?;
    println!(
        "\nIDM labels on the validation trajectories against the commands sent, by speed\n{}",
        fabco_learning::label_quality::markdown_table(&fabco_learning::label_quality::robot_label_quality(
            &idm, &val
        )?)
    );
    if let Some(path) = &a.json {
        std::fs::write(path, serde_json::to_string_pretty(&evals)?)?;
    }
    Ok(())
}
