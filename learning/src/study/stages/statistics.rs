//! Stage 4: the statistics of the study's own tables: Table I (success with Wilson intervals and
//! failure reasons) and the demonstrations' summary. The feasibility with vs without feedback
//! and its transition are the report's (`crate::report`), from the demonstrations' mean w.

use fabco_hw::sim::ParticipantConfig;
use fabco_hw::{OutcomeKind, TaskScene};

use super::super::results::{DemoRecord, DemonstrationSummary, PolicyRollouts, SuccessCell};
use crate::condition::Condition;
use crate::label_quality::near_vial;
use crate::stats::wilson_interval;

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

/// Per participant and condition: insertions, failure outcomes, rows and near-vial rows.
pub fn demonstration_summary(
    scene: &TaskScene,
    participants: &[ParticipantConfig],
    demonstrations: &[DemoRecord],
) -> Vec<DemonstrationSummary> {
    let mut out = Vec::new();
    for pc in participants {
        for condition in Condition::BOTH {
            let demos: Vec<&DemoRecord> = demonstrations
                .iter()
                .filter(|d| d.participant == pc.name && d.condition == condition)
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
                condition,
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
