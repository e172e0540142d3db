//! Experiments on the simulated bench that test the method's claims: [`detection`] (how well w
//! finds habits injected into demonstrations: the AUROC of w against the ground-truth tags per
//! habit and phase, the table the habits' sizes are chosen from) and [`weighting`] (the
//! controlled dose-response experiment of the weighting, with oracle and shuffled controls).
//! Both take their demonstrations with the pipeline's `simulated_take`, as the study does.

pub mod detection;
pub mod weighting;

pub use detection::{DetectionRow, DetectionSettings, TagDetection, TagScores, habit_detection};
