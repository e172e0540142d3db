//! Scorings: which IDM/FDM pair (by the SHA-256 of its weights and settings, and by the store's
//! model ids), sigma_w and norm made a w. Every scored attempt names its bench scoring (the w
//! the demonstrator was shown, kept per step in `demonstration_steps`); every scoring of a
//! demonstration, the bench's and any later one (a policies job with other models), keeps its
//! per-demonstration summary and per-step w in `demonstration_scores`; a policies or evaluation
//! job names the scoring its policies were trained on.

use fabco_learning::{FeasibilityReport, ResidualNorm, Scoring};
use rusqlite::types::Value;
use rusqlite::{OptionalExtension, params};

use super::{Store, StoreError, StoreResult, now_unix_s};

/// A scoring to register.
#[derive(Debug, Clone, Copy)]
pub struct NewScoring<'a> {
    /// The model set, sigma_w and norm.
    pub scoring: &'a Scoring,
    /// Store id of the IDM.
    pub idm_model_id: Option<i64>,
    /// Store id of the FDM.
    pub fdm_model_id: Option<i64>,
    /// The model-set folder it was read from, when known.
    pub model_dir: Option<&'a str>,
}

/// A registered scoring.
#[derive(Debug, Clone, PartialEq)]
pub struct ScoringRow {
    /// Row id.
    pub id: i64,
    /// The model set (empty digest: not recorded, e.g. scored before schema 7), sigma_w (NaN:
    /// not recorded) and norm.
    pub scoring: Scoring,
    /// Store id of the IDM.
    pub idm_model_id: Option<i64>,
    /// Store id of the FDM.
    pub fdm_model_id: Option<i64>,
    /// The model-set folder, when known.
    pub model_dir: Option<String>,
}

impl ScoringRow {
    /// "scoring 2 (model set 1a2b3c4d5e6f, sigma_w 0.15, l1 norm; IDM 1, FDM 2 of runs/quick)".
    pub fn describe(&self) -> String {
        let ids = match (self.idm_model_id, self.fdm_model_id) {
            (Some(i), Some(f)) => format!("; IDM {i}, FDM {f}"),
            _ => String::new(),
        };
        let dir = self
            .model_dir
            .as_deref()
            .map_or_else(String::new, |d| format!(" of {d}"));
        format!("scoring {} ({}{ids}{dir})", self.id, self.scoring.describe())
    }
}

/// One demonstration's summary under one scoring.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemonstrationScore {
    /// The attempt.
    pub demonstration_id: i64,
    /// Mean w over its valid transitions (`None`: none valid).
    pub mean_w: Option<f64>,
    /// Share of valid transitions below w = 0.5.
    pub share_below_half: Option<f64>,
}

fn real(x: f64) -> Value {
    if x.is_finite() {
        Value::Real(x)
    } else {
        Value::Null
    }
}

/// Insert one demonstration's scores under `scoring_id` (nothing when that scoring of it is
/// already there: the same scoring gives the same numbers).
pub(crate) fn insert_scores(
    conn: &rusqlite::Connection,
    demonstration_id: i64,
    scoring_id: i64,
    report: &FeasibilityReport,
) -> rusqlite::Result<()> {
    let step_w: Vec<Option<f64>> = report
        .pose_w
        .iter()
        .map(|w| w.is_finite().then_some(*w))
        .collect();
    conn.prepare_cached(
        "INSERT OR IGNORE INTO demonstration_scores
         (demonstration_id, scoring_id, mean_w, share_below_half, step_w_json)
         VALUES (?1, ?2, ?3, ?4, ?5)",
    )?
    .execute(params![
        demonstration_id,
        scoring_id,
        real(report.mean_w()),
        real(report.share_below_half()),
        serde_json::to_string(&step_w).unwrap_or_else(|_| "[]".into()),
    ])?;
    Ok(())
}

