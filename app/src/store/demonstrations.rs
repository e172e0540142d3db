//! Demonstration attempts: every attempt is stored (accepted, redone or rejected by the
//! tracking checks) with its raw tracker frames, its resampled steps and the feasibility of
//! each step, in one transaction.

use fabco_hw::sim::HabitKind;
use fabco_hw::{Demonstration, InfeasibilityKind, TrackerFrame, TrackingStats};
use fabco_learning::{FeasibilityReport, ResidualNorm, Scoring};
use rusqlite::types::Value;
use rusqlite::{OptionalExtension, params, params_from_iter};

use super::schema::{POSE6_COLUMNS, POSE7_COLUMNS, RESIDUAL_COLUMNS, TWIST_COLUMNS};
use super::{Store, StoreError, StoreResult, now_unix_s, parse_optional_text, parse_text};
use crate::domain::{AttemptStatus, Condition, OutcomeKind, StopReason, parse_insertion_outcome};

/// The feasibility that scored an attempt.
#[derive(Debug, Clone, Copy)]
pub struct ScoredBy<'a> {
    /// The report (per transition and per pose).
    pub report: &'a FeasibilityReport,
    /// The store's scoring that made it ([`Store::register_scoring`]): the models, sigma_w and
    /// norm.
    pub scoring_id: i64,
}

/// One attempt to store.
#[derive(Debug, Clone)]
pub struct NewAttempt<'a> {
    /// The session.
    pub session_id: i64,
    /// What became of it.
    pub status: AttemptStatus,
    /// Why recording stopped.
    pub stop_reason: StopReason,
    /// For [`AttemptStatus::Rejected`]: what tracking lost.
    pub reject_reason: Option<String>,
    /// Whether the demonstrator was shown feasibility.
    pub feedback_shown: bool,
    /// When recording stopped.
    pub recorded_at_unix_s: f64,
    /// Every raw frame of the tracker.
    pub frames: &'a [TrackerFrame],
    /// The resampled demonstration (absent when tracking rejected it).
    pub demonstration: Option<&'a Demonstration>,
    /// Its feasibility (absent when rejected).
    pub scored: Option<ScoredBy<'a>>,
    /// The insertion monitor's verdict on the demonstration (`None`: it never decided).
    pub insertion_outcome: Option<OutcomeKind>,
    /// The synthetic demonstrator's traits after this attempt (saved with it).
    pub synthetic_state_json: Option<String>,
    /// Tracking statistics (also for rejected takes).
    pub tracking: TrackingStats,
    /// The motion-capture frame → robot base transform that mapped the poses (real tracker).
    pub base_from_mocap: Option<fabco_hw::calibration::BaseFromMocap>,
    /// The ground-truth tag of every resampled step (a synthetic demonstrator's injected
    /// habit), when known; as many as the demonstration's steps.
    pub habit_tags: Option<&'a [Option<HabitKind>]>,
    /// The infeasibility tag of every resampled step (the limit the transition leaving it
    /// breaks, [`fabco_hw::ArmLimits::tag_poses`]), when judged; as many as the steps.
    pub infeasibility_tags: Option<&'a [Option<InfeasibilityKind>]>,
}

/// The scoring columns of a demonstration row: scoring id, IDM and FDM model ids, sigma_w, norm.
type ScoringColumns = (i64, Option<i64>, Option<i64>, Option<f64>, String);

/// What a step judged feasible stores as its infeasibility (NULL: not judged).
const FEASIBLE: &str = "feasible";

