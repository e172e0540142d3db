//! LeRobot v3 dataset, read: [`read_dataset`] reads and checks everything before anything is
//! written (layout version, features, every episode's frames: contiguous, finite, of the declared
//! length), so a damaged dataset is refused before the store is touched. The episodes come back
//! as demonstrations with their participant, condition, status and stored w when this project
//! exported them (`meta/fabco.json`), with what a 12-D `observation.state` gives otherwise.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use fabco_hw::{Demonstration, TrackingStats};
use fabco_learning::{FeasibilityReport, ResidualNorm, Scoring};

use super::columns::Table;
use super::features::{self as f, Info};
use super::{LeRobotError, LeRobotResult};
use crate::domain::{AttemptStatus, Condition, OutcomeKind, parse_insertion_outcome};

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
    pub insertion_outcome: Option<OutcomeKind>,
    /// sigma_w that scored it.
    pub sigma_w: Option<f64>,
    /// Residual norm that scored it.
    pub residual_norm: Option<ResidualNorm>,
    /// The model set that scored it (SHA-256 of the IDM's and FDM's weights), when the dataset
    /// records it.
    pub model_set_sha256: Option<String>,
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
    /// Which model (`idm`, `fdm`).
    pub kind: crate::store::ModelKind,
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

fn read_info(dir: &Path) -> LeRobotResult<Info> {
    let path = dir.join("meta/info.json");
    let text = std::fs::read_to_string(&path).map_err(|e| LeRobotError::io(&path, e))?;
    let info: Info = serde_json::from_str(&text)
        .map_err(|e| LeRobotError::invalid(&path, format!("not a LeRobot info.json: {e}")))?;
    let major = info
        .codebase_version
        .trim_start_matches('v')
        .split('.')
        .next()
        .unwrap_or("");
    if major != "3" {
        return Err(LeRobotError::invalid(
            &path,
            format!(
                "codebase_version `{}`: this reads LeRobot's v3 layout (convert older datasets with lerobot's converter)",
                info.codebase_version
            ),
        ));
    }
    if info.fps == 0 {
        return Err(LeRobotError::invalid(&path, "fps is 0"));
    }
    match info.features.get(f::STATE) {
        Some(s) if s.shape == [12] => {}
        Some(s) => {
            return Err(LeRobotError::invalid(
                &path,
                format!(
                    "`{}` has shape {:?}; a FABCO bench needs 12 values (interface pose x y z rx ry rz, then pipette pose)",
                    f::STATE,
                    s.shape
                ),
            ));
        }
        None => {
            return Err(LeRobotError::invalid(
                &path,
                format!("has no `{}` feature", f::STATE),
            ));
        }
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
    model_set_sha256: Vec<Option<String>>,
    models: Vec<(Option<i64>, Option<i64>)>,
}

fn read_episode_rows(dir: &Path) -> LeRobotResult<EpisodeRows> {
    let files = parquet_files(&dir.join("meta/episodes"))?;
    if files.is_empty() {
        return Err(LeRobotError::invalid(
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
        model_set_sha256: Vec::new(),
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
        e.model_set_sha256.extend(opt_str("model_set_sha256")?);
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
    // A feature under its name, or under the name it had in older exports.
    let name = |key: &'static str| -> Option<&'static str> {
        if table.has(key) {
            return Some(key);
        }
        f::FORMER_NAMES
            .iter()
            .find(|(new, old)| *new == key && table.has(old))
            .map(|(_, old)| *old)
    };
    let has = |key: &str| table.has(key);
    let feasibility = if let Some(w) = name(f::FEASIBILITY) {
        Some(FeasibilityColumns {
            w: table.f64(w)?,
            residual: name(f::RESIDUAL).map(|k| table.vectors(k, 6)).transpose()?,
            action: table.vectors(f::ACTION, 6)?,
            valid: name(f::FEASIBILITY_VALID).map(|k| table.bool(k)).transpose()?,
        })
    } else {
        None
    };
    Ok(DataFile {
        state: table.vectors(f::STATE, 12)?,
        tracked: name(f::TRACKED).map(|k| table.bool(k)).transpose()?,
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
                .map_err(|e| LeRobotError::invalid(&provenance_path, e.to_string()))?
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
        let where_ = |what: String| LeRobotError::invalid(&path, format!("episode {e}: {what}"));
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
        let residual_norm = match rows.residual_norm[k].as_deref() {
            None => None,
            Some(n) => Some(
                n.parse::<ResidualNorm>()
                    .map_err(|_| where_(format!("unknown residual_norm `{n}` (l1 or l2)")))?,
            ),
        };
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
                    scoring: Scoring {
                        model_set_sha256: rows.model_set_sha256[k].clone().unwrap_or_default(),
                        sigma_w: rows.sigma_w[k].unwrap_or(f64::NAN),
                        norm: residual_norm.unwrap_or_default(),
                    },
                })
            }
            None => None,
        };
        let condition = match rows.condition[k].as_deref() {
            None => None,
            Some(c) => Some(Condition::parse(c).ok_or_else(|| where_(format!("unknown condition `{c}`")))?),
        };
        let insertion_outcome = match rows.insertion_outcome[k].as_deref() {
            None => None,
            Some(o) => parse_insertion_outcome(o)
                .ok_or_else(|| where_(format!("unknown insertion_outcome `{o}`")))?,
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
            insertion_outcome,
            sigma_w: rows.sigma_w[k],
            residual_norm,
            model_set_sha256: rows.model_set_sha256[k].clone(),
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
