//! The study's stages, one file each, in the order `run_study` calls them. Each stage calls
//! the pipeline (`crate::pipeline`) and turns its progress into [`StudyEvent`]s.

pub mod demonstrations;
pub mod dynamics;
pub mod policies;
pub mod statistics;

use super::results::StudyEvent;
use crate::pipeline::PipelineProgress;
use crate::train::{EpochControl, EpochReport};

/// The pipeline's progress as study events; on a real arm, the operator's gate answers the go
/// for random motion.
pub(super) struct StudyProgress<'a, 'g>(
    pub &'a mut dyn FnMut(StudyEvent),
    pub Option<&'a mut (dyn crate::evaluate::TrialGate + 'g)>,
);

impl PipelineProgress for StudyProgress<'_, '_> {
    fn robot_motion_go(&mut self, what: &str) -> Result<(), String> {
        match self.1.as_deref_mut() {
            Some(gate) => gate
                .confirm_robot_motion(what)
                .then_some(())
                .ok_or_else(|| "the operator ended it".to_owned()),
            None => Err("the study was started without an operator's gate".into()),
        }
    }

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
