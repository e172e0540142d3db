//! LeRobot v3 dataset → store. [`read_dataset`] reads and checks everything first (layout
//! version, features, every episode's frames: contiguous, finite, of the declared length), so a
//! damaged dataset is refused before the store is touched; [`import_dataset`] then writes each
//! episode as an attempt (one transaction each, as the app does).
//!
//! A dataset this project exported comes back with its participants, conditions, accepted or
//! redone status and the stored w. A dataset recorded elsewhere needs only a 12-D
//! `observation.state` (interface pose, then pipette pose); its episodes are scored by the
//! store's own IDM/FDM when [`ImportOptions::rescore`] is given (also a way to re-score ours).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use fabco_hw::{Demonstration, TrackingStats};
use fabco_learning::FeasibilityReport;

use super::columns::Table;
use super::features::{self as f, Info};
use super::{LeRobotError, LeRobotResult};
use crate::dynamics_models::LoadedModels;
use crate::store::{
    AttemptStatus, Condition, ImportSummary, ModelKind, NewAttempt, NewModel, NewParticipant, ScoredBy,
    StopReason, Store,
};

/// One episode as read.
#[derive(Debug, Clone)]
pub struct DatasetEpisode {
    /// Its index in the dataset.
    pub episode_index: i64,
    /// The participant code, when the dataset has one.
    pub participant: Option<String>,
    /// The condition, when the dataset has one.
    pub condition: Option<Condition>,
    /// Accepted or redone (accepted when the dataset does not say).
    pub status: AttemptStatus,
    /// Whether feasibility was shown, when the dataset says.
    pub feedback_shown: Option<bool>,
    /// The insertion monitor's verdict, when the dataset has one.
    pub insertion_outcome: Option<String>,
    /// sigma_w that scored it.
    pub sigma_w: Option<f64>,
    /// Residual norm that scored it.
    pub residual_norm: Option<String>,
    /// Ids of the IDM and FDM that scored it, in the exporting store (see [`Dataset::models`]).
    pub scored_by: (Option<i64>, Option<i64>),
    /// The steps.
    pub demonstration: Demonstration,
    /// Its feasibility, when the dataset has `observation.feasibility`.
    pub feasibility: Option<FeasibilityReport>,
}

/// A model named in `meta/fabco.json`.
#[derive(Debug, Clone, serde::Deserialize)]
pub struct DatasetModel {
    /// Its id in the exporting store.
    pub id: i64,
    /// "idm" or "fdm".
    pub kind: String,
    /// SHA-256 of its record.
    pub sha256: String,
    /// Its record file where it was exported.
    pub path: String,
}

#[derive(Debug, serde::Deserialize)]
struct Provenance {
    #[serde(default)]
    models: Vec<DatasetModel>,
}

/// A dataset read whole.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// Its folder.
    pub dir: PathBuf,
    /// `meta/info.json`.
    pub info: Info,
    /// The episodes in order.
    pub episodes: Vec<DatasetEpisode>,
    /// The models named in `meta/fabco.json` (exports of this project).
    pub models: Vec<DatasetModel>,
}

fn invalid(path: &Path, reason: impl Into<String>) -> LeRobotError {
    LeRobotError::Invalid {
        path: path.display().to_string(),
        reason: reason.into(),
    }
}

fn read_info(dir: &Path) -> LeRobotResult<Info> {
    let path = dir.join("meta/info.json");
    let text = std::fs::read_to_string(&path).map_err(|e| LeRobotError::io(&path, e))?;
    let info: Info =
        serde_json::from_str(&text).map_err(|e| invalid(&path, format!("not a LeRobot info.json: {e}")))?;
    let major = info
        .codebase_version
        .trim_start_matches('v')
        .split('.')
        .next()
        .unwrap_or("");
    if major != "3" {
        return Err(invalid(
            &path,
            format!(
                "codebase_version `{}`: this reads LeRobot's v3 layout (convert older datasets with lerobot's converter)",
                info.codebase_version
            ),
        ));
    }
    if info.fps == 0 {
        return Err(invalid(&path, "fps is 0"));
    }
    match info.features.get(f::STATE) {
        Some(s) if s.shape == [12] => {}
        Some(s) => {
            return Err(invalid(
                &path,
                format!(
                    "`{}` has shape {:?}; a FABCO bench needs 12 values (interface pose x y z rx ry rz, then pipette pose)",
                    f::STATE,
                    s.shape
                ),
            ));
        }
        None => return Err(invalid(&path, format!("has no `{}` feature", f::STATE))),
    }
    Ok(info)
}

