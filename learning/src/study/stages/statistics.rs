//! Stage 4: the statistics of the paper's tables: Table I (success with Wilson intervals and
//! failure reasons), feasibility with vs without feedback (Welch's t-test), and the
//! feasibility transition over the demonstrations.

use fabco_hw::sim::ParticipantConfig;
use fabco_hw::{OutcomeKind, TaskScene};

use super::super::results::{
    DemoRecord, DemonstrationSummary, FeasibilityComparison, PolicyRollouts, SuccessCell, TransitionRow,
};
use crate::label_quality::near_vial;
use crate::stats::{mean_sd, welch_t_test, wilson_interval};

/// How often each label occurs, in order of first appearance.
fn count_labels<'a>(labels: impl Iterator<Item = &'a str>) -> Vec<(String, usize)> {
    let mut counts: Vec<(String, usize)> = Vec::new();
    for label in labels {
        match counts.iter_mut().find(|(l, _)| l == label) {
            Some((_, c)) => *c += 1,
            None => counts.push((label.to_owned(), 1)),
        }
    }
    counts
}

/// Table I: one cell per participant and method.
pub fn table1(policies: &[PolicyRollouts]) -> Vec<SuccessCell> {
    policies
        .iter()
        .map(|pr| {
            let successes = pr.rollouts.iter().filter(|r| r.outcome.is_success()).count();
            let failures = count_labels(
                pr.rollouts
                    .iter()
                    .filter(|r| !r.outcome.is_success())
                    .map(|r| r.outcome.label()),
            );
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

/// Per participant and condition: insertions, failure outcomes, rows and near-vial rows.
pub fn demonstration_summary(
    scene: &TaskScene,
    participants: &[ParticipantConfig],
    demonstrations: &[DemoRecord],
) -> Vec<DemonstrationSummary> {
    let mut out = Vec::new();
    for pc in participants {
        for feedback in [true, false] {
            let demos: Vec<&DemoRecord> = demonstrations
                .iter()
                .filter(|d| d.participant == pc.name && d.feedback == feedback)
                .collect();
            let n = demos.len();
            let failures = count_labels(
                demos
                    .iter()
                    .filter(|d| !d.insertion_outcome.is_some_and(OutcomeKind::is_success))
                    .map(|d| {
                        d.insertion_outcome
                            .map_or("never_reached_rim", OutcomeKind::as_str)
                    }),
            );
            let per_demo = |f: &dyn Fn(&DemoRecord) -> usize| {
                if n == 0 {
                    f64::NAN
                } else {
                    demos.iter().map(|d| f(d) as f64).sum::<f64>() / n as f64
                }
            };
            let near = |d: &DemoRecord| {
                d.demonstration
                    .pipette
                    .iter()
                    .filter(|p| near_vial(scene, p))
                    .count()
            };
            out.push(DemonstrationSummary {
                participant: pc.name.clone(),
                feedback,
                demonstrations: n,
                inserted: demos
                    .iter()
                    .filter(|d| d.insertion_outcome.is_some_and(OutcomeKind::is_success))
                    .count(),
                failures,
                mean_rows: per_demo(&|d| d.demonstration.len()),
                mean_near_vial_rows: per_demo(&near),
                rejected_attempts: demos.iter().map(|d| d.rejected_attempts).sum(),
            });
        }
    }
    out
}
