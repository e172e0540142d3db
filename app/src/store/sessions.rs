//! Sessions: one per participant and condition (with / without feasibility feedback), in the
//! counterbalanced order, with their target number of accepted demonstrations.

use rusqlite::{OptionalExtension, params};

use super::{Store, StoreError, StoreResult, now_unix_s};

/// The study's two conditions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Condition {
    /// The demonstrator sees the feasibility-coloured path after each demonstration.
    WithFeedback,
    /// The control condition: no feasibility is shown anywhere (it is still stored).
    WithoutFeedback,
}

impl Condition {
    /// Both, in a fixed order.
    pub const BOTH: [Self; 2] = [Self::WithFeedback, Self::WithoutFeedback];

    /// Name in the store.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::WithFeedback => "with_feedback",
            Self::WithoutFeedback => "without_feedback",
        }
    }

    /// Parse a store name.
    pub fn parse(s: &str) -> Option<Self> {
        Self::BOTH.into_iter().find(|c| c.as_str() == s)
    }

    /// Words for people.
    pub fn label(self) -> &'static str {
        match self {
            Self::WithFeedback => "with feedback",
            Self::WithoutFeedback => "without feedback",
        }
    }

    /// True with feedback.
    pub fn shows_feedback(self) -> bool {
        self == Self::WithFeedback
    }

    /// The other condition.
    pub fn other(self) -> Self {
        match self {
            Self::WithFeedback => Self::WithoutFeedback,
            Self::WithoutFeedback => Self::WithFeedback,
        }
    }

    /// The counterbalanced order for the participant created `ordinal`-th (0-based): the
    /// 1st, 3rd, ... start with feedback, the 2nd, 4th, ... without (as `fabco study` does).
    pub fn counterbalanced_order(ordinal: usize) -> [Self; 2] {
        if ordinal.is_multiple_of(2) {
            [Self::WithFeedback, Self::WithoutFeedback]
        } else {
            [Self::WithoutFeedback, Self::WithFeedback]
        }
    }
}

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
    /// Which bench ("simulated", later "real").
    pub bench: String,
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
    let condition: String = r.get(2)?;
    let target: i64 = r.get(4)?;
    Ok(SessionRow {
        id: r.get(0)?,
        participant_id: r.get(1)?,
        condition: Condition::parse(&condition).ok_or_else(|| {
            rusqlite::Error::FromSqlConversionFailure(
                2,
                rusqlite::types::Type::Text,
                format!("unknown condition `{condition}`").into(),
            )
        })?,
        order_index: r.get(3)?,
        demonstrations_target: usize::try_from(target).unwrap_or(0),
        bench: r.get(5)?,
        source: r.get(6)?,
        completed: r.get::<_, Option<f64>>(7)?.is_some(),
    })
}

const COLUMNS: &str =
    "id, participant_id, condition, order_index, demonstrations_target, bench, source, completed_at_unix_s";

impl Store {
    /// The participant's session in `condition`, creating it when there is none. An existing
    /// session is resumed as it is (its target and source stay).
    pub fn open_session(
        &mut self,
        participant_id: i64,
        condition: Condition,
        demonstrations_target: usize,
        bench: &str,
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
                "INSERT INTO sessions (participant_id, condition, order_index, demonstrations_target, bench, source, created_at_unix_s)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
                params![
                    participant_id,
                    condition.as_str(),
                    order_index,
                    demonstrations_target as i64,
                    bench,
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
