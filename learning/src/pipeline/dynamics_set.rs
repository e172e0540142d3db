//! Robot motion → split by trajectory → IDM, then FDM → a model-set folder. The study, the
//! app's dynamics job and `fabco collect` / `fabco train-dynamics` all run these functions.

use std::path::Path;

use fabco_hw::{BenchConfig, RandomMotion, RobotArm, RobotTrajectory, open_bench};

use super::model_set::{ModelSetDir, ModelSetManifest, ROBOT_MOTION_FILE, SplitRecord};
use super::progress::PipelineProgress;
use crate::backend::SelectedBackend;
use crate::collect::collect_random_motion_while;
use crate::data::RobotDataset;
use crate::dynamics::{DynamicsKind, DynamicsModel};
use crate::error::{LearningError, LearningResult};
use crate::presets::DynamicsPreset;

/// Share of a whole build's progress given to collecting robot motion (about its share of the
/// time on two cores); the epochs share the rest.
const COLLECT_SHARE: f32 = 0.15;

/// What a dynamics build makes: a preset's sizes (with any edits), the seed of the robot-motion
/// collection and the seed of the split by trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicsBuild {
    /// Trajectories, split fraction, the IDM's and FDM's networks and training.
    pub preset: DynamicsPreset,
    /// Seed of the random motion.
    pub collection_seed: u64,
    /// Seed of the split by trajectory.
    pub split_seed: u64,
}

impl DynamicsBuild {
    /// The cache key of models made on `bench` with one `seed` for collection and split (the
    /// study's convention).
    pub fn cache_key(bench: &BenchConfig, preset: &DynamicsPreset, seed: u64) -> String {
        serde_json::json!({ "bench": bench, "dynamics": preset, "seed": seed }).to_string()
    }
}

/// A trained pair with the data and split it came from.
#[derive(Debug)]
pub struct DynamicsSet {
    /// The inverse dynamics model.
    pub idm: DynamicsModel,
    /// The forward dynamics model.
    pub fdm: DynamicsModel,
    /// All robot motion.
    pub data: RobotDataset,
    /// The split.
    pub split: SplitRecord,
    /// Trajectories trained on.
    pub train: Vec<RobotTrajectory>,
    /// Trajectories held out.
    pub validation: Vec<RobotTrajectory>,
}

impl DynamicsSet {
    /// A set read back from a folder (a cache hit), split again as recorded.
    pub fn from_parts(
        idm: DynamicsModel,
        fdm: DynamicsModel,
        data: RobotDataset,
        validation_fraction: f64,
        split_seed: u64,
    ) -> LearningResult<Self> {
        let (train, validation) = data.split(validation_fraction, split_seed)?;
        Ok(Self {
            idm,
            fdm,
            split: split_record(validation_fraction, split_seed, &train, &validation),
            data,
            train,
            validation,
        })
    }

    /// Write the models, the robot motion (inside the folder) and the manifest into `dir`
    /// (created when missing).
    pub fn save(&self, dir: &ModelSetDir, made_by: &str, cache_key: Option<String>) -> LearningResult<()> {
        self.save_models(dir)?;
        self.data.save_csv(&dir.robot_motion_path())?;
        let mut m = self.manifest(made_by);
        m.cache_key = cache_key;
        m.robot_motion = Some(ROBOT_MOTION_FILE.into());
        dir.write_manifest(&m)
    }

    /// Write the models and the manifest into `dir`, naming `robot_motion` (a file outside the
    /// folder, left where it is) as their data.
    pub fn save_beside_data(
        &self,
        dir: &ModelSetDir,
        made_by: &str,
        robot_motion: &Path,
    ) -> LearningResult<()> {
        self.save_models(dir)?;
        let mut m = self.manifest(made_by);
        m.robot_motion = Some(robot_motion.to_path_buf());
        dir.write_manifest(&m)
    }

    fn save_models(&self, dir: &ModelSetDir) -> LearningResult<()> {
        std::fs::create_dir_all(dir.path()).map_err(crate::error::io_err(dir.path()))?;
        self.idm.save(dir.path())?;
        self.fdm.save(dir.path())
    }

