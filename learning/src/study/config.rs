//! What a study runs: the presets (every size of the paper, quick and smoke in one place) and
//! the configuration of one run.

use std::path::PathBuf;

use fabco_hw::sim::ParticipantConfig;
use serde::{Deserialize, Serialize};

use crate::error::{LearningError, LearningResult};
use crate::feasibility::FeasibilitySettings;
use crate::policy::{LabelSource, PAPER_POLICY_HIDDEN, PolicySettings};
use crate::presets::DynamicsPreset;
use crate::train::TrainSettings;

/// Sizes of a study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyPreset {
    /// Name.
    pub name: String,
    /// Robot data and dynamics models.
    pub dynamics: DynamicsPreset,
    /// Demonstrations per participant and condition (paper: 50).
    pub demonstrations_per_condition: usize,
    /// Policy learning.
    pub policy: PolicySettings,
    /// Trials per method and participant (paper: 30).
    pub trials: usize,
    /// Most attempts at one demonstration when motion capture rejects it.
    pub max_attempts: usize,
}

/// Names accepted by [`StudyPreset::by_name`].
pub const STUDY_PRESET_NAMES: [&str; 3] = ["paper", "quick", "smoke"];

impl StudyPreset {
    /// `paper`: the paper's sizes (a GPU); `quick`: ~15 min on 2 CPU cores; `smoke`: seconds.
    pub fn by_name(name: &str) -> LearningResult<Self> {
        if !STUDY_PRESET_NAMES.contains(&name) {
            return Err(LearningError::InvalidSetting {
                field: "preset".into(),
                reason: format!(
                    "unknown study preset `{name}` (use {})",
                    STUDY_PRESET_NAMES.join(", ")
                ),
            });
        }
        let dynamics = DynamicsPreset::by_name(name)?;
        let (demos, epochs, trials) = match name {
            "paper" => (50, 2000, 30),
            "quick" => (50, 300, 30),
            _ => (6, 4, 4),
        };
        Ok(Self {
            name: name.to_owned(),
            dynamics,
            demonstrations_per_condition: demos,
            policy: PolicySettings {
                hidden: PAPER_POLICY_HIDDEN.to_vec(),
                train: TrainSettings {
                    epochs,
                    batch_size: 256,
                    learning_rate: 1e-3,
                    seed: 7,
                    lr_schedule: crate::train::LrSchedule::Constant,
                },
                validation_fraction: 0.2,
            },
            trials,
            max_attempts: 10,
        })
    }
}

/// Everything a study run needs besides the bench.
#[derive(Debug, Clone)]
pub struct StudyConfig {
    /// Sizes.
    pub preset: StudyPreset,
    /// Master seed.
    pub seed: u64,
    /// The participants.
    pub participants: Vec<ParticipantConfig>,
    /// Feasibility settings (sigma_w 0.15, L1).
    pub feasibility: FeasibilitySettings,
    /// Folder for the robot data and the trained IDM/FDM: reused when it holds models made
    /// with the same bench, dynamics preset and seed, else (re)made and saved there.
    pub dynamics_cache: Option<PathBuf>,
    /// Action labels of the policies (the IDM; finite differences only as a diagnostic).
    pub labels: LabelSource,
    /// What the model-set folder of the dynamics cache records as having made its models
    /// (the command line).
    pub made_by: String,
}
