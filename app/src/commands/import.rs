//! `fabco import lerobot DIR`: a LeRobot v3 dataset into the study store. The dataset is read
//! and checked whole before anything is written; participant codes already in the store are
//! refused.

use std::path::Path;

use anyhow::Result;
use fabco_learning::FeasibilitySettings;
use fabco_learning::backend::{self, BackendChoice};

use crate::cli::{ImportArgs, ImportWhat};
use crate::dynamics_models::{ModelSet, load_and_register};
use crate::lerobot::import::{ImportOptions, import_dataset};
use crate::lerobot::read::read_dataset;
use crate::store::Store;

/// Run it.
pub fn run(a: &ImportArgs, store_path: &Path) -> Result<()> {
    let ImportWhat::Lerobot(l) = &a.what;
    let dataset = read_dataset(&l.dir)?;
    let mut store = Store::open(store_path)?;
    let models = match &l.models {
        Some(dir) => {
            let cpu = backend::select(BackendChoice::Cpu)?;
            let settings = FeasibilitySettings {
                sigma_w: l.sigma_w,
                ..FeasibilitySettings::default()
            };
            settings.validate()?;
            let set = ModelSet {
                dir: dir.clone(),
                made_by: format!("fabco import lerobot --models {}", dir.display()),
                summary: String::new(),
            };
            Some(load_and_register(&set, &cpu, settings, &mut store)?)
        }
        None => None,
    };
    let summary = import_dataset(
        &mut store,
        &dataset,
        &ImportOptions {
            code_prefix: l.code_prefix.clone(),
            default_participant: l.participant.clone(),
            rescore: models.as_ref(),
        },
    )?;
    println!(
        "imported {} episodes of {} into {}: {} participants, {} sessions, {} accepted{}",
        dataset.episodes.len(),
        l.dir.display(),
        store_path.display(),
        summary.participants,
        summary.sessions,
        summary.accepted,
        if models.is_some() {
            " (scored with the given IDM/FDM)"
        } else {
            " (w as in the dataset)"
        }
    );
    Ok(())
}
