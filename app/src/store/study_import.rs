//! `fabco study --write-store`: the synthetic study's participants, sessions and every
//! attempt (frames, steps, feasibility) in the same format the app writes.

use fabco_hw::TrackingStats;
use fabco_learning::StudyResults;

use super::{NewAttempt, NewParticipant, ScoredBy, Store, StoreError, StoreResult, now_unix_s};
use crate::domain::{AttemptStatus, BenchIdentity, StopReason};

/// What an import wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ImportSummary {
    /// Participants created.
    pub participants: usize,
    /// Sessions created.
    pub sessions: usize,
    /// Accepted demonstrations.
    pub accepted: usize,
    /// Rejected attempts.
    pub rejected: usize,
}

impl Store {
    /// Write `results` (every demonstration scored by the store's scoring `scoring_id`, the
    /// study's); participant codes get `code_prefix` in front ("seed0-P1") so several studies
    /// can share a store. One transaction: the study lands whole or not at all.
    pub fn import_study(
        &mut self,
        results: &StudyResults,
        scoring_id: i64,
        code_prefix: &str,
        profiles: &[(String, String)],
        bench: &BenchIdentity,
    ) -> StoreResult<ImportSummary> {
        self.batch(|store| store.write_study(results, scoring_id, code_prefix, profiles, bench))
    }

    fn write_study(
        &mut self,
        results: &StudyResults,
        scoring_id: i64,
        code_prefix: &str,
        profiles: &[(String, String)],
        bench: &BenchIdentity,
    ) -> StoreResult<ImportSummary> {
        let mut summary = ImportSummary::default();
        let mut names: Vec<&str> = Vec::new();
        for d in &results.demonstrations {
            if !names.contains(&d.participant.as_str()) {
                names.push(&d.participant);
            }
        }
        for name in names {
            let code = format!("{code_prefix}{name}");
            if self.participant_by_code(&code)?.is_some() {
                return Err(StoreError::Invalid {
                    what: "participant id".into(),
                    reason: format!("`{code}` is already in the store (use another --seed or store)"),
                });
            }
            let p = self.create_participant(&NewParticipant {
                code,
                name: None,
                notes: format!(
                    "synthetic participant of `fabco study --preset {} --seed {}`",
                    results.preset, results.seed
                ),
                synthetic_profile_toml: profiles.iter().find(|(n, _)| n == name).map(|(_, t)| t.clone()),
            })?;
            summary.participants += 1;
            let mut demos: Vec<_> = results
                .demonstrations
                .iter()
                .filter(|d| d.participant == name)
                .collect();
            demos.sort_by_key(|d| (d.session, d.index));
            for d in demos {
                let condition = d.condition;
                let target = results
                    .demonstrations
                    .iter()
                    .filter(|x| x.participant == name && x.condition == d.condition)
                    .count();
                let fresh = self.session_for(p.id, condition)?.is_none();
                let session = self.open_session(p.id, condition, target.max(1), bench, "fabco study")?;
                summary.sessions += usize::from(fresh);
                for r in &d.rejected {
                    self.save_attempt(&NewAttempt {
                        session_id: session.id,
                        status: AttemptStatus::Rejected,
                        stop_reason: StopReason::SourceEnded,
                        reject_reason: Some(r.reason.clone()),
                        feedback_shown: d.condition.shows_feedback(),
                        recorded_at_unix_s: now_unix_s(),
                        frames: &r.frames,
                        demonstration: None,
                        scored: None,
                        insertion_outcome: None,
                        synthetic_state_json: None,
                        tracking: TrackingStats {
                            frames: r.frames.len(),
                            ..TrackingStats::default()
                        },
                        base_from_mocap: None,
                        habit_tags: None,
                        infeasibility_tags: None,
                    })?;
                    summary.rejected += 1;
                }
                self.save_attempt(&NewAttempt {
                    session_id: session.id,
                    status: AttemptStatus::Accepted,
                    stop_reason: StopReason::SourceEnded,
                    reject_reason: None,
                    feedback_shown: d.condition.shows_feedback(),
                    recorded_at_unix_s: now_unix_s(),
                    frames: &d.frames,
                    demonstration: Some(&d.demonstration),
                    scored: Some(ScoredBy {
                        report: &d.feasibility,
                        scoring_id,
                    }),
                    insertion_outcome: d.insertion_outcome,
                    synthetic_state_json: None,
                    tracking: d.demonstration.stats,
                    base_from_mocap: None,
                    habit_tags: (d.habit_tags.len() == d.demonstration.len())
                        .then_some(d.habit_tags.as_slice()),
                    infeasibility_tags: (d.infeasibility_tags.len() == d.demonstration.len())
                        .then_some(d.infeasibility_tags.as_slice()),
                })?;
                summary.accepted += 1;
            }
        }
        Ok(summary)
    }
}
