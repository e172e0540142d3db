//! Stage 4: the statistics of the paper's tables: Table I (success with Wilson intervals and
//! failure reasons), feasibility with vs without feedback (Welch's t-test), and the
//! feasibility transition over the demonstrations.

use fabco_hw::sim::ParticipantConfig;

use super::super::results::{DemoRecord, FeasibilityComparison, PolicyRollouts, SuccessCell, TransitionRow};
use crate::stats::{mean_sd, welch_t_test, wilson_interval};

/// Table I: one cell per participant and method.
pub fn table1(policies: &[PolicyRollouts]) -> Vec<SuccessCell> {
    policies
        .iter()
        .map(|pr| {
            let successes = pr.rollouts.iter().filter(|r| r.outcome.is_success()).count();
            let mut failures: Vec<(String, usize)> = Vec::new();
            for r in pr.rollouts.iter().filter(|r| !r.outcome.is_success()) {
                let label = r.outcome.label().to_owned();
                match failures.iter_mut().find(|(l, _)| *l == label) {
                    Some((_, c)) => *c += 1,
                    None => failures.push((label, 1)),
                }
            }
            SuccessCell {
                participant: pr.participant.clone(),
                method: pr.method,
                success: wilson_interval(successes, pr.rollouts.len(), 0.95),
                failures,
            }
        })
        .collect()
}

/// Per participant: per-demonstration mean w with vs without feedback.
pub fn feasibility_comparison(
    participants: &[ParticipantConfig],
    demonstrations: &[DemoRecord],
) -> Vec<FeasibilityComparison> {
    let means = |name: &str, fb: bool| -> Vec<f64> {
        demonstrations
            .iter()
            .filter(|d| d.participant == name && d.feedback == fb)
            .map(|d| d.mean_w)
            .collect()
    };
    participants
        .iter()
        .map(|pc| {
            let a = means(&pc.name, true);
            let b = means(&pc.name, false);
            FeasibilityComparison {
                participant: pc.name.clone(),
                with_feedback: mean_sd(&a),
                without_feedback: mean_sd(&b),
                welch: welch_t_test(&a, &b),
            }
        })
        .collect()
}

/// Mean and variance of w across participants at each demonstration index.
pub fn transition(demonstrations: &[DemoRecord], demonstrations_per_condition: usize) -> Vec<TransitionRow> {
    (1..=demonstrations_per_condition)
        .map(|index| {
            let at = |fb: bool| -> Vec<f64> {
                demonstrations
                    .iter()
                    .filter(|d| d.index == index && d.feedback == fb)
                    .map(|d| d.mean_w)
                    .collect()
            };
            let (mf, sf) = mean_sd(&at(true));
            let (mn, sn) = mean_sd(&at(false));
            TransitionRow {
                index,
                mean_with_feedback: mf,
                var_with_feedback: sf * sf,
                mean_without_feedback: mn,
                var_without_feedback: sn * sn,
            }
        })
        .collect()
}
