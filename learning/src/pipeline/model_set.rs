//! One folder per model set: the IDM and FDM (`idm.{bpk,json}`, `fdm.{bpk,json}`), the robot
//! motion they were trained on (`robot_motion.csv`, when kept inside), and one manifest
//! (`model_set.json`) that says what made them, how the data was split and the cache key they
//! were made from. [`ModelSetDir`] is the only code that knows this layout.
//!
//! Folders of the older conventions are still read: `provenance.json` (what made them),
//! `split.json` (`fabco train-dynamics`'s split) and `study_dynamics_key.json` (`fabco study`'s
//! cache key) are composed into the same manifest; `fabco upgrade-models DIR` rewrites them as
//! one `model_set.json`.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::data::RobotDataset;
use crate::dynamics::{DynamicsKind, DynamicsModel, model_paths};
use crate::error::{LearningError, LearningResult, io_err};

/// The manifest's file name.
pub const MANIFEST_FILE: &str = "model_set.json";
/// The robot motion kept inside the folder.
pub const ROBOT_MOTION_FILE: &str = "robot_motion.csv";
/// Older convention: what made the models.
pub const LEGACY_PROVENANCE_FILE: &str = "provenance.json";
/// Older convention: `fabco train-dynamics`'s split.
pub const LEGACY_SPLIT_FILE: &str = "split.json";
/// Older convention: `fabco study`'s cache key.
pub const LEGACY_CACHE_KEY_FILE: &str = "study_dynamics_key.json";
/// The manifest's format version.
pub const MANIFEST_VERSION: u32 = 1;

/// How the robot data was split by trajectory for training and validation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SplitRecord {
    /// Fraction of the trajectories held out.
    pub validation_fraction: f64,
    /// Seed of the split.
    pub seed: u64,
    /// Trajectories trained on.
    pub train_trajectories: usize,
    /// Trajectories held out.
    pub validation_trajectories: usize,
}

/// What `model_set.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelSetManifest {
    /// [`MANIFEST_VERSION`].
    pub format_version: u32,
    /// The command line (or the app's words) that made the models; `None` when not recorded.
    pub made_by: Option<String>,
    /// The key the models were made from (bench, dynamics preset, seed), for caches that reuse
    /// them while it is the same.
    pub cache_key: Option<String>,
    /// The split by trajectory the models were trained and validated on.
    pub split: Option<SplitRecord>,
    /// The robot motion they were trained on: [`ROBOT_MOTION_FILE`] inside the folder, or a
    /// path outside it (as given to `fabco train-dynamics`).
    pub robot_motion: Option<PathBuf>,
}

impl ModelSetManifest {
    /// A manifest of the current version.
    pub fn new(made_by: impl Into<String>) -> Self {
        Self {
            format_version: MANIFEST_VERSION,
            made_by: Some(made_by.into()),
            cache_key: None,
            split: None,
            robot_motion: None,
        }
    }

    /// What made the models, or words saying it is not recorded.
    pub fn made_by_or_unknown(&self) -> String {
        self.made_by
            .clone()
            .unwrap_or_else(|| "not recorded (no provenance beside the models)".to_owned())
    }
}

/// Where a manifest came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ManifestSource {
    /// `model_set.json`.
    Current,
    /// Composed from the older files.
    Legacy,
    /// Neither: a folder with models and nothing else.
    None,
}

/// A model-set folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelSetDir {
    dir: PathBuf,
}

impl ModelSetDir {
    /// The folder at `dir` (nothing is read yet).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self { dir: dir.into() }
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// The record and metadata files of one model.
    pub fn model_paths(&self, kind: DynamicsKind) -> (PathBuf, PathBuf) {
        model_paths(&self.dir, kind)
    }

    /// The robot motion kept inside the folder.
    pub fn robot_motion_path(&self) -> PathBuf {
        self.dir.join(ROBOT_MOTION_FILE)
    }

    /// The manifest file.
    pub fn manifest_path(&self) -> PathBuf {
        self.dir.join(MANIFEST_FILE)
    }

