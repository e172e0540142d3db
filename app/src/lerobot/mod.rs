//! The demonstrations as a LeRobot dataset (layout v3.0, what `lerobot` 0.4+ reads with
//! `LeRobotDataset(repo_id, root=DIR)`), and back into a store.
//!
//! ```text
//! DIR/meta/info.json                         fps, features (dtype, shape, names), totals, paths
//! DIR/meta/stats.json                        min, max, mean, std, count, q01 q10 q50 q90 q99
//! DIR/meta/tasks.parquet                     task (pandas index), task_index
//! DIR/meta/episodes/chunk-000/file-000.parquet   one row per episode: LeRobot's columns,
//!                                            per-episode stats/..., participant, condition,
//!                                            mean feasibility, accepted or redone, ...
//! DIR/meta/fabco.json                        provenance: store, filters, models (sha256)
//! DIR/data/chunk-000/file-000.parquet        one row per control step (see `features`)
//! ```
//!
//! [`export::export_dataset`] writes one; [`read::read_dataset`] reads and checks one whole
//! (ours or one recorded elsewhere with a 12-D `observation.state`) before
//! [`import::import_dataset`] writes anything into a store.

pub mod columns;
pub mod export;
pub mod features;
pub mod import;
pub mod read;
pub mod stats;

use std::collections::HashMap;
use std::path::Path;

use crate::store::StoreError;

/// The tasks file.
pub const TASKS_FILE: &str = "meta/tasks.parquet";
/// The (one) episodes file this project writes.
pub const EPISODES_FILE: &str = "meta/episodes/chunk-000/file-000.parquet";
/// The project's provenance file beside LeRobot's metadata.
pub const FABCO_META_FILE: &str = "fabco.json";

/// Errors of dataset export and import.
#[derive(Debug, thiserror::Error)]
pub enum LeRobotError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// What the system said.
        source: std::io::Error,
    },
    /// A parquet file could not be read or written.
    #[error("{path}: not a readable parquet file ({reason})")]
    Parquet {
        /// The file.
        path: String,
        /// What the parquet reader said.
        reason: String,
    },
    /// The content is not what a dataset of this layout holds.
    #[error("{path}: {reason}")]
    Invalid {
        /// The file or folder.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// The store refused.
    #[error(transparent)]
    Store(#[from] StoreError),
}

impl LeRobotError {
    fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.display().to_string(),
            source,
        }
    }

    /// `path` does not hold what a dataset of this layout holds, or cannot be written as asked.
    fn invalid(path: &Path, reason: impl Into<String>) -> Self {
        Self::Invalid {
            path: path.display().to_string(),
            reason: reason.into(),
        }
    }
}

/// Result of this module.
pub type LeRobotResult<T> = Result<T, LeRobotError>;

/// What each of the project's columns means (written into `meta/fabco.json`).
pub fn column_docs() -> HashMap<&'static str, &'static str> {
    HashMap::from([
        (
            features::STATE,
            "interface pose then pipette-tip pose, robot base frame: x, y, z in m, rotation vector in rad",
        ),
        (
            features::ACTION,
            "the IDM's action label: TCP twist in the base frame, m/s and rad/s (an episode's last frame holds the one before it)",
        ),
        (
            features::ENVIRONMENT_STATE,
            "the vial opening: position (m) and rotation vector (rad) in the frame of observation.state, then its diameter (m)",
        ),
        (
            features::ACTION_VALID,
            "the frame has an action label of its own (all but an episode's last frame, which repeats the one before)",
        ),
        (
            features::FEASIBILITY,
            "w_t in [0, 1]: feasibility of the transition leaving the frame (the last frame repeats the one entering it)",
        ),
        (
            features::RESIDUAL,
            "|FDM(p_t, IDM(p_t-1, p_t, p_t+1)) - p_t+1| per pose axis over the axis range (dimensionless)",
        ),
        (
            features::FEASIBILITY_VALID,
            "false where w is 0 because the transition touches an untracked step",
        ),
        (
            features::TRACKED,
            "false where motion capture lost the interface or the pipette",
        ),
        (features::GRIPPER, "finger opening of the hand-held interface, m"),
        (
            features::HABIT,
            "ground truth of a synthetic demonstrator: the habit injected into the frame (1 wrist_beyond_limit, 2 leave_workspace, 3 jump, 4 acceleration, 5 glitch_train, 6 pause; 0 clean; -1 not known)",
        ),
        (
            features::INFEASIBILITY,
            "the arm limit the transition leaving the frame breaks (1 workspace, 2 rotation_limit, 3 speed, 4 acceleration; 0 feasible; -1 not judged)",
        ),
    ])
}
