//! FABCO learning: robot-motion datasets, the inverse and forward dynamics models and their
//! training on burn (wgpu on a GPU, flex on the CPU).
//!
//! This crate knows nothing of windows or the UI.

pub mod backend;
pub mod collect;
pub mod data;
pub mod dynamics;
pub mod error;
pub mod mlp;
pub mod presets;
pub mod train;

pub use backend::{BackendChoice, BackendKind, SelectedBackend};
pub use data::{MinMax, RobotDataset, Samples};
pub use dynamics::{DynamicsEval, DynamicsKind, DynamicsModel, DynamicsSettings, FdmTarget};
pub use error::{LearningError, LearningResult};
pub use mlp::{Mlp, MlpConfig};
pub use presets::DynamicsPreset;
pub use train::{EpochReport, TrainHistory, TrainSettings};