    /// True when both models' record and metadata files are there.
    pub fn has_models(&self) -> bool {
        [DynamicsKind::Idm, DynamicsKind::Fdm].into_iter().all(|k| {
            let (record, meta) = self.model_paths(k);
            record.is_file() && meta.is_file()
        })
    }

    /// The manifest: `model_set.json`, else one composed from the older files, else an empty
    /// one. A file that is there but does not parse is an error naming it.
    pub fn read_manifest(&self) -> LearningResult<(ModelSetManifest, ManifestSource)> {
        let path = self.manifest_path();
        if path.exists() {
            let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
            let m: ModelSetManifest = serde_json::from_str(&text).map_err(|e| malformed(&path, &e))?;
            if m.format_version != MANIFEST_VERSION {
                return Err(malformed(
                    &path,
                    &format!(
                        "format version {} (expected {MANIFEST_VERSION})",
                        m.format_version
                    ),
                ));
            }
            return Ok((m, ManifestSource::Current));
        }
        let mut m = ModelSetManifest {
            format_version: MANIFEST_VERSION,
            made_by: None,
            cache_key: None,
            split: None,
            robot_motion: None,
        };
        let mut legacy = false;
        let provenance = self.dir.join(LEGACY_PROVENANCE_FILE);
        if provenance.exists() {
            #[derive(Deserialize)]
            struct Provenance {
                made_by: String,
            }
            let text = std::fs::read_to_string(&provenance).map_err(io_err(&provenance))?;
            let p: Provenance = serde_json::from_str(&text).map_err(|e| malformed(&provenance, &e))?;
            m.made_by = Some(p.made_by);
            legacy = true;
        }
        let split = self.dir.join(LEGACY_SPLIT_FILE);
        if split.exists() {
            let text = std::fs::read_to_string(&split).map_err(io_err(&split))?;
            m.split = Some(serde_json::from_str(&text).map_err(|e| malformed(&split, &e))?);
            legacy = true;
        }
        let key = self.dir.join(LEGACY_CACHE_KEY_FILE);
        if key.exists() {
            m.cache_key = Some(std::fs::read_to_string(&key).map_err(io_err(&key))?);
            legacy = true;
        }
        if self.robot_motion_path().is_file() {
            m.robot_motion = Some(PathBuf::from(ROBOT_MOTION_FILE));
        }
        let source = if legacy {
            ManifestSource::Legacy
        } else {
            ManifestSource::None
        };
        Ok((m, source))
    }

    /// Write the manifest (to a temporary file, then renamed into place) and remove the older
    /// convention's files, which it replaces.
    pub fn write_manifest(&self, m: &ModelSetManifest) -> LearningResult<()> {
        let path = self.manifest_path();
        let text = serde_json::to_string_pretty(m).map_err(|e| malformed(&path, &e))?;
        crate::error::write_atomically(&path, text.as_bytes())?;
        for old in [LEGACY_PROVENANCE_FILE, LEGACY_SPLIT_FILE, LEGACY_CACHE_KEY_FILE] {
            let p = self.dir.join(old);
            if p.exists() {
                std::fs::remove_file(&p).map_err(io_err(&p))?;
            }
        }
        Ok(())
    }

    /// Rewrite a folder of the older conventions as one `model_set.json`; returns false when
    /// there was nothing to rewrite.
    pub fn upgrade(&self) -> LearningResult<bool> {
        let (m, source) = self.read_manifest()?;
        if source != ManifestSource::Legacy {
            return Ok(false);
        }
        self.write_manifest(&m)?;
        Ok(true)
    }

    /// Load both models on `device`.
    pub fn load_models(
        &self,
        device: &burn::tensor::Device,
    ) -> LearningResult<(DynamicsModel, DynamicsModel)> {
        Ok((
            DynamicsModel::load(&self.dir, DynamicsKind::Idm, device)?,
            DynamicsModel::load(&self.dir, DynamicsKind::Fdm, device)?,
        ))
    }

    /// The robot motion the manifest names (relative paths are inside the folder); an error
    /// when it names none.
    pub fn load_robot_motion(&self, m: &ModelSetManifest) -> LearningResult<RobotDataset> {
        let Some(p) = &m.robot_motion else {
            return Err(LearningError::NotEnoughData(format!(
                "{} does not say which robot motion its models were trained on",
                self.dir.display()
            )));
        };
        let path = if p.is_absolute() {
            p.clone()
        } else {
            self.dir.join(p)
        };
        RobotDataset::load_csv(&path)
    }

