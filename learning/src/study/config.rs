//! What a study runs: the presets (every size of the paper, quick and smoke in one place) and
//! the configuration of one run.

use std::path::PathBuf;

use fabco_hw::sim::ParticipantConfig;
use serde::{Deserialize, Serialize};

use crate::error::{LearningError, LearningResult};
use crate::feasibility::FeasibilitySettings;
use crate::policy::{LabelSource, PolicySettings};
use crate::presets::DynamicsPreset;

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
    /// The paper's sizes (a GPU): 50 demonstrations per condition, 2000 policy epochs, 30 trials.
    pub fn paper() -> Self {
        Self {
            name: "paper".into(),
            dynamics: DynamicsPreset::paper(),
            demonstrations_per_condition: 50,
            policy: PolicySettings::default(),
            trials: 30,
            max_attempts: 10,
        }
    }

    /// About 15 minutes on 2 CPU cores: the paper's demonstrations and trials, 300 policy epochs.
    pub fn quick() -> Self {
        Self {
            name: "quick".into(),
            dynamics: DynamicsPreset::quick(),
            policy: PolicySettings::default().with_epochs(300),
            ..Self::paper()
        }
    }

    /// Seconds: 6 demonstrations, 4 policy epochs, 4 trials.
    pub fn smoke() -> Self {
        Self {
            name: "smoke".into(),
            dynamics: DynamicsPreset::smoke(),
            demonstrations_per_condition: 6,
            policy: PolicySettings::default().with_epochs(4),
            trials: 4,
            max_attempts: 10,
        }
    }

    /// The preset named `name` (one of [`STUDY_PRESET_NAMES`]).
    pub fn by_name(name: &str) -> LearningResult<Self> {
        match name {
            "paper" => Ok(Self::paper()),
            "quick" => Ok(Self::quick()),
            "smoke" => Ok(Self::smoke()),
            _ => Err(LearningError::InvalidSetting {
                field: "preset".into(),
                reason: format!(
                    "unknown study preset `{name}` (use {})",
                    STUDY_PRESET_NAMES.join(", ")
                ),
            }),
        }
    }
}

/// Everything a study run needs besides the bench.
#[derive(Debug, Clone)]
pub struct StudyConfig {
    /// Sizes.
    pub preset: StudyPreset,
    /// Master seed.
    pub seed: u64,
    /// The seed of the robot motion and the IDM/FDM when it is not the master seed (`None`:
    /// the master seed). Fixing it lets several study seeds share one model set: their
    /// intervals then cover the demonstrations, the policies' initialisation and the trial
    /// starts, not the dynamics models.
    pub dynamics_seed: Option<u64>,
    /// The participants.
    pub participants: Vec<ParticipantConfig>,
    /// Feasibility settings (sigma_w 0.15, L1).
    pub feasibility: FeasibilitySettings,
    /// Folder for the robot data and the trained IDM/FDM: reused when it holds models made
    /// with the same bench, dynamics preset and seed, else (re)made and saved there.
    pub dynamics_cache: Option<PathBuf>,
    /// Action labels of the policies (the IDM; finite differences only as a diagnostic).
    pub labels: LabelSource,
    /// How FABCO and FABCO w/o FB weight their rows (the paper's: w).
    pub weighting: crate::weighting::WeightingRule,
    /// What the model-set folder of the dynamics cache records as having made its models
    /// (the command line).
    pub made_by: String,
}