/// A stored attempt (without its frames and steps).
#[derive(Debug, Clone, PartialEq)]
pub struct DemonstrationRow {
    /// Row id.
    pub id: i64,
    /// Session.
    pub session_id: i64,
    /// 1-based attempt number in the session.
    pub attempt: i64,
    /// 1-based index among the accepted ones.
    pub accepted_index: Option<i64>,
    /// Status.
    pub status: AttemptStatus,
    /// Why recording stopped.
    pub stop_reason: StopReason,
    /// Tracking's reason for a rejection.
    pub reject_reason: Option<String>,
    /// Whether feasibility was shown.
    pub feedback_shown: bool,
    /// Mean w over the valid transitions.
    pub mean_w: Option<f64>,
    /// Share of valid transitions with w < 0.5.
    pub share_below_half: Option<f64>,
    /// IDM that scored it.
    pub idm_model_id: Option<i64>,
    /// FDM that scored it.
    pub fdm_model_id: Option<i64>,
    /// Raw frames stored.
    pub frames: usize,
    /// Resampled steps stored.
    pub steps: usize,
    /// The transform from Motive's frame that mapped its poses (real motion capture only).
    pub base_from_mocap: Option<fabco_hw::calibration::BaseFromMocap>,
    /// Control period of the resampled steps, s (absent when tracking rejected it).
    pub control_period_s: Option<f64>,
    /// sigma_w of the feasibility that scored it.
    pub sigma_w: Option<f64>,
    /// Residual norm of that feasibility.
    pub residual_norm: Option<ResidualNorm>,
    /// The scoring of the w stored with its steps (the bench's: what the demonstrator was
    /// shown); `None` when not scored.
    pub scoring_id: Option<i64>,
    /// The insertion monitor's verdict (`None`: it never decided, or it was not recorded).
    pub insertion_outcome: Option<OutcomeKind>,
}

/// One resampled step as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRow {
    /// Time since the first frame, s.
    pub time_s: f64,
    /// Interface pose (m, rad).
    pub interface: [f64; 6],
    /// Pipette-tip pose (m, rad).
    pub pipette: [f64; 6],
    /// Finger opening, m.
    pub gripper_opening_m: f64,
    /// Tracked.
    pub tracked: bool,
    /// Feasibility of the step.
    pub w: Option<f64>,
    /// Whether w is valid.
    pub valid: Option<bool>,
    /// Per-axis residual.
    pub residual: Option<[f64; 6]>,
    /// The IDM's action of the transition leaving the step.
    pub idm_action: Option<[f64; 6]>,
    /// The habit that changed the step (synthetic demonstrators only; `None`: clean or not known).
    pub habit: Option<HabitKind>,
    /// The limit the transition leaving the step breaks (`None`: feasible or not judged).
    pub infeasibility: Option<InfeasibilityKind>,
    /// The step was judged against the arm's limits when stored (stored `feasible` or a limit).
    pub infeasibility_judged: bool,
}

/// An attempt with its steps, loaded back.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredDemonstration {
    /// Its row.
    pub row: DemonstrationRow,
    /// Its steps.
    pub steps: Vec<StepRow>,
}

impl StoredDemonstration {
    /// The bench scoring stored with the steps, as a report of `scoring` (the scoring row the
    /// attempt names); `None` when the attempt was not scored or a step lacks its numbers.
    pub fn stored_report(&self, scoring: &Scoring) -> Option<FeasibilityReport> {
        let n = self.steps.len().checked_sub(1).filter(|n| *n > 0)?;
        let mut r = FeasibilityReport {
            transition_w: Vec::with_capacity(n),
            residual: Vec::with_capacity(n),
            idm_actions: Vec::with_capacity(n),
            valid: Vec::with_capacity(n),
            pose_w: Vec::with_capacity(n + 1),
            scoring: scoring.clone(),
        };
        for (t, s) in self.steps.iter().enumerate() {
            r.pose_w.push(s.w?);
            if t < n {
                r.transition_w.push(s.w?);
                r.valid.push(s.valid?);
                r.residual.push(s.residual?);
                r.idm_actions.push(s.idm_action?);
            }
        }
        Some(r)
    }
}

