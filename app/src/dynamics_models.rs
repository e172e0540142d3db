//! The IDM/FDM pairs the app can score with: model-set folders found on disk (made by `fabco
//! train-dynamics`, `fabco study` or the app itself; their layout and manifest are
//! `fabco_learning::pipeline::ModelSetDir`'s), each with the command that made it, loaded into a
//! [`Scorer`] and registered in the store: each model by the hash of its file, the pair with its
//! settings as a scoring (by the digest of the weights).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use fabco_learning::pipeline::ModelSetDir;
use fabco_learning::{DynamicsKind, FeasibilitySettings, Scorer, SelectedBackend};
use serde::Deserialize;
use sha2::{Digest, Sha256};

use crate::store::{ModelKind, NewModel, NewScoring, Store};

/// A pair of models on disk.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSet {
    /// The folder holding `idm.{bpk,json}` and `fdm.{bpk,json}`.
    pub dir: PathBuf,
    /// What made it.
    pub made_by: String,
    /// The IDM's hidden widths and best validation L1, for the picker.
    pub summary: String,
}

impl ModelSet {
    /// A line for the picker.
    pub fn label(&self) -> String {
        format!("{} — {}", self.dir.display(), self.summary)
    }
}

#[derive(Debug, Deserialize)]
struct MetaSummary {
    mlp: MlpSummary,
    history: HistorySummary,
}

#[derive(Debug, Deserialize)]
struct MlpSummary {
    hidden: Vec<usize>,
}

#[derive(Debug, Deserialize)]
struct HistorySummary {
    best_val_loss: f64,
    best_epoch: usize,
}

fn describe(dir: &Path) -> Option<ModelSet> {
    let set = ModelSetDir::new(dir);
    if !set.has_models() {
        return None;
    }
    let (_, meta) = set.model_paths(DynamicsKind::Idm);
    let summary = std::fs::read_to_string(&meta)
        .ok()
        .and_then(|t| serde_json::from_str::<MetaSummary>(&t).ok())
        .map_or_else(
            || "unreadable metadata".to_owned(),
            |m| {
                format!(
                    "IDM {} (best validation L1 {:.4} at epoch {})",
                    m.mlp
                        .hidden
                        .iter()
                        .map(ToString::to_string)
                        .collect::<Vec<_>>()
                        .join("-"),
                    m.history.best_val_loss,
                    m.history.best_epoch
                )
            },
        );
    let made_by = match set.read_manifest() {
        Ok((m, _)) => m.made_by_or_unknown(),
        Err(e) => format!("unreadable manifest ({e})"),
    };
    Some(ModelSet {
        dir: dir.to_path_buf(),
        made_by,
        summary,
    })
}

/// Model folders under `roots` (each root and its sub-folders up to two levels down).
pub fn discover(roots: &[PathBuf]) -> Vec<ModelSet> {
    let mut found = Vec::new();
    let mut visit = |d: &Path| {
        if let Some(s) = describe(d)
            && !found.iter().any(|f: &ModelSet| f.dir == s.dir)
        {
            found.push(s);
        }
    };
    for root in roots {
        visit(root);
        let Ok(level1) = std::fs::read_dir(root) else {
            continue;
        };
        let mut dirs: Vec<PathBuf> = level1
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.is_dir())
            .collect();
        dirs.sort();
        for d in dirs {
            if d.extension().is_some_and(|e| e == "partial") {
                continue; // an interrupted training
            }
            visit(&d);
            if let Ok(level2) = std::fs::read_dir(&d) {
                let mut sub: Vec<PathBuf> = level2
                    .flatten()
                    .map(|e| e.path())
                    .filter(|p| p.is_dir())
                    .collect();
                sub.sort();
                for s in sub {
                    visit(&s);
                }
            }
        }
    }
    found
}

/// SHA-256 of a file, hex.
pub fn sha256_file(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let digest = Sha256::digest(&bytes);
    Ok(digest.iter().map(|b| format!("{b:02x}")).collect())
}

/// A loaded pair, registered in the store.
#[derive(Debug, Clone)]
pub struct LoadedModels {
    /// Where they came from.
    pub set: ModelSet,
    /// IDM + FDM, with the scoring they stamp on every w.
    pub scorer: Scorer,
    /// Store id of the IDM.
    pub idm_model_id: i64,
    /// Store id of the FDM.
    pub fdm_model_id: i64,
    /// Store id of the scoring (the pair with its sigma_w and norm).
    pub scoring_id: i64,
}

/// Register `scorer`'s scoring in `store` (with the pair's model ids); returns its id.
pub fn register_scoring(store: &mut Store, scorer: &Scorer, ids: (i64, i64)) -> Result<i64> {
    let dir = scorer.model_dir().map(|d| d.display().to_string());
    Ok(store.register_scoring(&NewScoring {
        scoring: scorer.scoring(),
        idm_model_id: Some(ids.0),
        fdm_model_id: Some(ids.1),
        model_dir: dir.as_deref(),
    })?)
}

/// Register the IDM and FDM in `dir` in `store` (by the hash of their record files);
/// returns their store ids.
pub fn register(store: &mut Store, dir: &Path, made_by: &str) -> Result<(i64, i64)> {
    let mut ids = [0i64; 2];
    for (i, (kind, store_kind)) in [
        (DynamicsKind::Idm, ModelKind::Idm),
        (DynamicsKind::Fdm, ModelKind::Fdm),
    ]
    .into_iter()
    .enumerate()
    {
        let (record, meta) = ModelSetDir::new(dir).model_paths(kind);
        ids[i] = store.register_model(&NewModel {
            kind: store_kind,
            path: record.display().to_string(),
            sha256: sha256_file(&record)?,
            config_json: std::fs::read_to_string(&meta)
                .with_context(|| format!("reading {}", meta.display()))?,
            made_by: made_by.to_owned(),
        })?;
    }
    Ok((ids[0], ids[1]))
}

/// Load `set` on `backend` and register both models in `store`.
pub fn load_and_register(
    set: &ModelSet,
    backend: &SelectedBackend,
    settings: FeasibilitySettings,
    store: &mut Store,
) -> Result<LoadedModels> {
    let scorer = Scorer::load(&ModelSetDir::new(&set.dir), settings, &backend.device)?;
    let ids = register(store, &set.dir, &set.made_by)?;
    let scoring_id = register_scoring(store, &scorer, ids)?;
    Ok(LoadedModels {
        set: set.clone(),
        scorer,
        idm_model_id: ids.0,
        fdm_model_id: ids.1,
        scoring_id,
    })
}
