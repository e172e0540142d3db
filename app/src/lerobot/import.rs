//! LeRobot v3 dataset → store. [`import_dataset`] writes each episode of a dataset that
//! [`read_dataset`](super::read::read_dataset) read and checked as an attempt, the whole
//! dataset in one transaction ([`Store::batch`]): an import that fails half-way, or is killed,
//! leaves nothing of the dataset in the store.
//!
//! A dataset this project exported comes back with its participants, conditions, accepted or
//! redone status and the stored w. A dataset recorded elsewhere needs only a 12-D
//! `observation.state` (interface pose, then pipette pose); its episodes are scored by the
//! store's own IDM/FDM when [`ImportOptions::rescore`] is given (also a way to re-score ours).

use fabco_learning::FeasibilityReport;

use super::features as f;
use super::read::{Dataset, DatasetEpisode, DatasetModel};
use super::{LeRobotError, LeRobotResult};
use crate::domain::{AttemptStatus, BenchIdentity, Condition, StopReason};
use crate::dynamics_models::LoadedModels;
use crate::store::{
    ImportSummary, ModelKind, NewAttempt, NewModel, NewParticipant, NewScoring, ScoredBy, Store,
};

/// How to import.
#[derive(Debug, Default)]
pub struct ImportOptions<'a> {
    /// Put in front of every participant code ("lab2-").
    pub code_prefix: String,
    /// The participant code for episodes without one.
    pub default_participant: String,
    /// Score every episode with these models instead of keeping the dataset's w.
    pub rescore: Option<&'a LoadedModels>,
}

/// Write `dataset` into `store`: participants (refused when a code is already there, before
/// anything is written), one session per participant and condition, one attempt per episode.
pub fn import_dataset(
    store: &mut Store,
    dataset: &Dataset,
    opts: &ImportOptions<'_>,
) -> LeRobotResult<ImportSummary> {
    let code_of = |e: &DatasetEpisode| participant_code(opts, e);
    let mut codes: Vec<String> = Vec::new();
    for e in &dataset.episodes {
        let code = code_of(e);
        if !codes.contains(&code) {
            codes.push(code);
        }
    }
    for code in &codes {
        if store.participant_by_code(code)?.is_some() {
            return Err(LeRobotError::invalid(
                store.path(),
                format!(
                    "participant `{code}` is already in the store (use --code-prefix); nothing was imported"
                ),
            ));
        }
    }
    // The feasibility of every episode, decided before writing: one batched pass of the
    // IDM and one of the FDM over all episodes when rescoring.
    let rescored: Vec<Option<FeasibilityReport>> = match opts.rescore {
        Some(m) => {
            let seqs: Vec<fabco_learning::pipeline::PoseSequence<'_>> = dataset
                .episodes
                .iter()
                .map(|e| (&e.demonstration).into())
                .collect();
            fabco_learning::score_demonstrations(&m.scorer, &seqs)
                .map_err(|err| LeRobotError::invalid(&dataset.dir, format!("scoring the episodes: {err}")))?
                .into_iter()
                .map(Some)
                .collect()
        }
        None => vec![None; dataset.episodes.len()],
    };
    if opts.rescore.is_none()
        && let Some(e) = dataset.episodes.iter().find(|e| e.feasibility.is_none())
    {
        return Err(LeRobotError::invalid(
            &dataset.dir,
            format!(
                "episode {} has no `{}`: score it with the store's models (--models DIR); nothing was imported",
                e.episode_index,
                f::FEASIBILITY
            ),
        ));
    }
    // Everything from here on is one transaction: a failure half-way leaves the store as it was.
    store.batch(|store| write_dataset(store, dataset, opts, &codes, &rescored))
}

