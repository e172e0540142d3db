//! FABCO learning: robot-motion datasets, the inverse and forward dynamics models and their
//! training on burn (wgpu on a GPU, flex on the CPU), feasibility, feasibility-weighted
//! policies, their evaluation, and the simulated study.
//!
//! This crate knows nothing of windows or the UI.

pub mod backend;
pub mod collect;
pub mod condition;
pub mod data;
pub mod digest;
pub mod dynamics;
pub mod error;
pub mod evaluate;
pub mod experiment;
pub mod export;
pub mod feasibility;
pub mod fused_adam;
pub mod idm_input;
pub mod label_quality;
pub mod malloc;
pub mod mlp;
pub mod pipeline;
pub mod policy;
pub mod presets;
pub mod report;
pub mod resampling;
mod serde_nan;
pub mod speed;
pub mod stats;
pub mod study;
pub mod threads;
pub mod train;
pub mod weighting;

pub use backend::{BackendChoice, BackendKind, SelectedBackend};
pub use condition::Condition;
pub use data::{MinMax, RobotDataset, Samples};
pub use dynamics::{DynamicsEval, DynamicsKind, DynamicsModel, DynamicsSettings, FdmTarget};
pub use error::{LearningError, LearningResult};
pub use evaluate::{
    EvalProgress, Replay, Rollout, TrialGate, Unattended, evaluate_policy, evaluate_policy_observed,
    evaluate_policy_on_arm, evaluate_policy_on_bench, replay_on_arm, trial_starts,
};
pub use feasibility::{
    FeasibilityReport, FeasibilitySettings, ResidualNorm, Scoring, SigmaCalibration, TransitionScore,
};
pub use idm_input::IdmInput;
pub use mlp::{Mlp, MlpConfig};
pub use pipeline::{Scorer, score_demonstration, score_demonstrations};
pub use policy::{LabelSource, Method, Policy, PolicyData, PolicyFit, PolicySettings};
pub use presets::{DynamicsPreset, DynamicsPresetName};
pub use study::{StudyConfig, StudyPreset, StudyPresetName, StudyResults, run_study};
pub use train::{
    Checkpoint, EpochControl, EpochReport, Loss, LrSchedule, TrainHistory, TrainSettings, keep_training,
};
pub use weighting::WeightingRule;
