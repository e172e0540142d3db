//! The study's stages, one file each, in the order `run_study` calls them. Each stage calls
//! the pipeline (`crate::pipeline`) and turns its progress into [`StudyEvent`]s.

pub mod demonstrations;
pub mod dynamics;
pub mod policies;
pub mod statistics;

use super::results::StudyEvent;
use crate::pipeline::PipelineProgress;
use crate::train::{EpochControl, EpochReport};

/// The pipeline's progress as study events.
pub(super) struct StudyProgress<'a>(pub &'a mut dyn FnMut(StudyEvent));

impl PipelineProgress for StudyProgress<'_> {
    fn stage(&mut self, text: &str, _fraction_done: f32) {
        (self.0)(StudyEvent::Stage(text.to_owned()));
    }

    fn epoch(&mut self, model: &str, report: &EpochReport, _fraction_done: f32) -> EpochControl {
        (self.0)(StudyEvent::Epoch {
            what: model.to_owned(),
            epoch: report.epoch,
            epochs: report.epochs,
        });
        EpochControl::Continue(())
    }
}