/// The writes of [`import_dataset`], inside its transaction.
fn write_dataset(
    store: &mut Store,
    dataset: &Dataset,
    opts: &ImportOptions<'_>,
    codes: &[String],
    rescored: &[Option<FeasibilityReport>],
) -> LeRobotResult<ImportSummary> {
    let code_of = |e: &DatasetEpisode| participant_code(opts, e);
    let model_ids = match opts.rescore {
        Some(_) => Vec::new(),
        None => register_dataset_models(store, dataset)?,
    };
    let source = format!("lerobot:{}", dataset.dir.display());
    let mut summary = ImportSummary::default();
    for code in codes {
        let p = store.create_participant(&NewParticipant {
            code: code.clone(),
            name: None,
            notes: format!("imported from the LeRobot dataset {}", dataset.dir.display()),
            synthetic_profile_toml: None,
        })?;
        summary.participants += 1;
        // Sessions in the order the dataset has them (the order they were recorded in).
        let mut order: Vec<Condition> = Vec::new();
        for e in dataset.episodes.iter().filter(|e| code_of(e) == *code) {
            let c = e.condition.unwrap_or(Condition::WithoutFeedback);
            if !order.contains(&c) {
                order.push(c);
            }
        }
        for condition in order {
            let mine: Vec<(usize, &DatasetEpisode)> = dataset
                .episodes
                .iter()
                .enumerate()
                .filter(|(_, e)| {
                    code_of(e) == *code && e.condition.unwrap_or(Condition::WithoutFeedback) == condition
                })
                .collect();
            if mine.is_empty() {
                continue;
            }
            let target = mine
                .iter()
                .filter(|(_, e)| e.status == AttemptStatus::Accepted)
                .count();
            let session = store.open_session(
                p.id,
                condition,
                target.max(1),
                &BenchIdentity::imported(&source),
                &source,
            )?;
            summary.sessions += 1;
            for (k, e) in mine {
                let report = rescored[k].as_ref().or(e.feasibility.as_ref()).ok_or_else(|| {
                    LeRobotError::invalid(
                        &dataset.dir,
                        format!("episode {} has no feasibility", e.episode_index),
                    )
                })?;
                let scoring_id = match opts.rescore {
                    Some(m) => m.scoring_id,
                    None => {
                        let find = |kind: ModelKind, id: Option<i64>| {
                            model_ids
                                .iter()
                                .find(|(k, from, _)| *k == kind && (id.is_none() || *from == id))
                                .or_else(|| model_ids.iter().find(|(k, _, _)| *k == kind))
                                .map(|(_, _, to)| *to)
                        };
                        // The dataset's own scoring: its model set when it records one, else the
                        // models it names with its sigma_w and norm.
                        store.register_scoring(&NewScoring {
                            scoring: &report.scoring,
                            idm_model_id: find(ModelKind::Idm, e.scored_by.0),
                            fdm_model_id: find(ModelKind::Fdm, e.scored_by.1),
                            model_dir: None,
                        })?
                    }
                };
                store.save_attempt(&NewAttempt {
                    session_id: session.id,
                    status: e.status,
                    stop_reason: StopReason::SourceEnded,
                    reject_reason: None,
                    feedback_shown: e.feedback_shown.unwrap_or(condition.shows_feedback()),
                    recorded_at_unix_s: crate::store::now_unix_s(),
                    frames: &[],
                    demonstration: Some(&e.demonstration),
                    scored: Some(ScoredBy { report, scoring_id }),
                    insertion_outcome: e.insertion_outcome,
                    synthetic_state_json: None,
                    tracking: e.demonstration.stats,
                    base_from_mocap: None,
                    habit_tags: None,
                    infeasibility_tags: None,
                })?;
                summary.accepted += usize::from(e.status == AttemptStatus::Accepted);
            }
        }
    }
    Ok(summary)
}

/// The store's participant code of an episode: the prefix and the dataset's participant (or the
/// default one).
fn participant_code(opts: &ImportOptions<'_>, e: &DatasetEpisode) -> String {
    format!(
        "{}{}",
        opts.code_prefix,
        e.participant.as_deref().unwrap_or(&opts.default_participant)
    )
}

/// The models named in `meta/fabco.json`, registered by hash, as (kind, id in the exporting
/// store, id here); a kind the dataset does not name gets one placeholder row saying so.
fn register_dataset_models(
    store: &mut Store,
    dataset: &Dataset,
) -> LeRobotResult<Vec<(ModelKind, Option<i64>, i64)>> {
    let made_by = format!("fabco import lerobot {}", dataset.dir.display());
    let mut out = Vec::new();
    for kind in [ModelKind::Idm, ModelKind::Fdm] {
        let named: Vec<&DatasetModel> = dataset.models.iter().filter(|m| m.kind == kind).collect();
        for m in &named {
            let id = store.register_model(&NewModel {
                kind,
                path: m.path.clone(),
                sha256: m.sha256.clone(),
                config_json: serde_json::json!({
                    "imported_from": dataset.dir.display().to_string(),
                    "exporting_store_id": m.id,
                })
                .to_string(),
                made_by: made_by.clone(),
            })?;
            out.push((kind, Some(m.id), id));
        }
        if named.is_empty() {
            let id = store.register_model(&NewModel {
                kind,
                path: format!(
                    "unknown (the {} that scored {})",
                    kind.as_str(),
                    dataset.dir.display()
                ),
                sha256: format!("unknown:{}", dataset.dir.display()),
                config_json: "{}".into(),
                made_by: made_by.clone(),
            })?;
            out.push((kind, None, id));
        }
    }
    Ok(out)
}
