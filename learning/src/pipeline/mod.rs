//! The method's pipeline, written once: robot motion → split → IDM and FDM → a model-set
//! folder ([`dynamics_set`], [`model_set`]); a participant's demonstrations → the four
//! policies ([`policy_set`]); the paired trial starts every method is evaluated on
//! ([`paired_trials`]); and between them the one place w is computed ([`scoring`]: every w
//! records the model set that made it); the simulated take ([`simulated_take`]: a synthetic
//! participant's take, retried while tracking rejects it). Every stage reports through one [`PipelineProgress`] (stages,
//! collected trajectories, epochs, cancel).
//!
//! The study (`crate::study`), the app's background jobs and the CLI commands call these
//! functions; none of them re-implements a stage.

pub mod dynamics_set;
pub mod model_set;
pub mod paired_trials;
pub mod policy_set;
mod progress;
pub mod scoring;
pub mod simulated_take;

pub use dynamics_set::{
    DynamicsBuild, DynamicsSet, build_dynamics_set, build_dynamics_set_into, cached_dynamics_set,
    collect_robot_motion, robot_motion_words, train_dynamics_pair,
};
pub use model_set::{ModelSetDir, ModelSetManifest, SplitRecord};
pub use paired_trials::PairedTrials;
pub use policy_set::{ParticipantDemonstrations, PolicySetSettings, TrainedPolicy, train_policy_set};
pub use progress::{PipelineProgress, Silent};
pub use scoring::{
    PoseSequence, Rescored, Scorer, score_demonstration, score_demonstrations, score_or_reuse,
};
pub use simulated_take::{MAX_TAKES, RejectedTake, SimulatedTake, simulated_take};