fn parquet_files(dir: &Path) -> LeRobotResult<Vec<PathBuf>> {
    let mut out = Vec::new();
    let chunks = std::fs::read_dir(dir).map_err(|e| LeRobotError::io(dir, e))?;
    for chunk in chunks {
        let chunk = chunk.map_err(|e| LeRobotError::io(dir, e))?.path();
        if !chunk.is_dir() {
            continue;
        }
        for file in std::fs::read_dir(&chunk).map_err(|e| LeRobotError::io(&chunk, e))? {
            let file = file.map_err(|e| LeRobotError::io(&chunk, e))?.path();
            if file.extension().is_some_and(|e| e == "parquet") {
                out.push(file);
            }
        }
    }
    out.sort();
    Ok(out)
}

/// Per-episode columns of the episodes files, in episode order.
struct EpisodeRows {
    index: Vec<i64>,
    length: Vec<i64>,
    file: Vec<(i64, i64)>,
    participant: Vec<Option<String>>,
    condition: Vec<Option<String>>,
    status: Vec<Option<String>>,
    feedback_shown: Vec<Option<bool>>,
    insertion_outcome: Vec<Option<String>>,
    control_period_s: Vec<Option<f64>>,
    first_step_time_s: Vec<Option<f64>>,
    sigma_w: Vec<Option<f64>>,
    residual_norm: Vec<Option<String>>,
    models: Vec<(Option<i64>, Option<i64>)>,
}

fn read_episode_rows(dir: &Path) -> LeRobotResult<EpisodeRows> {
    let files = parquet_files(&dir.join("meta/episodes"))?;
    if files.is_empty() {
        return Err(invalid(
            &dir.join("meta/episodes"),
            "holds no episodes parquet file",
        ));
    }
    let mut e = EpisodeRows {
        index: Vec::new(),
        length: Vec::new(),
        file: Vec::new(),
        participant: Vec::new(),
        condition: Vec::new(),
        status: Vec::new(),
        feedback_shown: Vec::new(),
        insertion_outcome: Vec::new(),
        control_period_s: Vec::new(),
        first_step_time_s: Vec::new(),
        sigma_w: Vec::new(),
        residual_norm: Vec::new(),
        models: Vec::new(),
    };
    for path in files {
        let t = Table::read(&path)?;
        let n = t.rows();
        let opt_str = |name: &str| -> LeRobotResult<Vec<Option<String>>> {
            if t.has(name) {
                t.strings(name)
            } else {
                Ok(vec![None; n])
            }
        };
        let opt_f64 = |name: &str| -> LeRobotResult<Vec<Option<f64>>> {
            if t.has(name) {
                Ok(t.f64(name)?
                    .into_iter()
                    .map(|x| x.is_finite().then_some(x))
                    .collect())
            } else {
                Ok(vec![None; n])
            }
        };
        e.index.extend(t.i64("episode_index")?);
        e.length.extend(t.i64("length")?);
        let chunk = if t.has("data/chunk_index") {
            t.i64("data/chunk_index")?
        } else {
            vec![0; n]
        };
        let file = if t.has("data/file_index") {
            t.i64("data/file_index")?
        } else {
            vec![0; n]
        };
        e.file.extend(chunk.into_iter().zip(file));
        e.participant.extend(opt_str("participant")?);
        e.condition.extend(opt_str("condition")?);
        e.status.extend(opt_str("status")?);
        if t.has("feedback_shown") {
            e.feedback_shown
                .extend(t.bool("feedback_shown")?.into_iter().map(Some));
        } else {
            e.feedback_shown.extend(vec![None; n]);
        }
        e.insertion_outcome.extend(opt_str("insertion_outcome")?);
        e.control_period_s.extend(opt_f64("control_period_s")?);
        e.first_step_time_s.extend(opt_f64("first_step_time_s")?);
        e.sigma_w.extend(opt_f64("sigma_w")?);
        e.residual_norm.extend(opt_str("residual_norm")?);
        let opt_i64 = |name: &str| -> LeRobotResult<Vec<Option<i64>>> {
            if t.has(name) {
                t.opt_i64(name)
            } else {
                Ok(vec![None; n])
            }
        };
        e.models
            .extend(opt_i64("idm_model_id")?.into_iter().zip(opt_i64("fdm_model_id")?));
    }
    Ok(e)
}

