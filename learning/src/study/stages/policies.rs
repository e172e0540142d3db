//! Stage 3: the four policies per participant from that participant's demonstrations, each
//! evaluated on the same seeded trial starts (paired comparisons), on the bench's arm.

use fabco_hw::{BenchConfig, TaskScene};

use super::super::config::StudyConfig;
use super::super::results::{DemoRecord, PolicyRollouts, StudyEvent};
use crate::backend::SelectedBackend;
use crate::error::LearningResult;
use crate::evaluate::{TrialGate, evaluate_policy_on_bench, trial_starts};
use crate::feasibility::FeasibilityModel;
use crate::policy::{Method, Policy, PolicyData};

/// Train and evaluate every method for every participant.
pub fn policies(
    bench: &BenchConfig,
    cfg: &StudyConfig,
    scorer: &FeasibilityModel,
    demonstrations: &[DemoRecord],
    backend: &SelectedBackend,
    mut gate: Option<&mut dyn TrialGate>,
    on_event: &mut dyn FnMut(StudyEvent),
) -> LearningResult<Vec<PolicyRollouts>> {
    let p = &cfg.preset;
    let scene = TaskScene::new(bench);
    let starts = trial_starts(&scene, p.trials, cfg.seed ^ 0x7121);
    let action_norm = scorer.idm().meta.normalization.action.clone();
    let mut policies = Vec::new();
    for pc in &cfg.participants {
        for method in Method::ALL {
            let data = PolicyData::from_pairs(
                demonstrations
                    .iter()
                    .filter(|d| {
                        d.participant == pc.name && d.feedback == method.uses_feedback_demonstrations()
                    })
                    .map(|d| (&d.demonstration, &d.feasibility)),
                method.weighted(),
                cfg.labels,
            )?;
            on_event(StudyEvent::Stage(format!(
                "{}: training {} on {} rows",
                pc.name,
                method.label(),
                data.len()
            )));
            let what = format!("{} {}", pc.name, method.label());
            let policy = Policy::train(&data, method, &p.policy, &action_norm, backend, &mut |r| {
                on_event(StudyEvent::Epoch {
                    what: what.clone(),
                    epoch: r.epoch,
                    epochs: r.epochs,
                });
                crate::train::EpochControl::Continue(())
            })?;
            let rollouts = evaluate_policy_on_bench(
                &policy,
                bench,
                &starts,
                cfg.seed ^ 0xE7A1,
                gate.as_deref_mut(),
                &mut |_| {},
            )?;
            policies.push(PolicyRollouts {
                participant: pc.name.clone(),
                method,
                training_rows: data.len(),
                best_val_loss: policy.meta.history.best_val_loss,
                rollouts,
            });
        }
    }
    Ok(policies)
}
