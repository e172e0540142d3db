//! The weighting experiment on the simulated bench: habits that are infeasible in space or
//! time injected into demonstrations, and how well w finds them. Today: [`detection`] (the
//! AUROC of w against the ground-truth tags per habit and phase, the table the habits' sizes
//! are chosen from). The controlled dose-response design with its arms builds on it.

pub mod detection;

pub use detection::{DetectionRow, DetectionSettings, habit_detection};
