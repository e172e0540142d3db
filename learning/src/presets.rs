//! Named experiment sizes: `paper` (the paper's numbers, for a GPU), `quick` (minutes on two
//! CPU cores), `starter` (the models the app trains on a first start, about a minute on two
//! cores), `smoke` (seconds, what the tests run).

use serde::{Deserialize, Serialize};

use crate::dynamics::{DynamicsSettings, FdmTarget};
use crate::error::LearningResult;
use crate::idm_input::IdmInput;
use crate::train::TrainSettings;

pub use crate::dynamics::PAPER_DYNAMICS_HIDDEN;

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

/// The named dynamics presets: what `--preset` picks, what a job's settings store (as its
/// lower-case name), what the Training screen offers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum DynamicsPresetName {
    /// The paper's numbers (a GPU).
    Paper,
    /// Minutes on two CPU cores.
    Quick,
    /// What the app trains on a first start (seconds on two CPU cores).
    Starter,
    /// Seconds (what tests run).
    Smoke,
}

/// The methods every preset-name enum has: `ALL` (largest first), `as_str`, `parse` (an error
/// that lists the names), `preset` (its sizes) and `Display` (its name).
macro_rules! preset_names {
    ($name:ident => $preset:ty, $what:literal, [$($variant:ident = $text:literal => $ctor:ident),+ $(,)?]) => {
        impl $name {
            /// Every preset, largest first.
            pub const ALL: [Self; [$(stringify!($variant)),+].len()] = [$(Self::$variant),+];

            /// Its lower-case name.
            pub fn as_str(self) -> &'static str {
                match self {
                    $(Self::$variant => $text,)+
                }
            }

            /// The preset called `name`.
            pub fn parse(name: &str) -> $crate::error::LearningResult<Self> {
                Self::ALL
                    .into_iter()
                    .find(|p| p.as_str() == name)
                    .ok_or_else(|| $crate::error::LearningError::InvalidSetting {
                        field: "preset".into(),
                        reason: format!(
                            concat!("unknown ", $what, " `{}` (use {})"),
                            name,
                            Self::ALL.map(Self::as_str).join(", ")
                        ),
                    })
            }

            /// Its sizes.
            pub fn preset(self) -> $preset {
                match self {
                    $(Self::$variant => <$preset>::$ctor(),)+
                }
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.as_str())
            }
        }
    };
}
pub(crate) use preset_names;

preset_names!(DynamicsPresetName => DynamicsPreset, "preset", [
    Paper = "paper" => paper,
    Quick = "quick" => quick,
    Starter = "starter" => starter,
    Smoke = "smoke" => smoke,
]);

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

    /// The preset named `name` (one of [`DynamicsPresetName::ALL`]).
    pub fn by_name(name: &str) -> LearningResult<Self> {
        DynamicsPresetName::parse(name).map(DynamicsPresetName::preset)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::{StudyPreset, StudyPresetName};

    #[test]
    fn every_named_preset_parses_from_its_name_and_carries_it() {
        for p in DynamicsPresetName::ALL {
            assert_eq!(DynamicsPresetName::parse(p.as_str()).expect("parse"), p);
            assert_eq!(p.preset().name, p.as_str());
            assert_eq!(DynamicsPreset::by_name(p.as_str()).expect("by name"), p.preset());
            let json = serde_json::to_string(&p).expect("json");
            assert_eq!(json, format!("\"{}\"", p.as_str()));
        }
        for p in StudyPresetName::ALL {
            assert_eq!(StudyPresetName::parse(p.as_str()).expect("parse"), p);
            assert_eq!(p.preset().name, p.as_str());
            assert_eq!(StudyPreset::by_name(p.as_str()).expect("by name"), p.preset());
        }
        let e = DynamicsPresetName::parse("huge").expect_err("unknown");
        assert!(e.to_string().contains("paper, quick, starter, smoke"), "{e}");
        let e = StudyPresetName::parse("starter").expect_err("not a study preset");
        assert!(e.to_string().contains("paper, quick, smoke"), "{e}");
    }

    #[test]
    fn the_default_network_is_the_papers() {
        let d = DynamicsSettings::default();
        assert_eq!(d.hidden, PAPER_DYNAMICS_HIDDEN);
        assert_eq!(d.train, TrainSettings::default());
        assert!((d.control_period_secs - 0.1).abs() < 1e-12);
    }
}
