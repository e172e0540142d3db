//! A participant's demonstrations → the four policies of the paper (FABCO, FABCO w/o
//! weighting, FABCO w/o FB, BCO), each from the demonstrations of its condition, the weighted
//! methods by a [`WeightingRule`] (the paper's: w), the others unweighted. The study and the app's policies job run this loop; what happens to each trained
//! policy (evaluated, saved) is the caller's.

use fabco_hw::Demonstration;

use super::progress::PipelineProgress;
use crate::backend::SelectedBackend;
use crate::data::MinMax;
use crate::error::LearningResult;
use crate::feasibility::FeasibilityReport;
use crate::policy::{LabelSource, Method, Policy, PolicyData, PolicySettings};
use crate::weighting::WeightingRule;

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

/// How a policy set trains: the network and optimiser, how the weighted methods weight their
/// rows, and where the action labels come from.
#[derive(Debug, Clone, Copy)]
pub struct PolicySetSettings<'a> {
    /// Network and training of every policy.
    pub policy: &'a PolicySettings,
    /// The rule of FABCO and FABCO w/o FB (the others are unweighted).
    pub weighting: &'a WeightingRule,
    /// Action labels.
    pub labels: LabelSource,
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
/// policy to `on_trained` as soon as it is trained. The weighted methods weight by `set.weighting` (for
/// [`WeightingRule::WCalibrated`] the reports must be at the calibrated sigma_w already:
/// [`FeasibilityReport::at_sigma_w`]). The epochs of model "`<participant>
/// <method label>`" go to `progress`.
pub fn train_policy_set(
    participants: &[ParticipantDemonstrations<'_>],
    set: &PolicySetSettings<'_>,
    action_norm: &MinMax,
    backend: &SelectedBackend,
    progress: &mut dyn PipelineProgress,
    on_trained: &mut dyn FnMut(TrainedPolicy<'_>) -> LearningResult<()>,
) -> LearningResult<()> {
    let PolicySetSettings {
        policy: settings,
        weighting: rule,
        labels,
    } = *set;
    let all_epochs = (participants.len() * Method::ALL.len() * settings.train.epochs).max(1) as f32;
    let mut epochs_before = 0usize;
    for p in participants {
        for method in Method::ALL {
            let method_rule = if method.weighted() {
                *rule
            } else {
                WeightingRule::Unweighted
            };
            let data =
                PolicyData::from_pairs_weighted(p.for_method(method).iter().copied(), &method_rule, labels)?;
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
