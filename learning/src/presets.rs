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

/// One network of a preset: `hidden` widths trained for `epochs` from `seed` (the paper's
/// optimiser otherwise), in the representation the presets use.
fn network(hidden: &[usize], epochs: usize, seed: u64, fdm_target: FdmTarget) -> DynamicsSettings {
    DynamicsSettings {
        hidden: hidden.to_vec(),
        train: TrainSettings {
            epochs,
            seed,
            ..TrainSettings::default()
        },
        fdm_target,
        // Measured in the label-quality report and Table I (see the manual, docs/book): the paper's
        // literal inputs leave a constant bias of ~9 mm/s in the IDM's labels that misses the
        // vial.
        idm_input: IdmInput::FdResidual,
        control_period_secs: crate::dynamics::default_control_period_secs(),
    }
}

/// The IDM's seed and the FDM's in every preset.
const IDM_SEED: u64 = 1;
const FDM_SEED: u64 = 2;

impl DynamicsPreset {
    /// The paper's numbers: 2500 trajectories, the 5-layer IDM and FDM, 2000 epochs (a GPU).
    pub fn paper() -> Self {
        let (hidden, target) = (&PAPER_DYNAMICS_HIDDEN[..], FdmTarget::NextPose);
        Self {
            name: "paper".into(),
            trajectories: 2500,
            validation_fraction: 0.2,
            idm: network(hidden, 2000, IDM_SEED, target),
            fdm: network(hidden, 2000, FDM_SEED, target),
        }
    }

    /// Minutes on two CPU cores: 1000 trajectories, three layers of 256.
    pub fn quick() -> Self {
        let hidden = &[256, 256, 256][..];
        Self {
            name: "quick".into(),
            trajectories: 1000,
            validation_fraction: 0.2,
            // The IDM's actions are the policies' labels: at 60 epochs its held-out error is
            // still falling (normalised L1 0.039 at 60, 0.030 at 150, 0.028 at 200) and
            // policies learned from its labels miss the vial; 150 epochs halve the error at
            // ~7 min on 2 cores.
            idm: network(hidden, 150, IDM_SEED, FdmTarget::Delta),
            fdm: network(hidden, 60, FDM_SEED, FdmTarget::Delta),
        }
    }

    /// The models the app trains on a first start (about a minute on two cores).
    pub fn starter() -> Self {
        let hidden = &[128, 128, 128][..];
        Self {
            name: "starter".into(),
            trajectories: 300,
            validation_fraction: 0.2,
            idm: network(hidden, 40, IDM_SEED, FdmTarget::Delta),
            fdm: network(hidden, 40, FDM_SEED, FdmTarget::Delta),
        }
    }

    /// Seconds: what the tests run.
    pub fn smoke() -> Self {
        let hidden = &[64, 64][..];
        Self {
            name: "smoke".into(),
            trajectories: 40,
            validation_fraction: 0.2,
            idm: network(hidden, 6, IDM_SEED, FdmTarget::Delta),
            fdm: network(hidden, 6, FDM_SEED, FdmTarget::Delta),
        }
    }

    /// The preset named `name` (one of [`PRESET_NAMES`]).
    pub fn by_name(name: &str) -> LearningResult<Self> {
        match name {
            "paper" => Ok(Self::paper()),
            "quick" => Ok(Self::quick()),
            "starter" => Ok(Self::starter()),
            "smoke" => Ok(Self::smoke()),
            other => Err(LearningError::InvalidSetting {
                field: "preset".into(),
                reason: format!("unknown preset `{other}` (use {})", PRESET_NAMES.join(", ")),
            }),
        }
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
