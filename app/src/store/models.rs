//! Models the store knows: every IDM / FDM (and, later, policy) that scored or was trained
//! from its demonstrations, by file path, content hash and configuration.

use rusqlite::{OptionalExtension, params};

use super::{Store, StoreResult, now_unix_s};

/// Which model (stored and exported as `idm`, `fdm`, `policy`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// Inverse dynamics model.
    Idm,
    /// Forward dynamics model.
    Fdm,
    /// A policy.
    Policy,
}

impl ModelKind {
    /// Every kind.
    pub const ALL: [Self; 3] = [Self::Idm, Self::Fdm, Self::Policy];

    /// Parse a stored name.
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.as_str() == s)
    }

    /// Name in the store.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Idm => "idm",
            Self::Fdm => "fdm",
            Self::Policy => "policy",
        }
    }
}

/// A model to register.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NewModel {
    /// Which.
    pub kind: ModelKind,
    /// Its record file.
    pub path: String,
    /// SHA-256 of the record file, hex.
    pub sha256: String,
    /// Its configuration (the metadata JSON saved beside the record).
    pub config_json: String,
    /// What made it (a command line, or "the app: ...").
    pub made_by: String,
}

/// A registered model.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelRow {
    /// Row id.
    pub id: i64,
    /// Which model.
    pub kind: ModelKind,
    /// Record file.
    pub path: String,
    /// SHA-256, hex.
    pub sha256: String,
    /// What made it.
    pub made_by: String,
}

impl Store {
    /// Register a model, or find it when a model of this kind and hash is already there.
    pub fn register_model(&mut self, m: &NewModel) -> StoreResult<i64> {
        let existing: Option<i64> = self
            .conn
            .query_row(
                "SELECT id FROM models WHERE kind = ?1 AND sha256 = ?2",
                params![m.kind.as_str(), m.sha256],
                |r| r.get(0),
            )
            .optional()
            .map_err(|e| self.err(e))?;
        if let Some(id) = existing {
            return Ok(id);
        }
        self.conn
            .execute(
                "INSERT INTO models (kind, path, sha256, config_json, made_by, created_at_unix_s)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
                params![
                    m.kind.as_str(),
                    m.path,
                    m.sha256,
                    m.config_json,
                    m.made_by,
                    now_unix_s()
                ],
            )
            .map_err(|e| self.err(e))?;
        Ok(self.conn.last_insert_rowid())
    }

    /// Every registered model.
    pub fn models(&self) -> StoreResult<Vec<ModelRow>> {
        let mut stmt = self
            .conn
            .prepare_cached("SELECT id, kind, path, sha256, made_by FROM models ORDER BY id")
            .map_err(|e| self.err(e))?;
        stmt.query_map([], |r| {
            Ok(ModelRow {
                id: r.get("id")?,
                kind: super::parse_text(r, "kind", ModelKind::parse)?,
                path: r.get("path")?,
                sha256: r.get("sha256")?,
                made_by: r.get("made_by")?,
            })
        })
        .map_err(|e| self.err(e))?
        .collect::<Result<_, _>>()
        .map_err(|e| self.err(e))
    }
}
