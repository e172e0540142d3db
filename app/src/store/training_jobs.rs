//! Training jobs the app ran: what was asked (settings as JSON), on which backend, every
//! epoch's losses committed as the epoch finished, how the job ended and where its models are;
//! the rollouts of an evaluation job, committed per policy.
//! A job still `running` when the app starts again was cut off (closed or killed): it is
//! marked `interrupted`, and its models never reached their folder (see `training`).

use fabco_learning::{EpochReport, Method, Rollout};
use rusqlite::params;

use super::{Store, StoreError, StoreResult, now_unix_s};

/// What a job trains.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JobKind {
    /// Robot-motion collection and the IDM / FDM.
    Dynamics,
    /// The four policies of one or more participants.
    Policies,
    /// Rollouts of trained policies on the bench.
    Evaluation,
}

impl JobKind {
    /// Name in the store.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Dynamics => "dynamics",
            Self::Policies => "policies",
            Self::Evaluation => "evaluation",
        }
    }

    fn parse(s: &str) -> Option<Self> {
        [Self::Dynamics, Self::Policies, Self::Evaluation]
            .into_iter()
            .find(|k| k.as_str() == s)
    }
}

/// How a job stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JobState {
    /// Still training (or cut off, until the app next starts).
    Running,
    /// Done; its models are in `model_dir`.
    Finished,
    /// Stopped by the experimenter; the models from before stay in use.
    Cancelled,
    /// Ended by an error (the message says which).
    Failed,
    /// Found still running when the app started: the app was closed or killed.
    Interrupted,
}

impl JobState {
    /// Name in the store.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Running => "running",
            Self::Finished => "finished",
            Self::Cancelled => "cancelled",
            Self::Failed => "failed",
            Self::Interrupted => "interrupted",
        }
    }

    fn parse(s: &str) -> Option<Self> {
        [
            Self::Running,
            Self::Finished,
            Self::Cancelled,
            Self::Failed,
            Self::Interrupted,
        ]
        .into_iter()
        .find(|k| k.as_str() == s)
    }
}

/// A job as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingJobRow {
    /// Row id.
    pub id: i64,
    /// What it trains.
    pub kind: JobKind,
    /// Its settings (JSON, as the job was started).
    pub settings_json: String,
    /// The backend that trained.
    pub backend: String,
    /// How it stands.
    pub state: JobState,
    /// When it started.
    pub started_at_unix_s: f64,
    /// When it ended.
    pub ended_at_unix_s: Option<f64>,
    /// The reason of a failure or cancel.
    pub message: Option<String>,
    /// Where its models are, once complete.
    pub model_dir: Option<String>,
}

/// One epoch of one network of a job.
#[derive(Debug, Clone, PartialEq)]
pub struct EpochRow {
    /// Which network ("IDM", "FDM", a policy's name).
    pub model: String,
    /// 1-based epoch.
    pub epoch: usize,
    /// Of how many.
    pub epochs: usize,
    /// Mean training loss.
    pub train_loss: f64,
    /// Validation loss.
    pub val_loss: f64,
    /// The best validation so far (the kept checkpoint).
    pub is_best: bool,
    /// Seconds since the job started.
    pub elapsed_s: f64,
}

impl EpochRow {
    /// The epoch as the training loop reported it.
    pub fn report(&self) -> EpochReport {
        EpochReport {
            epoch: self.epoch,
            epochs: self.epochs,
            train_loss: self.train_loss,
            val_loss: self.val_loss,
            is_best: self.is_best,
        }
    }
}

fn finite(what: &str, v: f64) -> StoreResult<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(StoreError::Invalid {
            what: what.into(),
            reason: format!("{v} is not a finite number"),
        })
    }
}

impl Store {
    /// Record a job that starts now; returns its id.
    pub fn create_training_job(
        &mut self,
        kind: JobKind,
        settings_json: &str,
        backend: &str,
    ) -> StoreResult<i64> {
        serde_json::from_str::<serde_json::Value>(settings_json).map_err(|e| StoreError::Invalid {
            what: "training job settings".into(),
            reason: format!("not JSON: {e}"),
        })?;
        self.conn
            .execute(
                "INSERT INTO training_jobs (kind, settings_json, backend, state, started_at_unix_s)
                 VALUES (?1, ?2, ?3, 'running', ?4)",
                params![kind.as_str(), settings_json, backend, now_unix_s()],
            )
            .map_err(|e| self.err(e))?;
        Ok(self.conn.last_insert_rowid())
    }