    fn manifest(&self, made_by: &str) -> ModelSetManifest {
        let mut m = ModelSetManifest::new(made_by);
        m.split = Some(self.split.clone());
        m
    }
}

fn split_record(
    validation_fraction: f64,
    seed: u64,
    train: &[RobotTrajectory],
    validation: &[RobotTrajectory],
) -> SplitRecord {
    SplitRecord {
        validation_fraction,
        seed,
        train_trajectories: train.len(),
        validation_trajectories: validation.len(),
    }
}

/// What random motion on `bench` does, in words for the operator's go.
pub fn robot_motion_words(bench: &BenchConfig, trajectories: usize) -> String {
    let motion = &bench.random_motion;
    let secs = trajectories as f64 * motion.samples_per_trajectory as f64 * bench.arm.control_period_secs;
    let size = bench.workspace.size_m.map(|m| m * 1000.0);
    format!(
        "{}: {trajectories} random-motion trajectories (about {:.0} min of motion, each after a move to its first waypoint) \
         inside the {:.0} x {:.0} x {:.0} mm workspace box at up to {:.2} m/s and {:.1} rad/s",
        bench.robot.describe(),
        secs / 60.0,
        size[0],
        size[1],
        size[2],
        bench.arm.tcp_speed_limit_mps,
        bench.arm.tcp_angular_speed_limit_radps,
    )
}

/// Collect `trajectories` random-motion trajectories on the bench's arm (always behind its
/// safety layer; on an arm that needs an operator's go, only after
/// [`PipelineProgress::robot_motion_go`], and stopping after the trajectory in progress once
/// [`PipelineProgress::cancelled`]). Progress goes from 0 to `share` of the caller's whole.
pub fn collect_robot_motion(
    bench: &BenchConfig,
    trajectories: usize,
    seed: u64,
    share: f32,
    progress: &mut dyn PipelineProgress,
) -> LearningResult<RobotDataset> {
    if bench.robot.capabilities().needs_operator_go {
        let what = robot_motion_words(bench, trajectories);
        progress
            .robot_motion_go(&what)
            .map_err(|reason| LearningError::NoOperatorGo {
                arm: bench.robot.describe(),
                reason,
            })?;
    }
    let mut arm = open_bench(bench)?;
    progress.stage(
        &format!(
            "collecting {trajectories} random-motion trajectories on the {}",
            arm.name()
        ),
        0.0,
    );
    let data = collect_random_motion_while(
        &mut arm,
        &RandomMotion::new(bench),
        trajectories,
        seed,
        &mut |done| {
            progress.collected(
                done,
                trajectories,
                share * done as f32 / trajectories.max(1) as f32,
            );
            !progress.cancelled()
        },
    )?;
    if progress.cancelled() {
        // `after_epoch` counts the trajectories collected before the stop.
        return Err(LearningError::Cancelled {
            after_epoch: data.trajectories.len(),
            epochs: trajectories,
        });
    }
    Ok(data)
}

/// Split `data` by trajectory and train the IDM, then the FDM. Progress goes from `from` to 1.
pub fn train_dynamics_pair(
    data: RobotDataset,
    preset: &DynamicsPreset,
    split_seed: u64,
    backend: &SelectedBackend,
    from: f32,
    progress: &mut dyn PipelineProgress,
) -> LearningResult<DynamicsSet> {
    let (train, validation) = data.split(preset.validation_fraction, split_seed)?;
    let all_epochs = preset.total_epochs().max(1) as f32;
    let mut train_one =
        |kind: DynamicsKind, settings: &crate::dynamics::DynamicsSettings, epochs_before: usize| {
            let what = kind.stem().to_uppercase();
            progress.stage(
                &format!("training the {what}"),
                from + (1.0 - from) * epochs_before as f32 / all_epochs,
            );
            DynamicsModel::train(kind, &train, &validation, settings, backend, &mut |r| {
                let fraction = from + (1.0 - from) * (epochs_before + r.epoch) as f32 / all_epochs;
                progress.epoch(&what, r, fraction)
            })
        };
    let idm = train_one(DynamicsKind::Idm, &preset.idm, 0)?;
    let fdm = train_one(DynamicsKind::Fdm, &preset.fdm, preset.idm.train.epochs)?;
    Ok(DynamicsSet {
        idm,
        fdm,
        split: split_record(preset.validation_fraction, split_seed, &train, &validation),
        data,
        train,
        validation,
    })
}

