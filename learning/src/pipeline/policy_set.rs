//! A participant's demonstrations → the four policies of the paper (FABCO, FABCO w/o
//! weighting, FABCO w/o FB, BCO), each from the demonstrations of its condition, weighted by w
//! or not. The study and the app's policies job run this loop; what happens to each trained
//! policy (evaluated, saved) is the caller's.

use fabco_hw::Demonstration;

use super::progress::PipelineProgress;
use crate::backend::SelectedBackend;
use crate::data::MinMax;
use crate::error::LearningResult;
use crate::feasibility::FeasibilityReport;
use crate::policy::{LabelSource, Method, Policy, PolicyData, PolicySettings};

/// One participant's scored demonstrations, per condition.
#[derive(Debug, Clone, Default)]
pub struct ParticipantDemonstrations<'a> {
    /// The participant's name or code.
    pub participant: String,
    /// Demonstrations made with feasibility feedback, each with its feasibility.
    pub with_feedback: Vec<(&'a Demonstration, &'a FeasibilityReport)>,
    /// Demonstrations made without it.
    pub without_feedback: Vec<(&'a Demonstration, &'a FeasibilityReport)>,
}

impl<'a> ParticipantDemonstrations<'a> {
    /// The demonstrations `method` learns from.
    pub fn for_method(&self, method: Method) -> &[(&'a Demonstration, &'a FeasibilityReport)] {
        if method.uses_feedback_demonstrations() {
            &self.with_feedback
        } else {
            &self.without_feedback
        }
    }
}

/// A policy just trained, handed to the caller.
#[derive(Debug)]
pub struct TrainedPolicy<'s> {
    /// Whose demonstrations.
    pub participant: &'s str,
    /// Which method.
    pub method: Method,
    /// The policy (its best-validation checkpoint).
    pub policy: Policy,
    /// Rows it was trained on.
    pub training_rows: usize,
}

/// Train every method of [`Method::ALL`] for every participant, in that order, handing each
/// policy to `on_trained` as soon as it is trained. The epochs of model "`<participant>
/// <method label>`" go to `progress`.
pub fn train_policy_set(
    participants: &[ParticipantDemonstrations<'_>],
    settings: &PolicySettings,
    labels: LabelSource,
    action_norm: &MinMax,
    backend: &SelectedBackend,
    progress: &mut dyn PipelineProgress,
    on_trained: &mut dyn FnMut(TrainedPolicy<'_>) -> LearningResult<()>,
) -> LearningResult<()> {
    let all_epochs = (participants.len() * Method::ALL.len() * settings.train.epochs).max(1) as f32;
    let mut epochs_before = 0usize;
    for p in participants {
        for method in Method::ALL {
            let data =
                PolicyData::from_pairs(p.for_method(method).iter().copied(), method.weighted(), labels)?;
            progress.stage(
                &format!(
                    "{}: training {} on {} rows",
                    p.participant,
                    method.label(),
                    data.len()
                ),
                epochs_before as f32 / all_epochs,
            );
            let model = format!("{} {}", p.participant, method.label());
            let policy = Policy::train(&data, method, settings, action_norm, backend, &mut |r| {
                progress.epoch(&model, r, (epochs_before + r.epoch) as f32 / all_epochs)
            })?;
            epochs_before += settings.train.epochs;
            on_trained(TrainedPolicy {
                participant: &p.participant,
                method,
                policy,
                training_rows: data.len(),
            })?;
        }
    }
    Ok(())
}