impl Store {
    /// Register a scoring, or find the one already there (a recorded model set by its digest,
    /// sigma_w and norm; an unrecorded one by its model ids, sigma_w and norm).
    pub fn register_scoring(&mut self, s: &NewScoring<'_>) -> StoreResult<i64> {
        let sc = s.scoring;
        let sigma = real(sc.sigma_w);
        let existing: Option<i64> = if sc.is_recorded() {
            self.conn.query_row(
                "SELECT id FROM scorings WHERE model_set_sha256 = ?1 AND sigma_w IS ?2 AND residual_norm = ?3",
                params![sc.model_set_sha256, sigma, sc.norm.as_str()],
                |r| r.get(0),
            )
        } else {
            self.conn.query_row(
                "SELECT id FROM scorings WHERE model_set_sha256 IS NULL AND idm_model_id IS ?1
                 AND fdm_model_id IS ?2 AND sigma_w IS ?3 AND residual_norm = ?4",
                params![s.idm_model_id, s.fdm_model_id, sigma, sc.norm.as_str()],
                |r| r.get(0),
            )
        }
        .optional()
        .map_err(|e| self.err(e))?;
        if let Some(id) = existing {
            return Ok(id);
        }
        self.conn
            .execute(
                "INSERT INTO scorings (model_set_sha256, idm_model_id, fdm_model_id, sigma_w, residual_norm,
                     model_dir, created_at_unix_s)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
                params![
                    sc.is_recorded().then_some(&sc.model_set_sha256),
                    s.idm_model_id,
                    s.fdm_model_id,
                    sigma,
                    sc.norm.as_str(),
                    s.model_dir,
                    now_unix_s()
                ],
            )
            .map_err(|e| self.err(e))?;
        Ok(self.conn.last_insert_rowid())
    }

    /// Every scoring, by id.
    pub fn scorings(&self) -> StoreResult<Vec<ScoringRow>> {
        let mut stmt = self
            .conn
            .prepare_cached(
                "SELECT id, model_set_sha256, idm_model_id, fdm_model_id, sigma_w, residual_norm, model_dir
                 FROM scorings ORDER BY id",
            )
            .map_err(|e| self.err(e))?;
        stmt.query_map([], |r| {
            Ok(ScoringRow {
                id: r.get("id")?,
                scoring: Scoring {
                    model_set_sha256: r
                        .get::<_, Option<String>>("model_set_sha256")?
                        .unwrap_or_default(),
                    sigma_w: r.get::<_, Option<f64>>("sigma_w")?.unwrap_or(f64::NAN),
                    norm: super::parse_text(r, "residual_norm", parse_norm)?,
                },
                idm_model_id: r.get("idm_model_id")?,
                fdm_model_id: r.get("fdm_model_id")?,
                model_dir: r.get("model_dir")?,
            })
        })
        .map_err(|e| self.err(e))?
        .collect::<Result<_, _>>()
        .map_err(|e| self.err(e))
    }

    /// One scoring.
    pub fn scoring(&self, id: i64) -> StoreResult<ScoringRow> {
        self.scorings()?
            .into_iter()
            .find(|s| s.id == id)
            .ok_or_else(|| StoreError::NotFound(format!("scoring {id}")))
    }

    /// Record the scores of many demonstrations under `scoring_id`, in one transaction (or in
    /// the batch's, inside [`Store::batch`]); a demonstration already scored by it keeps its row.
    pub fn record_scores(
        &mut self,
        scoring_id: i64,
        scores: &[(i64, &FeasibilityReport)],
    ) -> StoreResult<()> {
        let path = self.path.display().to_string();
        let map = |e| super::classify(&path, e);
        let inside_batch = !self.conn.is_autocommit();
        if !inside_batch {
            self.conn.execute_batch("BEGIN IMMEDIATE").map_err(map)?;
        }
        let result = scores
            .iter()
            .try_for_each(|(id, report)| insert_scores(&self.conn, *id, scoring_id, report));
        match (result, inside_batch) {
            (Ok(()), true) => Ok(()),
            (Ok(()), false) => self.conn.execute_batch("COMMIT").map_err(map),
            (Err(e), batch) => {
                if !batch {
                    let _ = self.conn.execute_batch("ROLLBACK");
                }
                Err(map(e))
            }
        }
    }

    /// Every demonstration's summary under `scoring_id`, by demonstration id.
    pub fn demonstration_scores(&self, scoring_id: i64) -> StoreResult<Vec<DemonstrationScore>> {
        let mut stmt = self
            .conn
            .prepare_cached(
                "SELECT demonstration_id, mean_w, share_below_half FROM demonstration_scores
                 WHERE scoring_id = ?1 ORDER BY demonstration_id",
            )
            .map_err(|e| self.err(e))?;
        stmt.query_map([scoring_id], |r| {
            Ok(DemonstrationScore {
                demonstration_id: r.get("demonstration_id")?,
                mean_w: r.get("mean_w")?,
                share_below_half: r.get("share_below_half")?,
            })
        })
        .map_err(|e| self.err(e))?
        .collect::<Result<_, _>>()
        .map_err(|e| self.err(e))
    }

    /// Say which scoring the policies of `job` were trained on (a policies job, or an evaluation
    /// job of such policies).
    pub fn set_job_scoring(&mut self, job: i64, scoring_id: i64) -> StoreResult<()> {
        let n = self
            .conn
            .execute(
                "UPDATE training_jobs SET scoring_id = ?2 WHERE id = ?1",
                params![job, scoring_id],
            )
            .map_err(|e| self.err(e))?;
        if n == 0 {
            return Err(StoreError::NotFound(format!("training job {job}")));
        }
        Ok(())
    }

    /// The scoring the policies of `job` were trained on (`None`: not recorded).
    pub fn job_scoring(&self, job: i64) -> StoreResult<Option<i64>> {
        self.conn
            .query_row("SELECT scoring_id FROM training_jobs WHERE id = ?1", [job], |r| {
                r.get(0)
            })
            .optional()
            .map_err(|e| self.err(e))
            .map(Option::flatten)
    }
}

/// A residual norm's id.
pub(crate) fn parse_norm(s: &str) -> Option<ResidualNorm> {
    s.parse().ok()
}