/// The whole build written into `dir` as it goes: the folder is created first, the robot
/// motion is written as soon as it is collected, then the models and the manifest once both
/// are trained. A build cut off half-way (killed, cancelled) leaves a folder without a
/// manifest, which no reader takes for a model set; callers build into a `.partial` folder and
/// rename it when this returns.
pub fn build_dynamics_set_into(
    bench: &BenchConfig,
    build: &DynamicsBuild,
    backend: &SelectedBackend,
    progress: &mut dyn PipelineProgress,
    dir: &ModelSetDir,
    made_by: &str,
) -> LearningResult<DynamicsSet> {
    std::fs::create_dir_all(dir.path()).map_err(crate::error::io_err(dir.path()))?;
    let data = collect_for(bench, build, progress)?;
    data.save_csv(&dir.robot_motion_path())?;
    let set = train_for(data, build, backend, progress)?;
    set.save_models(dir)?;
    let mut m = set.manifest(made_by);
    m.robot_motion = Some(ROBOT_MOTION_FILE.into());
    dir.write_manifest(&m)?;
    Ok(set)
}

/// The dynamics set of `preset` with one `seed` for collection and split (the study's and the
/// experiment's convention), read from `cache` when its manifest has this build's key, else
/// built and, when `cache` is given, saved there with the key. The flag is true on a cache hit.
pub fn cached_dynamics_set(
    bench: &BenchConfig,
    preset: &DynamicsPreset,
    seed: u64,
    backend: &SelectedBackend,
    progress: &mut dyn PipelineProgress,
    cache: Option<&ModelSetDir>,
    made_by: &str,
) -> LearningResult<(DynamicsSet, bool)> {
    let key = DynamicsBuild::cache_key(bench, preset, seed);
    if let Some((idm, fdm, data)) = cache.and_then(|dir| dir.cached(&key, &backend.device)) {
        progress.stage("reusing the cached robot data and IDM/FDM", 1.0);
        let set = DynamicsSet::from_parts(idm, fdm, data, preset.validation_fraction, seed)?;
        return Ok((set, true));
    }
    let build = DynamicsBuild {
        preset: preset.clone(),
        collection_seed: seed,
        split_seed: seed,
    };
    let set = build_dynamics_set(bench, &build, backend, progress)?;
    if let Some(dir) = cache {
        set.save(dir, made_by, Some(key))?;
    }
    Ok((set, false))
}

/// The whole build: collect robot motion on `bench`, split it, train the IDM and the FDM.
pub fn build_dynamics_set(
    bench: &BenchConfig,
    build: &DynamicsBuild,
    backend: &SelectedBackend,
    progress: &mut dyn PipelineProgress,
) -> LearningResult<DynamicsSet> {
    let data = collect_for(bench, build, progress)?;
    train_for(data, build, backend, progress)
}

fn collect_for(
    bench: &BenchConfig,
    build: &DynamicsBuild,
    progress: &mut dyn PipelineProgress,
) -> LearningResult<RobotDataset> {
    collect_robot_motion(
        bench,
        build.preset.trajectories,
        build.collection_seed,
        COLLECT_SHARE,
        progress,
    )
}

fn train_for(
    data: RobotDataset,
    build: &DynamicsBuild,
    backend: &SelectedBackend,
    progress: &mut dyn PipelineProgress,
) -> LearningResult<DynamicsSet> {
    train_dynamics_pair(
        data,
        &build.preset,
        build.split_seed,
        backend,
        COLLECT_SHARE,
        progress,
    )
}
