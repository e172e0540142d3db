//! The dynamics cache of a study: robot data and IDM/FDM kept in a folder with the key they
//! were made from (bench, dynamics preset, seed), reused while the key is the same.

use std::path::Path;

use crate::data::RobotDataset;
use crate::dynamics::{DynamicsKind, DynamicsModel};
use crate::error::{LearningResult, io_err};

/// File in the dynamics cache that says what its models were made from.
pub(super) const CACHE_KEY_FILE: &str = "study_dynamics_key.json";

/// The cached robot data and IDM/FDM in `dir` when they were made from `key` (bench,
/// dynamics preset, seed); `None` (and a warning when the files are unusable) otherwise.
pub(super) fn cached_dynamics(
    dir: &Path,
    key: &str,
    device: &burn::tensor::Device,
) -> Option<(DynamicsModel, DynamicsModel, RobotDataset)> {
    let stored = std::fs::read_to_string(dir.join(CACHE_KEY_FILE)).ok()?;
    if stored != key {
        return None;
    }
    let load = || -> LearningResult<_> {
        Ok((
            DynamicsModel::load(dir, DynamicsKind::Idm, device)?,
            DynamicsModel::load(dir, DynamicsKind::Fdm, device)?,
            RobotDataset::load_csv(&dir.join("robot_motion.csv"))?,
        ))
    };
    match load() {
        Ok(v) => Some(v),
        Err(e) => {
            log::warn!("dynamics cache {} unusable ({e}); retraining", dir.display());
            None
        }
    }
}

/// Save the robot data and models into `dir` under `key`.
pub(super) fn save_dynamics(
    dir: &Path,
    key: &str,
    idm: &DynamicsModel,
    fdm: &DynamicsModel,
    data: &RobotDataset,
) -> LearningResult<()> {
    idm.save(dir)?;
    fdm.save(dir)?;
    data.save_csv(&dir.join("robot_motion.csv"))?;
    let key_path = dir.join(CACHE_KEY_FILE);
    std::fs::write(&key_path, key).map_err(io_err(&key_path))
}