/// The frames of one data file, grouped by episode (each sorted by frame index), with every
/// column the import uses decoded once.
struct DataFile {
    rows_of: BTreeMap<i64, Vec<usize>>,
    frame_index: Vec<i64>,
    state: Vec<f64>,
    tracked: Option<Vec<bool>>,
    gripper: Option<Vec<f64>>,
    /// w, and with it the labels (required then), residuals and validity.
    feasibility: Option<FeasibilityColumns>,
}

struct FeasibilityColumns {
    w: Vec<f64>,
    residual: Option<Vec<f64>>,
    action: Vec<f64>,
    valid: Option<Vec<bool>>,
}

fn read_data_file(path: &Path) -> LeRobotResult<DataFile> {
    let table = Table::read(path)?;
    let episode = table.i64("episode_index")?;
    let frame_index = table.i64("frame_index")?;
    let mut rows_of: BTreeMap<i64, Vec<usize>> = BTreeMap::new();
    for (row, e) in episode.iter().enumerate() {
        rows_of.entry(*e).or_default().push(row);
    }
    for rows in rows_of.values_mut() {
        rows.sort_by_key(|r| frame_index[*r]);
    }
    let has = |name: &str| table.has(name);
    let feasibility = if has(f::FEASIBILITY) {
        Some(FeasibilityColumns {
            w: table.f64(f::FEASIBILITY)?,
            residual: has(f::RESIDUAL)
                .then(|| table.vectors(f::RESIDUAL, 6))
                .transpose()?,
            action: table.vectors(f::ACTION, 6)?,
            valid: has(f::FEASIBILITY_VALID)
                .then(|| table.bool(f::FEASIBILITY_VALID))
                .transpose()?,
        })
    } else {
        None
    };
    Ok(DataFile {
        state: table.vectors(f::STATE, 12)?,
        tracked: has(f::TRACKED).then(|| table.bool(f::TRACKED)).transpose()?,
        gripper: has(f::GRIPPER).then(|| table.f64(f::GRIPPER)).transpose()?,
        feasibility,
        rows_of,
        frame_index,
    })
}

fn pick<T: Copy>(v: &[T], rows: &[usize]) -> Vec<T> {
    rows.iter().map(|r| v[*r]).collect()
}

fn pick_vectors(v: &[f64], rows: &[usize], width: usize) -> Vec<Vec<f64>> {
    rows.iter()
        .map(|r| v[r * width..(r + 1) * width].to_vec())
        .collect()
}

fn six(v: &[f64]) -> [f64; 6] {
    std::array::from_fn(|k| v[k])
}

