//! Participants: a code (the id the experimenter uses), an optional name, notes, and for the
//! simulated bench the synthetic demonstrator that plays them.

use rusqlite::{OptionalExtension, params};

use super::{Store, StoreError, StoreResult, now_unix_s};

/// A participant to create.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct NewParticipant {
    /// The id the experimenter uses ("P1"); unique in the store.
    pub code: String,
    /// Optional name.
    pub name: Option<String>,
    /// Free notes.
    pub notes: String,
    /// The synthetic demonstrator's TOML (simulated bench), if one plays this participant.
    pub synthetic_profile_toml: Option<String>,
}

/// A stored participant.
#[derive(Debug, Clone, PartialEq)]
pub struct ParticipantRow {
    /// Row id.
    pub id: i64,
    /// Code.
    pub code: String,
    /// Name.
    pub name: Option<String>,
    /// Notes.
    pub notes: String,
    /// Synthetic demonstrator, TOML.
    pub synthetic_profile_toml: Option<String>,
    /// Adapted traits of the synthetic demonstrator after the latest demonstration, JSON.
    pub synthetic_state_json: Option<String>,
    /// 0-based position in creation order (decides the counterbalanced order).
    pub ordinal: usize,
}

const COLUMNS: &str = "id, code, name, notes, synthetic_profile_toml, synthetic_state_json";

fn row(r: &rusqlite::Row<'_>) -> rusqlite::Result<ParticipantRow> {
    Ok(ParticipantRow {
        id: r.get("id")?,
        code: r.get("code")?,
        name: r.get("name")?,
        notes: r.get("notes")?,
        synthetic_profile_toml: r.get("synthetic_profile_toml")?,
        synthetic_state_json: r.get("synthetic_state_json")?,
        ordinal: 0,
    })
}

impl Store {
    /// Create a participant; a code already in use is an error.
    pub fn create_participant(&mut self, p: &NewParticipant) -> StoreResult<ParticipantRow> {
        let code = p.code.trim();
        if code.is_empty() {
            return Err(StoreError::Invalid {
                what: "participant id".into(),
                reason: "must not be empty".into(),
            });
        }
        if self.participant_by_code(code)?.is_some() {
            return Err(StoreError::Invalid {
                what: "participant id".into(),
                reason: format!("`{code}` is already in the store"),
            });
        }
        let name = p.name.as_deref().map(str::trim).filter(|n| !n.is_empty());
        self.conn
            .execute(
                "INSERT INTO participants (code, name, notes, synthetic_profile_toml, created_at_unix_s)
                 VALUES (?1, ?2, ?3, ?4, ?5)",
                params![code, name, p.notes, p.synthetic_profile_toml, now_unix_s()],
            )
            .map_err(|e| self.err(e))?;
        let id = self.conn.last_insert_rowid();
        self.participant(id)
    }

    /// Every participant, in creation order.
    pub fn participants(&self) -> StoreResult<Vec<ParticipantRow>> {
        let mut stmt = self
            .conn
            .prepare_cached(&format!("SELECT {COLUMNS} FROM participants ORDER BY id"))
            .map_err(|e| self.err(e))?;
        let mut rows: Vec<ParticipantRow> = stmt
            .query_map([], row)
            .map_err(|e| self.err(e))?
            .collect::<Result<_, _>>()
            .map_err(|e| self.err(e))?;
        for (i, r) in rows.iter_mut().enumerate() {
            r.ordinal = i;
        }
        Ok(rows)
    }

    /// One participant by row id.
    pub fn participant(&self, id: i64) -> StoreResult<ParticipantRow> {
        self.participants()?
            .into_iter()
            .find(|p| p.id == id)
            .ok_or_else(|| StoreError::NotFound(format!("participant {id}")))
    }

    /// One participant by code.
    pub fn participant_by_code(&self, code: &str) -> StoreResult<Option<ParticipantRow>> {
        let found: Option<i64> = self
            .conn
            .query_row(
                "SELECT id FROM participants WHERE code = ?1",
                [code.trim()],
                |r| r.get(0),
            )
            .optional()
            .map_err(|e| self.err(e))?;
        found.map(|id| self.participant(id)).transpose()
    }
}
