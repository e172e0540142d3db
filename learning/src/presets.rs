//! Named experiment sizes: `paper` (the paper's numbers, for a GPU), `quick` (minutes on two
//! CPU cores), `starter` (the models the app trains on a first start, about a minute on two
//! cores), `smoke` (seconds, what the tests run).

use serde::{Deserialize, Serialize};

use crate::dynamics::{DynamicsSettings, FdmTarget};
use crate::error::{LearningError, LearningResult};
use crate::idm_input::IdmInput;
use crate::train::TrainSettings;

/// Hidden widths of the paper's IDM and FDM.
pub const PAPER_DYNAMICS_HIDDEN: [usize; 5] = [256, 1024, 2048, 1024, 256];

/// Sizes of a dynamics experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DynamicsPreset {
    /// Preset name.
    pub name: String,
    /// Random-motion trajectories to collect.
    pub trajectories: usize,
    /// Fraction of trajectories held out for validation (paper: 500 of 2500).
    pub validation_fraction: f64,
    /// IDM settings.
    pub idm: DynamicsSettings,
    /// FDM settings.
    pub fdm: DynamicsSettings,
}

/// Names accepted by [`DynamicsPreset::by_name`].
pub const PRESET_NAMES: [&str; 4] = ["paper", "quick", "starter", "smoke"];

impl DynamicsPreset {
    /// Look a preset up by name.
    pub fn by_name(name: &str) -> LearningResult<Self> {
        let (trajectories, hidden, epochs, fdm_target): (usize, Vec<usize>, usize, FdmTarget) = match name {
            "paper" => (2500, PAPER_DYNAMICS_HIDDEN.to_vec(), 2000, FdmTarget::NextPose),
            "quick" => (1000, vec![256, 256, 256], 60, FdmTarget::Delta),
            "starter" => (300, vec![128, 128, 128], 40, FdmTarget::Delta),
            "smoke" => (40, vec![64, 64], 6, FdmTarget::Delta),
            other => {
                return Err(LearningError::InvalidSetting {
                    field: "preset".into(),
                    reason: format!("unknown preset `{other}` (use {})", PRESET_NAMES.join(", ")),
                });
            }
        };
        // Measured in the label-quality report and Table I (see the README): the paper's literal
        // inputs leave a constant bias of ~9 mm/s in the IDM's labels that misses the vial.
        let idm_input = IdmInput::FdResidual;
        let settings = |seed| DynamicsSettings {
            hidden: hidden.clone(),
            train: TrainSettings {
                epochs,
                batch_size: 256,
                learning_rate: 1e-3,
                seed,
                lr_schedule: crate::train::LrSchedule::Constant,
            },
            fdm_target,
            idm_input,
            control_period_secs: crate::dynamics::default_control_period_secs(),
        };
        let mut idm = settings(1);
        if name == "quick" {
            // The IDM's actions are the policies' labels: at 60 epochs its held-out error is still
            // falling (normalised L1 0.039 at 60, 0.030 at 150, 0.028 at 200) and policies learned
            // from its labels miss the vial; 150 epochs halve the error at ~7 min on 2 cores.
            idm.train.epochs = 150;
        }
        Ok(Self {
            name: name.to_owned(),
            trajectories,
            validation_fraction: 0.2,
            idm,
            fdm: settings(2),
        })
    }

    /// The same preset with the IDM in representation `input` (e.g. the paper's literal one).
    pub fn with_idm_input(mut self, input: IdmInput) -> Self {
        self.idm.idm_input = input;
        self
    }

    /// Epochs of both networks.
    pub fn total_epochs(&self) -> usize {
        self.idm.train.epochs + self.fdm.train.epochs
    }

    /// The same preset for robot data recorded every `secs` seconds (the bench's control period).
    pub fn with_control_period(mut self, secs: f64) -> Self {
        self.idm.control_period_secs = secs;
        self.fdm.control_period_secs = secs;
        self
    }
}