    /// Commit one finished epoch of `job`.
    pub fn record_epoch(&mut self, job: i64, e: &EpochRow) -> StoreResult<()> {
        finite("training loss", e.train_loss)?;
        finite("validation loss", e.val_loss)?;
        if e.epoch == 0 || e.epoch > e.epochs {
            return Err(StoreError::Invalid {
                what: "epoch".into(),
                reason: format!("epoch {} of {}", e.epoch, e.epochs),
            });
        }
        self.conn
            .execute(
                "INSERT INTO training_epochs
                 (job_id, model, epoch, epochs, train_loss, val_loss, is_best, elapsed_s)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
                params![
                    job,
                    e.model,
                    e.epoch as i64,
                    e.epochs as i64,
                    e.train_loss,
                    e.val_loss,
                    i64::from(e.is_best),
                    e.elapsed_s
                ],
            )
            .map_err(|e| self.err(e))?;
        Ok(())
    }

    /// End a running job. `model_dir` only for a finished one.
    pub fn end_training_job(
        &mut self,
        job: i64,
        state: JobState,
        message: Option<&str>,
        model_dir: Option<&str>,
    ) -> StoreResult<()> {
        if state == JobState::Running || (model_dir.is_some() != (state == JobState::Finished)) {
            return Err(StoreError::Invalid {
                what: "training job end".into(),
                reason: format!("state {} with model folder {model_dir:?}", state.as_str()),
            });
        }
        let n = self
            .conn
            .execute(
                "UPDATE training_jobs SET state = ?2, message = ?3, model_dir = ?4, ended_at_unix_s = ?5
                 WHERE id = ?1 AND state = 'running'",
                params![job, state.as_str(), message, model_dir, now_unix_s()],
            )
            .map_err(|e| self.err(e))?;
        if n == 0 {
            return Err(StoreError::NotFound(format!("running training job {job}")));
        }
        Ok(())
    }

    /// Mark every job still `running` as `interrupted` (call once when the app starts, before
    /// it starts a job of its own); returns how many there were.
    pub fn mark_interrupted_jobs(&mut self) -> StoreResult<usize> {
        self.conn
            .execute(
                "UPDATE training_jobs SET state = 'interrupted',
                 message = 'the app was closed or killed during the job', ended_at_unix_s = ?1
                 WHERE state = 'running'",
                params![now_unix_s()],
            )
            .map_err(|e| self.err(e))
    }

    /// Every job, newest first.
    pub fn training_jobs(&self) -> StoreResult<Vec<TrainingJobRow>> {
        self.jobs_where("1 = 1", params![])
    }

    /// One job.
    pub fn training_job(&self, id: i64) -> StoreResult<TrainingJobRow> {
        self.jobs_where("id = ?1", params![id])?
            .pop()
            .ok_or_else(|| StoreError::NotFound(format!("training job {id}")))
    }

    fn jobs_where(&self, filter: &str, args: &[&dyn rusqlite::ToSql]) -> StoreResult<Vec<TrainingJobRow>> {
        let mut stmt = self
            .conn
            .prepare_cached(&format!(
                "SELECT id, kind, settings_json, backend, state, started_at_unix_s, ended_at_unix_s,
                        message, model_dir
                 FROM training_jobs WHERE {filter} ORDER BY id DESC"
            ))
            .map_err(|e| self.err(e))?;
        let raw: Vec<(TrainingJobRow, String, String)> = stmt
            .query_map(args, |r| {
                Ok((
                    TrainingJobRow {
                        id: r.get("id")?,
                        kind: JobKind::Dynamics,
                        settings_json: r.get("settings_json")?,
                        backend: r.get("backend")?,
                        state: JobState::Running,
                        started_at_unix_s: r.get("started_at_unix_s")?,
                        ended_at_unix_s: r.get("ended_at_unix_s")?,
                        message: r.get("message")?,
                        model_dir: r.get("model_dir")?,
                    },
                    r.get::<_, String>("kind")?,
                    r.get::<_, String>("state")?,
                ))
            })
            .map_err(|e| self.err(e))?
            .collect::<Result<_, _>>()
            .map_err(|e| self.err(e))?;
        raw.into_iter()
            .map(|(mut row, kind, state)| {
                let bad = |what: &str, v: &str| StoreError::Invalid {
                    what: format!("training job {}", row.id),
                    reason: format!("unknown {what} `{v}`"),
                };
                row.kind = JobKind::parse(&kind).ok_or_else(|| bad("kind", &kind))?;
                row.state = JobState::parse(&state).ok_or_else(|| bad("state", &state))?;
                Ok(row)
            })
            .collect()
    }