fn finite_or_null(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

fn column_list(prefix: &str, cols: &[&str]) -> Vec<String> {
    cols.iter().map(|c| format!("{prefix}_{c}")).collect()
}

fn insert_sql(table: &str, cols: &[String]) -> String {
    let marks = (1..=cols.len())
        .map(|i| format!("?{i}"))
        .collect::<Vec<_>>()
        .join(", ");
    format!("INSERT INTO {table} ({}) VALUES ({marks})", cols.join(", "))
}

fn frame_columns() -> Vec<String> {
    let mut c = vec![
        "demonstration_id".to_owned(),
        "frame_index".into(),
        "time_s".into(),
    ];
    c.extend(column_list("interface", &POSE7_COLUMNS));
    c.extend(column_list("pipette", &POSE7_COLUMNS));
    c.push("gripper_opening_m".into());
    c
}

fn step_columns() -> Vec<String> {
    let mut c = vec!["demonstration_id".to_owned(), "step".into(), "time_s".into()];
    c.extend(column_list("interface", &POSE6_COLUMNS));
    c.extend(column_list("pipette", &POSE6_COLUMNS));
    c.extend([
        "gripper_opening_m".into(),
        "tracked".into(),
        "w".into(),
        "valid".into(),
    ]);
    c.extend(column_list("residual", &RESIDUAL_COLUMNS));
    c.extend(column_list("idm", &TWIST_COLUMNS));
    c.push("habit".into());
    c.push("infeasibility".into());
    c
}

fn pose7(p: Option<fabco_hw::Pose>) -> [Option<f64>; 7] {
    match p {
        Some(p) => {
            let q = p.rotation;
            [
                Some(p.position_m.x),
                Some(p.position_m.y),
                Some(p.position_m.z),
                Some(q.x),
                Some(q.y),
                Some(q.z),
                Some(q.w),
            ]
        }
        None => [None; 7],
    }
}

fn check_attempt(a: &NewAttempt<'_>) -> StoreResult<()> {
    let bad = |reason: String| {
        Err(StoreError::Invalid {
            what: "demonstration".into(),
            reason,
        })
    };
    match (a.status, a.demonstration, a.scored) {
        (AttemptStatus::Rejected, _, _) if a.reject_reason.is_none() => {
            return bad("a rejected attempt needs its reason".into());
        }
        (AttemptStatus::Accepted, None, _) | (AttemptStatus::Accepted, _, None) => {
            return bad("an accepted demonstration needs its resampled steps and feasibility".into());
        }
        _ => {}
    }
    if let (Some(d), Some(tags)) = (a.demonstration, a.habit_tags)
        && tags.len() != d.len()
    {
        return bad(format!("{} habit tags for {} steps", tags.len(), d.len()));
    }
    if let (Some(d), Some(tags)) = (a.demonstration, a.infeasibility_tags)
        && tags.len() != d.len()
    {
        return bad(format!("{} infeasibility tags for {} steps", tags.len(), d.len()));
    }
    if let Some(d) = a.demonstration {
        d.validate().map_err(|e| StoreError::Invalid {
            what: "demonstration".into(),
            reason: e.to_string(),
        })?;
        if let Some(s) = a.scored
            && s.report.pose_w.len() != d.len()
        {
            return bad(format!(
                "feasibility has {} steps, the demonstration {}",
                s.report.pose_w.len(),
                d.len()
            ));
        }
    }
    Ok(())
}

impl Store {
    /// Store one attempt with its frames and steps in one transaction; returns its row id
    /// once committed. An accepted attempt takes the session's next accepted index.
    pub fn save_attempt(&mut self, a: &NewAttempt<'_>) -> StoreResult<i64> {
        check_attempt(a)?;
        let path = self.path.display().to_string();
        let map = |e| super::classify(&path, e);
        if !self.conn.is_autocommit() {
            // Inside `Store::batch`: the batch's transaction holds this attempt with the rest.
            return insert_attempt(&self.conn, a).map_err(map);
        }
        let tx = self
            .conn
            .transaction_with_behavior(rusqlite::TransactionBehavior::Immediate)
            .map_err(map)?;
        let id = insert_attempt(&tx, a).map_err(map)?;
        tx.commit().map_err(map)?;
        Ok(id)
    }

    /// The attempts of a session, in order.
    pub fn demonstrations(&self, session_id: i64) -> StoreResult<Vec<DemonstrationRow>> {
        let mut stmt = self
            .conn
            .prepare_cached(
                "SELECT d.id, d.session_id, d.attempt, d.accepted_index, d.status, d.stop_reason,
                        d.reject_reason, d.feedback_shown, d.mean_w, d.share_below_half,
                        d.idm_model_id, d.fdm_model_id,
                        (SELECT count(*) FROM tracker_frames f WHERE f.demonstration_id = d.id) AS frames,
                        (SELECT count(*) FROM demonstration_steps s WHERE s.demonstration_id = d.id) AS steps,
                        d.base_from_mocap_json, d.control_period_s, d.sigma_w, d.residual_norm,
                        d.insertion_outcome, d.scoring_id
                 FROM demonstrations d WHERE d.session_id = ?1 ORDER BY d.attempt",
            )
            .map_err(|e| self.err(e))?;
        stmt.query_map([session_id], |r| {
            Ok(DemonstrationRow {
                id: r.get("id")?,
                session_id: r.get("session_id")?,
                attempt: r.get("attempt")?,
                accepted_index: r.get("accepted_index")?,
                status: parse_text(r, "status", AttemptStatus::parse)?,
                stop_reason: parse_text(r, "stop_reason", StopReason::parse)?,
                reject_reason: r.get("reject_reason")?,
                feedback_shown: r.get("feedback_shown")?,
                mean_w: r.get("mean_w")?,
                share_below_half: r.get("share_below_half")?,
                idm_model_id: r.get("idm_model_id")?,
                fdm_model_id: r.get("fdm_model_id")?,
                frames: r.get::<_, i64>("frames")? as usize,
                steps: r.get::<_, i64>("steps")? as usize,
                base_from_mocap: r
                    .get::<_, Option<String>>("base_from_mocap_json")?
                    .map(|j| {
                        serde_json::from_str(&j).map_err(|e| {
                            rusqlite::Error::FromSqlConversionFailure(
                                0,
                                rusqlite::types::Type::Text,
                                format!("base_from_mocap_json: {e}").into(),
                            )
                        })
                    })
                    .transpose()?,
                control_period_s: r.get("control_period_s")?,
                sigma_w: r.get("sigma_w")?,
                residual_norm: parse_optional_text(r, "residual_norm", super::scorings::parse_norm)?,
                scoring_id: r.get("scoring_id")?,
                insertion_outcome: parse_optional_text(r, "insertion_outcome", parse_insertion_outcome)?
                    .flatten(),
            })
        })
        .map_err(|e| self.err(e))?
        .collect::<Result<_, _>>()
        .map_err(|e| self.err(e))
    }

    /// The accepted demonstrations of a participant with the condition of their session, in
    /// session order and then in the order they were accepted (what learning and the result
    /// tables use).
    pub fn accepted_demonstrations(
        &self,
        participant_id: i64,
    ) -> StoreResult<Vec<(Condition, DemonstrationRow)>> {
        let mut out = Vec::new();
        for s in self
            .sessions()?
            .into_iter()
            .filter(|s| s.participant_id == participant_id)
        {
            out.extend(
                self.demonstrations(s.id)?
                    .into_iter()
                    .filter(|d| d.status == AttemptStatus::Accepted)
                    .map(|d| (s.condition, d)),
            );
        }
        Ok(out)
    }

    /// Every attempt in the store (all sessions), in order of id.
    pub fn all_demonstrations(&self) -> StoreResult<Vec<DemonstrationRow>> {
        let mut out = Vec::new();
        for s in self.sessions()? {
            out.extend(self.demonstrations(s.id)?);
        }
        out.sort_by_key(|d| d.id);
        Ok(out)
    }

    /// One attempt with its steps.
    pub fn load_demonstration(&self, id: i64) -> StoreResult<StoredDemonstration> {
        let session_id: Option<i64> = self
            .conn
            .query_row("SELECT session_id FROM demonstrations WHERE id = ?1", [id], |r| {
                r.get(0)
            })
            .optional()
            .map_err(|e| self.err(e))?;
        let session_id = session_id.ok_or_else(|| StoreError::NotFound(format!("demonstration {id}")))?;
        let row = self
            .demonstrations(session_id)?
            .into_iter()
            .find(|d| d.id == id)
            .ok_or_else(|| StoreError::NotFound(format!("demonstration {id}")))?;
        let steps = self.demonstration_steps(id)?;
        Ok(StoredDemonstration { row, steps })
    }

    /// The resampled steps of attempt `id`, in order (none for a rejected take).
    pub fn demonstration_steps(&self, id: i64) -> StoreResult<Vec<StepRow>> {
        let cols = step_columns();
        let mut stmt = self
            .conn
            .prepare_cached(&format!(
                "SELECT {} FROM demonstration_steps WHERE demonstration_id = ?1 ORDER BY step",
                cols[2..].join(", ")
            ))
            .map_err(|e| self.err(e))?;
        let steps = stmt
            .query_map([id], |r| {
                let named = |prefix: &str, cols: &[&str]| -> rusqlite::Result<Vec<Option<f64>>> {
                    cols.iter()
                        .map(|c| r.get(format!("{prefix}_{c}").as_str()))
                        .collect()
                };
                let six = |prefix: &str, cols: &[&str]| -> rusqlite::Result<[f64; 6]> {
                    let v: Vec<f64> = cols
                        .iter()
                        .map(|c| r.get(format!("{prefix}_{c}").as_str()))
                        .collect::<Result<_, _>>()?;
                    Ok(std::array::from_fn(|k| v[k]))
                };
                let opt6 = |prefix: &str, cols: &[&str]| -> rusqlite::Result<Option<[f64; 6]>> {
                    let v = named(prefix, cols)?;
                    Ok(v.iter()
                        .all(Option::is_some)
                        .then(|| std::array::from_fn(|k| v[k].unwrap_or(f64::NAN))))
                };
                let infeasibility: Option<String> = r.get("infeasibility")?;
                Ok(StepRow {
                    time_s: r.get("time_s")?,
                    interface: six("interface", &POSE6_COLUMNS)?,
                    pipette: six("pipette", &POSE6_COLUMNS)?,
                    gripper_opening_m: r.get::<_, Option<f64>>("gripper_opening_m")?.unwrap_or(f64::NAN),
                    tracked: r.get("tracked")?,
                    w: r.get("w")?,
                    valid: r.get("valid")?,
                    residual: opt6("residual", &RESIDUAL_COLUMNS)?,
                    idm_action: opt6("idm", &TWIST_COLUMNS)?,
                    habit: parse_optional_text(r, "habit", HabitKind::parse)?,
                    infeasibility: match infeasibility.as_deref() {
                        None | Some(FEASIBLE) => None,
                        Some(t) => Some(
                            InfeasibilityKind::parse(t)
                                .ok_or_else(|| super::unknown_text("infeasibility", t))?,
                        ),
                    },
                    infeasibility_judged: infeasibility.is_some(),
                })
            })
            .map_err(|e| self.err(e))?
            .collect::<Result<_, _>>()
            .map_err(|e| self.err(e))?;
        Ok(steps)
    }
}

/// A REAL value, NULL when not finite (SQLite has no NaN).
fn real(x: f64) -> Value {
    if x.is_finite() {
        Value::Real(x)
    } else {
        Value::Null
    }
}

fn insert_attempt(tx: &rusqlite::Connection, a: &NewAttempt<'_>) -> rusqlite::Result<i64> {
    let attempt: i64 = tx.query_row(
        "SELECT coalesce(max(attempt), 0) + 1 FROM demonstrations WHERE session_id = ?1",
        [a.session_id],
        |r| r.get(0),
    )?;
    let accepted_index: Option<i64> = if a.status == AttemptStatus::Accepted {
        Some(tx.query_row(
            "SELECT coalesce(max(accepted_index), 0) + 1 FROM demonstrations WHERE session_id = ?1",
            [a.session_id],
            |r| r.get(0),
        )?)
    } else {
        None
    };
    let stats = serde_json::to_string(&a.tracking).unwrap_or_default();
    let scoring: Option<ScoringColumns> = match a.scored {
        Some(s) => Some(tx.query_row(
            "SELECT id, idm_model_id, fdm_model_id, sigma_w, residual_norm FROM scorings WHERE id = ?1",
            [s.scoring_id],
            |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?, r.get(4)?)),
        )?),
        None => None,
    };
    let (mean_w, below) = a.scored.map_or((None, None), |s| {
        (
            finite_or_null(s.report.mean_w()),
            finite_or_null(s.report.share_below_half()),
        )
    });
    tx.execute(
        "INSERT INTO demonstrations (session_id, attempt, accepted_index, status, stop_reason, reject_reason,
            feedback_shown, recorded_at_unix_s, decided_at_unix_s, control_period_s, tracking_stats_json,
            idm_model_id, fdm_model_id, sigma_w, residual_norm, mean_w, share_below_half, insertion_outcome,
            base_from_mocap_json, scoring_id)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, ?20)",
        params![
            a.session_id,
            attempt,
            accepted_index,
            a.status.as_str(),
            a.stop_reason.as_str(),
            a.reject_reason,
            a.feedback_shown,
            a.recorded_at_unix_s,
            now_unix_s(),
            a.demonstration.map(|d| d.control_period_secs),
            stats,
            scoring.as_ref().and_then(|s| s.1),
            scoring.as_ref().and_then(|s| s.2),
            scoring.as_ref().and_then(|s| s.3),
            scoring.as_ref().map(|s| s.4.clone()),
            mean_w,
            below,
            a.insertion_outcome.map(OutcomeKind::as_str),
            a.base_from_mocap.and_then(|t| serde_json::to_string(&t).ok()),
            scoring.as_ref().map(|s| s.0),
        ],
    )?;
    let id = tx.last_insert_rowid();
    if let Some(s) = a.scored {
        super::scorings::insert_scores(tx, id, s.scoring_id, s.report)?;
    }
    {
        let mut stmt = tx.prepare_cached(&insert_sql("tracker_frames", &frame_columns()))?;
        for (k, f) in a.frames.iter().enumerate() {
            let mut v: Vec<Value> = vec![Value::Integer(id), Value::Integer(k as i64), real(f.time_secs)];
            for p in [f.interface, f.pipette] {
                v.extend(pose7(p).into_iter().map(|x| x.map_or(Value::Null, real)));
            }
            v.push(f.gripper_opening_m.map_or(Value::Null, real));
            stmt.execute(params_from_iter(v))?;
        }
    }
    if let Some(d) = a.demonstration {
        let mut stmt = tx.prepare_cached(&insert_sql("demonstration_steps", &step_columns()))?;
        let residual = a.scored.map(|s| s.report.pose_residual());
        for t in 0..d.len() {
            let mut v: Vec<Value> = vec![Value::Integer(id), Value::Integer(t as i64), real(d.time_secs[t])];
            v.extend(d.interface[t].iter().map(|x| real(*x)));
            v.extend(d.pipette[t].iter().map(|x| real(*x)));
            v.push(real(d.gripper_opening_m[t]));
            v.push(Value::Integer(i64::from(d.tracked[t])));
            match (a.scored, &residual) {
                (Some(s), Some(res)) => {
                    let n = s.report.transition_w.len();
                    v.push(real(s.report.pose_w[t]));
                    v.push(Value::Integer(i64::from(s.report.valid[t.min(n - 1)])));
                    v.extend(res[t].iter().map(|x| real(*x)));
                    match s.report.idm_actions.get(t) {
                        Some(act) => v.extend(act.iter().map(|x| real(*x))),
                        None => v.extend(std::iter::repeat_n(Value::Null, 6)),
                    }
                }
                _ => v.extend(std::iter::repeat_n(Value::Null, 2 + 6 + 6)),
            }
            let habit = a.habit_tags.and_then(|tags| tags.get(t).copied().flatten());
            v.push(habit.map_or(Value::Null, |h| Value::Text(h.as_str().to_owned())));
            let judged = a.infeasibility_tags.and_then(|tags| tags.get(t).copied());
            v.push(match judged {
                None => Value::Null,
                Some(None) => Value::Text(FEASIBLE.to_owned()),
                Some(Some(k)) => Value::Text(k.as_str().to_owned()),
            });
            stmt.execute(params_from_iter(v))?;
        }
    }
    if let Some(state) = &a.synthetic_state_json {
        tx.execute(
            "UPDATE participants SET synthetic_state_json = ?1
             WHERE id = (SELECT participant_id FROM sessions WHERE id = ?2)",
            params![state, a.session_id],
        )?;
    }
    if accepted_index.is_some() {
        tx.execute(
            "UPDATE sessions SET completed_at_unix_s = ?1
             WHERE id = ?2 AND completed_at_unix_s IS NULL
               AND (SELECT count(accepted_index) FROM demonstrations WHERE session_id = ?2) >= demonstrations_target",
            params![now_unix_s(), a.session_id],
        )?;
    }
    Ok(id)
}