/// Read and check the dataset in `dir` whole.
pub fn read_dataset(dir: &Path) -> LeRobotResult<Dataset> {
    let info = read_info(dir)?;
    let rows = read_episode_rows(dir)?;
    let provenance_path = dir.join("meta").join(super::FABCO_META_FILE);
    let models = match std::fs::read_to_string(&provenance_path) {
        Ok(text) => {
            serde_json::from_str::<Provenance>(&text)
                .map_err(|e| invalid(&provenance_path, e.to_string()))?
                .models
        }
        Err(_) => Vec::new(),
    };
    let mut files: BTreeMap<(i64, i64), DataFile> = BTreeMap::new();
    for key in &rows.file {
        if !files.contains_key(key) {
            let path = dir.join(info.data_file(key.0, key.1));
            files.insert(*key, read_data_file(&path)?);
        }
    }
    let mut episodes = Vec::with_capacity(rows.index.len());
    for (k, &e) in rows.index.iter().enumerate() {
        let file = &files[&rows.file[k]];
        let path = dir.join(info.data_file(rows.file[k].0, rows.file[k].1));
        let where_ = |what: String| invalid(&path, format!("episode {e}: {what}"));
        let Some(r) = file.rows_of.get(&e) else {
            return Err(where_("has no frames".into()));
        };
        let n = r.len();
        if i64::try_from(n).ok() != Some(rows.length[k]) {
            return Err(where_(format!(
                "{n} frames, the episodes table says {}",
                rows.length[k]
            )));
        }
        if n < 2 {
            return Err(where_("fewer than two frames".into()));
        }
        let frames = pick(&file.frame_index, r);
        if frames.iter().enumerate().any(|(i, fi)| *fi != i as i64) {
            return Err(where_("frame_index is not 0, 1, 2, ... without gaps".into()));
        }
        let state = pick_vectors(&file.state, r, 12);
        if let Some(i) = state.iter().position(|s| s.iter().any(|x| !x.is_finite())) {
            return Err(where_(format!("frame {i}: the state is not finite")));
        }
        let period = rows.control_period_s[k].unwrap_or(1.0 / f64::from(info.fps));
        let t0 = rows.first_step_time_s[k].unwrap_or(0.0);
        let demonstration = Demonstration {
            control_period_secs: period,
            time_secs: (0..n).map(|i| t0 + i as f64 * period).collect(),
            interface: state.iter().map(|s| six(&s[..6])).collect(),
            pipette: state.iter().map(|s| six(&s[6..])).collect(),
            gripper_opening_m: file.gripper.as_ref().map_or_else(|| vec![0.0; n], |g| pick(g, r)),
            tracked: file
                .tracked
                .as_ref()
                .map_or_else(|| vec![true; n], |t| pick(t, r)),
            stats: TrackingStats::default(),
        };
        demonstration.validate().map_err(|err| where_(err.to_string()))?;
        let feasibility = match &file.feasibility {
            Some(c) => {
                let w = pick(&c.w, r);
                if let Some(i) = w.iter().position(|x| !(0.0..=1.0).contains(x)) {
                    return Err(where_(format!("frame {i}: w = {} is outside [0, 1]", w[i])));
                }
                let residual = c
                    .residual
                    .as_ref()
                    .map_or_else(|| vec![vec![0.0; 6]; n], |v| pick_vectors(v, r, 6));
                let action = pick_vectors(&c.action, r, 6);
                let valid = c
                    .valid
                    .as_ref()
                    .map_or_else(|| w.iter().map(|x| *x > 0.0).collect(), |v| pick(v, r));
                Some(FeasibilityReport {
                    transition_w: w[..n - 1].to_vec(),
                    residual: residual[..n - 1].iter().map(|v| six(v)).collect(),
                    idm_actions: action[..n - 1].iter().map(|v| six(v)).collect(),
                    valid: valid[..n - 1].to_vec(),
                    pose_w: w,
                })
            }
            None => None,
        };
        let condition = match rows.condition[k].as_deref() {
            None => None,
            Some(c) => Some(Condition::parse(c).ok_or_else(|| where_(format!("unknown condition `{c}`")))?),
        };
        let status = match rows.status[k].as_deref() {
            None | Some("accepted") => AttemptStatus::Accepted,
            Some("redone") => AttemptStatus::Redone,
            Some(s) => return Err(where_(format!("status `{s}` (accepted or redone)"))),
        };
        episodes.push(DatasetEpisode {
            episode_index: e,
            participant: rows.participant[k].clone(),
            condition,
            status,
            feedback_shown: rows.feedback_shown[k],
            insertion_outcome: rows.insertion_outcome[k].clone(),
            sigma_w: rows.sigma_w[k],
            residual_norm: rows.residual_norm[k].clone(),
            scored_by: rows.models[k],
            demonstration,
            feasibility,
        });
    }
    Ok(Dataset {
        dir: dir.to_path_buf(),
        info,
        episodes,
        models,
    })
}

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
    let code_of = |e: &DatasetEpisode| {
        format!(
            "{}{}",
            opts.code_prefix,
            e.participant.as_deref().unwrap_or(&opts.default_participant)
        )
    };
    let mut codes: Vec<String> = Vec::new();
    for e in &dataset.episodes {
        let code = code_of(e);
        if !codes.contains(&code) {
            codes.push(code);
        }
    }
    for code in &codes {
        if store.participant_by_code(code)?.is_some() {
            return Err(invalid(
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
            let seqs: Vec<(&[fabco_hw::Pose6], Option<&[bool]>)> = dataset
                .episodes
                .iter()
                .map(|e| {
                    (
                        e.demonstration.interface.as_slice(),
                        Some(e.demonstration.tracked.as_slice()),
                    )
                })
                .collect();
            m.scorer
                .score_many(&seqs)
                .map_err(|err| invalid(&dataset.dir, format!("scoring the episodes: {err}")))?
                .into_iter()
                .map(Some)
                .collect()
        }
        None => vec![None; dataset.episodes.len()],
    };
    if opts.rescore.is_none()
        && let Some(e) = dataset.episodes.iter().find(|e| e.feasibility.is_none())
    {
        return Err(invalid(
            &dataset.dir,
            format!(
                "episode {} has no `{}`: score it with the store's models (--models DIR); nothing was imported",
                e.episode_index,
                f::FEASIBILITY
            ),
        ));
    }
    let model_ids = match opts.rescore {
        Some(_) => Vec::new(),
        None => register_dataset_models(store, dataset)?,
    };
    let source = format!("lerobot:{}", dataset.dir.display());
    let mut summary = ImportSummary::default();
    for code in &codes {
        let p = store.create_participant(&NewParticipant {
            code: code.clone(),
            name: None,
            notes: format!("imported from the LeRobot dataset {}", dataset.dir.display()),
            synthetic_profile_toml: None,
        })?;
        summary.participants += 1;
        // Sessions in the order the dataset has them (the order they were recorded in).
        let mut order: Vec<Condition> = Vec::new();
        for e in dataset.episodes.iter().filter(|e| &code_of(e) == code) {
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
                    &code_of(e) == code && e.condition.unwrap_or(Condition::WithoutFeedback) == condition
                })
                .collect();
            if mine.is_empty() {
                continue;
            }
            let target = mine
                .iter()
                .filter(|(_, e)| e.status == AttemptStatus::Accepted)
                .count();
            let session = store.open_session(p.id, condition, target.max(1), "imported", &source)?;
            summary.sessions += 1;
            for (k, e) in mine {
                let report = rescored[k].as_ref().or(e.feasibility.as_ref()).ok_or_else(|| {
                    invalid(
                        &dataset.dir,
                        format!("episode {} has no feasibility", e.episode_index),
                    )
                })?;
                let norm = match opts.rescore {
                    Some(m) => m.scorer.settings.norm.to_string(),
                    None => e.residual_norm.clone().unwrap_or_else(|| "l1".into()),
                };
                let (idm_model_id, fdm_model_id) = match opts.rescore {
                    Some(m) => (m.idm_model_id, m.fdm_model_id),
                    None => {
                        let find = |kind: ModelKind, id: Option<i64>| {
                            model_ids
                                .iter()
                                .find(|(k, from, _)| *k == kind && (id.is_none() || *from == id))
                                .or_else(|| model_ids.iter().find(|(k, _, _)| *k == kind))
                                .map_or(0, |(_, _, to)| *to)
                        };
                        (
                            find(ModelKind::Idm, e.scored_by.0),
                            find(ModelKind::Fdm, e.scored_by.1),
                        )
                    }
                };
                let sigma_w = match opts.rescore {
                    Some(m) => m.scorer.settings.sigma_w,
                    None => e.sigma_w.unwrap_or(f64::NAN),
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
                    scored: Some(ScoredBy {
                        report,
                        idm_model_id,
                        fdm_model_id,
                        sigma_w,
                        residual_norm: &norm,
                    }),
                    insertion_outcome: e.insertion_outcome.clone(),
                    synthetic_state_json: None,
                    tracking: e.demonstration.stats,
                    base_from_mocap: None,
                })?;
                summary.accepted += usize::from(e.status == AttemptStatus::Accepted);
            }
        }
    }
    Ok(summary)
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
        let named: Vec<&DatasetModel> = dataset
            .models
            .iter()
            .filter(|m| m.kind == kind.as_str())
            .collect();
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
