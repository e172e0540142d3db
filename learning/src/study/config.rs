//! What a study runs: the presets (every size of the paper, quick and smoke in one place) and
//! the configuration of one run.

use std::path::PathBuf;

use fabco_hw::sim::ParticipantConfig;
use serde::{Deserialize, Serialize};

use crate::error::LearningResult;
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
}

/// The named study presets: what `fabco study --preset` picks, what a policies job's settings
/// store (as its lower-case name), what the Training screen offers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum StudyPresetName {
    /// The paper's sizes (a GPU).
    Paper,
    /// About 3 minutes on two CPU cores once its IDM/FDM are cached (about 10 more the first time).
    Quick,
    /// Seconds.
    Smoke,
}

crate::presets::preset_names!(StudyPresetName => StudyPreset, "study preset", [
    Paper = "paper" => paper,
    Quick = "quick" => quick,
    Smoke = "smoke" => smoke,
]);

impl StudyPreset {
    /// The paper's sizes (a GPU): 50 demonstrations per condition, 2000 policy epochs, 30 trials.
    pub fn paper() -> Self {
        Self {
            name: "paper".into(),
            dynamics: DynamicsPreset::paper(),
            demonstrations_per_condition: 50,
            policy: PolicySettings::default(),
            trials: 30,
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
        }
    }

    /// The preset named `name` (one of [`StudyPresetName::ALL`]).
    pub fn by_name(name: &str) -> LearningResult<Self> {
        StudyPresetName::parse(name).map(StudyPresetName::preset)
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
