//! Sessions: one per participant and condition (with / without feasibility feedback), in the
//! counterbalanced order, with their target number of accepted demonstrations.

use rusqlite::{OptionalExtension, params};

use super::{Store, StoreError, StoreResult, now_unix_s, parse_text};
use crate::domain::{BenchIdentity, BenchKind, Condition};

/// A stored session.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionRow {
    /// Row id.
    pub id: i64,
    /// Participant row id.
    pub participant_id: i64,
    /// Condition.
    pub condition: Condition,
    /// 1 or 2: which of the participant's sessions this is.
    pub order_index: i64,
    /// Accepted demonstrations to collect.
    pub demonstrations_target: usize,
    /// The bench it ran on.
    pub bench: BenchIdentity,
    /// Demonstration source ("synthetic:P1", "teleoperation", ...).
    pub source: String,
    /// Set when the target was reached.
    pub completed: bool,
}

/// How far a session is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SessionProgress {
    /// Accepted demonstrations.
    pub accepted: usize,
    /// Attempts in all (accepted, redone, rejected).
    pub attempts: usize,
    /// The target.
    pub target: usize,
}

impl SessionProgress {
    /// The 1-based number of the next demonstration.
    pub fn next_index(&self) -> usize {
        self.accepted + 1
    }

    /// True when the target is reached.
    pub fn is_done(&self) -> bool {
        self.accepted >= self.target
    }
}

fn row(r: &rusqlite::Row<'_>) -> rusqlite::Result<SessionRow> {
    let target: i64 = r.get("demonstrations_target")?;
    Ok(SessionRow {
        id: r.get("id")?,
        participant_id: r.get("participant_id")?,
        condition: parse_text(r, "condition", Condition::parse)?,
        order_index: r.get("order_index")?,
        demonstrations_target: usize::try_from(target).unwrap_or(0),
        bench: BenchIdentity {
            kind: parse_text(r, "bench", BenchKind::parse)?,
            arm_address: r.get("arm_address")?,
            tracker: r.get("tracker")?,
        },
        source: r.get("source")?,
        completed: r.get::<_, Option<f64>>("completed_at_unix_s")?.is_some(),
    })
}

const COLUMNS: &str = "id, participant_id, condition, order_index, demonstrations_target, bench, arm_address, \
                       tracker, source, completed_at_unix_s";

impl Store {
    /// The participant's session in `condition`, creating it when there is none. An existing
    /// session is resumed as it is (its target and source stay).
    pub fn open_session(
        &mut self,
        participant_id: i64,
        condition: Condition,
        demonstrations_target: usize,
        bench: &BenchIdentity,
        source: &str,
    ) -> StoreResult<SessionRow> {
        if let Some(s) = self.session_for(participant_id, condition)? {
            return Ok(s);
        }
        if demonstrations_target == 0 {
            return Err(StoreError::Invalid {
                what: "demonstrations per condition".into(),
                reason: "must be at least 1".into(),
            });
        }
        let participant = self.participant(participant_id)?;
        let first = Condition::counterbalanced_order(participant.ordinal)[0];
        let other_exists = self.session_for(participant_id, condition.other())?.is_some();
        // The first session opened is number 1 (normally the suggested first condition).
        let order_index = if other_exists { 2 } else { 1 };
        if !other_exists && condition != first {
            log::info!(
                "participant {} starts {} although the counterbalanced order suggests {} first",
                participant.code,
                condition.label(),
                first.label()
            );
        }
        self.conn
            .execute(
                "INSERT INTO sessions (participant_id, condition, order_index, demonstrations_target, bench,
                     arm_address, tracker, source, created_at_unix_s)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)",
                params![
                    participant_id,
                    condition.as_str(),
                    order_index,
                    demonstrations_target as i64,
                    bench.kind.as_str(),
                    bench.arm_address,
                    bench.tracker,
                    source,
                    now_unix_s()
                ],
            )
            .map_err(|e| self.err(e))?;
        self.session(self.conn.last_insert_rowid())
    }

    /// The participant's session in `condition`, if any.
    pub fn session_for(&self, participant_id: i64, condition: Condition) -> StoreResult<Option<SessionRow>> {
        self.conn
            .query_row(
                &format!("SELECT {COLUMNS} FROM sessions WHERE participant_id = ?1 AND condition = ?2"),
                params![participant_id, condition.as_str()],
                row,
            )
            .optional()
            .map_err(|e| self.err(e))
    }

    /// One session.
    pub fn session(&self, id: i64) -> StoreResult<SessionRow> {
        self.conn
            .query_row(
                &format!("SELECT {COLUMNS} FROM sessions WHERE id = ?1"),
                [id],
                row,
            )
            .optional()
            .map_err(|e| self.err(e))?
            .ok_or_else(|| StoreError::NotFound(format!("session {id}")))
    }

    /// Every session, by participant and order.
    pub fn sessions(&self) -> StoreResult<Vec<SessionRow>> {
        let mut stmt = self
            .conn
            .prepare_cached(&format!(
                "SELECT {COLUMNS} FROM sessions ORDER BY participant_id, order_index"
            ))
            .map_err(|e| self.err(e))?;
        stmt.query_map([], row)
            .map_err(|e| self.err(e))?
            .collect::<Result<_, _>>()
            .map_err(|e| self.err(e))
    }

    /// How far a session is.
    pub fn session_progress(&self, session_id: i64) -> StoreResult<SessionProgress> {
        let s = self.session(session_id)?;
        let (accepted, attempts): (i64, i64) = self
            .conn
            .query_row(
                "SELECT count(accepted_index), count(*) FROM demonstrations WHERE session_id = ?1",
                [session_id],
                |r| Ok((r.get(0)?, r.get(1)?)),
            )
            .map_err(|e| self.err(e))?;
        Ok(SessionProgress {
            accepted: usize::try_from(accepted).unwrap_or(0),
            attempts: usize::try_from(attempts).unwrap_or(0),
            target: s.demonstrations_target,
        })
    }
}
