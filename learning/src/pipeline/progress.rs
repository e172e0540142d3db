//! How a pipeline stage tells its caller what it does, and how the caller stops it.

use crate::train::{EpochControl, EpochReport};

/// The caller's side of a running stage. Every method has a default that ignores it, so a
/// caller implements only what it shows. `fraction_done` is the share of the whole call done
/// (0..1) after the event.
pub trait PipelineProgress {
    /// A stage begins (`text` in words for a person).
    fn stage(&mut self, _text: &str, _fraction_done: f32) {}

    /// `done` of `total` robot-motion trajectories are collected.
    fn collected(&mut self, _done: usize, _total: usize, _fraction_done: f32) {}

    /// An epoch of the network `model` ("IDM", "FDM", "P1 FABCO") finished; `Break` stops the
    /// fit after it (the call then returns `LearningError::Cancelled`).
    fn epoch(&mut self, _model: &str, _report: &EpochReport, _fraction_done: f32) -> EpochControl {
        EpochControl::Continue(())
    }

    /// True once the caller wants the call to stop at the next point between steps.
    fn cancelled(&self) -> bool {
        false
    }
}

/// Progress that shows nothing and never cancels.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl PipelineProgress for Silent {}
