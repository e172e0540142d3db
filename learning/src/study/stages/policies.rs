//! Stage 3: the four policies per participant from that participant's demonstrations (the
//! pipeline's policy set), each evaluated on the same paired trials, on the bench's arm.

use fabco_hw::BenchConfig;

use super::super::config::StudyConfig;
use super::super::results::{DemoRecord, PolicyRollouts, StudyEvent};
use super::StudyProgress;
use super::dynamics::ScoringModels;
use crate::backend::SelectedBackend;
use crate::condition::Condition;
use crate::error::LearningResult;
use crate::evaluate::TrialGate;
use crate::pipeline::{PairedTrials, ParticipantDemonstrations, PolicySetSettings, train_policy_set};

/// Train and evaluate every method for every participant; the weighted methods by
/// `cfg.weighting` (`calibrated_sigma_w`: the `w-calibrated` rule's sigma_w).
pub fn policies(
    bench: &BenchConfig,
    cfg: &StudyConfig,
    models: &ScoringModels,
    demonstrations: &[DemoRecord],
    backend: &SelectedBackend,
    mut gate: Option<&mut dyn TrialGate>,
    on_event: &mut dyn FnMut(StudyEvent),
) -> LearningResult<Vec<PolicyRollouts>> {
    let (scorer, calibrated_sigma_w) = (&models.scorer, models.calibration.sigma_w);
    let p = &cfg.preset;
    let trials = PairedTrials::new(bench, p.trials, cfg.seed);
    let action_norm = scorer.idm().meta.normalization.action.clone();
    // The policy-init seed varies with the study seed (the preset's seed + the study seed, so
    // seed 0 keeps the preset's), the same for every method of a seed (paired).
    let mut settings = p.policy.clone();
    settings.train.seed = p.policy.train.seed.wrapping_add(cfg.seed);
    cfg.weighting.validate()?;
    let rescored: Vec<crate::feasibility::FeasibilityReport> = if cfg.weighting.needs_calibration() {
        demonstrations
            .iter()
            .map(|d| {
                d.feasibility
                    .at_sigma_w(scorer.settings().sigma_w, calibrated_sigma_w)
            })
            .collect::<LearningResult<_>>()?
    } else {
        Vec::new()
    };
    let report_of = |i: usize| rescored.get(i).unwrap_or(&demonstrations[i].feasibility);
    let participants: Vec<ParticipantDemonstrations<'_>> = cfg
        .participants
        .iter()
        .map(|pc| {
            let of = |condition: Condition| {
                demonstrations
                    .iter()
                    .enumerate()
                    .filter(|(_, d)| d.participant == pc.name && d.condition == condition)
                    .map(|(i, d)| (&d.demonstration, report_of(i)))
                    .collect()
            };
            ParticipantDemonstrations {
                participant: pc.name.clone(),
                with_feedback: of(Condition::WithFeedback),
                without_feedback: of(Condition::WithoutFeedback),
            }
        })
        .collect();
    let mut policies = Vec::new();
    train_policy_set(
        &participants,
        &PolicySetSettings {
            policy: &settings,
            weighting: &cfg.weighting,
            labels: cfg.labels,
        },
        &action_norm,
        backend,
        &mut StudyProgress(on_event, None),
        &mut |t| {
            let rollouts = trials.evaluate(&t.policy, bench, gate.as_deref_mut(), &mut |_| {})?;
            policies.push(PolicyRollouts {
                participant: t.participant.to_owned(),
                method: t.method,
                training_rows: t.training_rows,
                best_val_loss: t.policy.meta.history.best_val_loss,
                rollouts,
            });
            Ok(())
        },
    )?;
    Ok(policies)
}
