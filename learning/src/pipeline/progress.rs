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

    /// True once the caller wants the call to stop at the next point between steps (for the
    /// robot's random motion: after the trajectory in progress).
    fn cancelled(&self) -> bool {
        false
    }

    /// Whether random motion (`what`, in words) may start on a bench whose arm needs an
    /// operator's go (a real UR5e); `Err` says why not. The default refuses: a caller that cannot
    /// ask a person never moves a real arm.
    fn robot_motion_go(&mut self, _what: &str) -> Result<(), String> {
        Err(
            "this caller cannot ask the operator: collect at the bench with `fabco --bench B.toml collect` \
             (it asks before the arm moves), then train on that file with `fabco train-dynamics --data`"
                .into(),
        )
    }
}

/// Progress that shows nothing and never cancels.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl PipelineProgress for Silent {}