    /// Every recorded epoch of `job`, by network and epoch.
    pub fn training_epochs(&self, job: i64) -> StoreResult<Vec<EpochRow>> {
        let mut stmt = self
            .conn
            .prepare_cached(
                "SELECT model, epoch, epochs, train_loss, val_loss, is_best, elapsed_s
                 FROM training_epochs WHERE job_id = ?1 ORDER BY elapsed_s, model, epoch",
            )
            .map_err(|e| self.err(e))?;
        stmt.query_map(params![job], |r| {
            Ok(EpochRow {
                model: r.get("model")?,
                epoch: r.get::<_, i64>("epoch")? as usize,
                epochs: r.get::<_, i64>("epochs")? as usize,
                train_loss: r.get("train_loss")?,
                val_loss: r.get("val_loss")?,
                is_best: r.get::<_, i64>("is_best")? != 0,
                elapsed_s: r.get("elapsed_s")?,
            })
        })
        .map_err(|e| self.err(e))?
        .collect::<Result<_, _>>()
        .map_err(|e| self.err(e))
    }

    /// Commit the rollouts of one policy of an evaluation job (one transaction).
    pub fn record_rollouts(
        &mut self,
        job: i64,
        participant: &str,
        method: Method,
        rollouts: &[Rollout],
    ) -> StoreResult<()> {
        let path = self.path.display().to_string();
        let tx = self.conn.transaction().map_err(|e| super::classify(&path, e))?;
        for r in rollouts {
            let json = serde_json::to_string(r).map_err(|e| StoreError::Invalid {
                what: "rollout".into(),
                reason: e.to_string(),
            })?;
            tx.execute(
                "INSERT INTO rollouts (job_id, participant, method, trial, outcome, rollout_json)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
                params![
                    job,
                    participant,
                    method.slug(),
                    r.trial as i64,
                    r.outcome.label(),
                    json
                ],
            )
            .map_err(|e| super::classify(&path, e))?;
        }
        tx.commit().map_err(|e| super::classify(&path, e))
    }

    /// Every rollout of evaluation `job`: (participant, method, rollout), by participant,
    /// method and trial.
    pub fn rollouts(&self, job: i64) -> StoreResult<Vec<(String, Method, Rollout)>> {
        let mut stmt = self
            .conn
            .prepare_cached(
                "SELECT participant, method, rollout_json FROM rollouts WHERE job_id = ?1
                 ORDER BY participant, method, trial",
            )
            .map_err(|e| self.err(e))?;
        let raw: Vec<(String, String, String)> = stmt
            .query_map(params![job], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)))
            .map_err(|e| self.err(e))?
            .collect::<Result<_, _>>()
            .map_err(|e| self.err(e))?;
        raw.into_iter()
            .map(|(participant, slug, json)| {
                let bad = |reason: String| StoreError::Invalid {
                    what: format!("rollout of {participant} {slug} in job {job}"),
                    reason,
                };
                let method = Method::ALL
                    .into_iter()
                    .find(|m| m.slug() == slug)
                    .ok_or_else(|| bad(format!("unknown method `{slug}`")))?;
                let rollout = serde_json::from_str(&json).map_err(|e| bad(e.to_string()))?;
                Ok((participant, method, rollout))
            })
            .collect()
    }
}