    /// The robot motion held out from the models' training, split again as the manifest
    /// records (what sigma_w is calibrated on); an error when the manifest records no split.
    pub fn held_out_robot_motion(&self) -> LearningResult<Vec<fabco_hw::RobotTrajectory>> {
        let (m, _) = self.read_manifest()?;
        let Some(split) = m.split.clone() else {
            return Err(LearningError::NotEnoughData(format!(
                "{} does not record how its robot motion was split, so its held-out motion is unknown",
                self.dir.display()
            )));
        };
        let data = self.load_robot_motion(&m)?;
        Ok(data.split(split.validation_fraction, split.seed)?.1)
    }

    /// The models and their robot data when the folder was made from `key`; `None` (and a
    /// warning when the files are there but unusable) otherwise.
    pub fn cached(
        &self,
        key: &str,
        device: &burn::tensor::Device,
    ) -> Option<(DynamicsModel, DynamicsModel, RobotDataset)> {
        let load = || -> LearningResult<Option<_>> {
            let (m, _) = self.read_manifest()?;
            if m.cache_key.as_deref() != Some(key) {
                return Ok(None);
            }
            let (idm, fdm) = self.load_models(device)?;
            Ok(Some((idm, fdm, self.load_robot_motion(&m)?)))
        };
        match load() {
            Ok(v) => v,
            Err(e) => {
                log::warn!(
                    "model set {} unusable as a cache ({e}); retraining",
                    self.dir.display()
                );
                None
            }
        }
    }
}

fn malformed(path: &Path, e: &dyn std::fmt::Display) -> LearningError {
    LearningError::Malformed {
        path: path.display().to_string(),
        record: 0,
        reason: e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn legacy_files_compose_into_one_manifest_and_upgrade_rewrites_them() -> LearningResult<()> {
        let dir = tempfile::tempdir().map_err(io_err(Path::new("tmp")))?;
        let set = ModelSetDir::new(dir.path());
        assert_eq!(set.read_manifest()?.1, ManifestSource::None);
        std::fs::write(
            dir.path().join(LEGACY_PROVENANCE_FILE),
            r#"{"made_by":"fabco study"}"#,
        )
        .map_err(io_err(dir.path()))?;
        std::fs::write(dir.path().join(LEGACY_CACHE_KEY_FILE), "{\"seed\":3}").map_err(io_err(dir.path()))?;
        std::fs::write(
            dir.path().join(LEGACY_SPLIT_FILE),
            r#"{"validation_fraction":0.2,"seed":1,"train_trajectories":8,"validation_trajectories":2}"#,
        )
        .map_err(io_err(dir.path()))?;
        let (m, source) = set.read_manifest()?;
        assert_eq!(source, ManifestSource::Legacy);
        assert_eq!(m.made_by.as_deref(), Some("fabco study"));
        assert_eq!(m.cache_key.as_deref(), Some("{\"seed\":3}"));
        assert_eq!(m.split.as_ref().map(|s| s.train_trajectories), Some(8));
        assert!(set.upgrade()?);
        assert!(!dir.path().join(LEGACY_SPLIT_FILE).exists());
        let (again, source) = set.read_manifest()?;
        assert_eq!(source, ManifestSource::Current);
        assert_eq!(again, m);
        assert!(!set.upgrade()?, "nothing left to rewrite");
        Ok(())
    }

    #[test]
    fn a_corrupt_manifest_is_an_error_naming_it() -> LearningResult<()> {
        let dir = tempfile::tempdir().map_err(io_err(Path::new("tmp")))?;
        std::fs::write(dir.path().join(MANIFEST_FILE), "{ not json").map_err(io_err(dir.path()))?;
        let e = ModelSetDir::new(dir.path())
            .read_manifest()
            .err()
            .map(|e| e.to_string());
        assert!(e.is_some_and(|e| e.contains(MANIFEST_FILE)));
        Ok(())
    }
}
