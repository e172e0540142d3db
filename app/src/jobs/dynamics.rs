//! The dynamics job: collect random robot motion through the bench's `RobotArm` path (always
//! behind the safety layer; on an arm that needs the operator's go the pipeline refuses, as this
//! job cannot ask one yet), train the IDM and then the FDM with live epochs, and put the pair
//! into `<models_dir>/job<id>-<preset>-seed<seed>`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use fabco_hw::BenchConfig;
use fabco_learning::backend::BackendChoice;
use fabco_learning::pipeline::{DynamicsBuild, ModelSetDir, build_dynamics_set_into};
use fabco_learning::{DynamicsPreset, DynamicsPresetName};
use serde::{Deserialize, Serialize};

use super::{JobContext, JobEnd, JobProgress, TrainingJob};
use crate::store::JobKind;

/// What a dynamics job trains: a preset's sizes, as edited on the Training screen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DynamicsJobSettings {
    /// Trajectories, split, and the IDM's and FDM's networks and training.
    pub preset: DynamicsPreset,
    /// Seed of the robot-motion collection and of the split by trajectory.
    pub seed: u64,
}

impl Default for DynamicsJobSettings {
    /// The first start's job: the `starter` preset on the simulated bench, seed 0.
    fn default() -> Self {
        Self::from_preset(
            crate::starter_models::STARTER_PRESET,
            &BenchConfig::default_sim(),
            0,
        )
    }
}

impl DynamicsJobSettings {
    /// A preset's sizes unchanged, for robot data at the bench's control period.
    pub fn from_preset(name: DynamicsPresetName, bench: &BenchConfig, seed: u64) -> Self {
        Self {
            preset: name.preset().with_control_period(bench.arm.control_period_secs),
            seed,
        }
    }

    /// Epochs of both networks.
    pub fn total_epochs(&self) -> usize {
        self.preset.total_epochs()
    }

    /// True when the sizes are the named preset's (so the CLI makes the same models).
    pub fn is_unchanged_preset(&self, bench: &BenchConfig) -> bool {
        DynamicsPresetName::parse(&self.preset.name)
            .is_ok_and(|name| Self::from_preset(name, bench, self.seed) == *self)
    }

    /// Check what the form allows to be typed.
    pub fn validate(&self) -> Result<()> {
        let p = &self.preset;
        if p.trajectories < 2 {
            bail!("at least 2 trajectories are needed (one to validate on)");
        }
        for (what, s) in [("IDM", &p.idm), ("FDM", &p.fdm)] {
            if s.hidden.is_empty() || s.hidden.contains(&0) {
                bail!("the {what} needs at least one hidden layer, each wider than 0");
            }
            s.train
                .validate()
                .with_context(|| format!("the {what}'s training"))?;
        }
        Ok(())
    }

    fn made_by(&self, job_id: i64, bench: &BenchConfig) -> String {
        let p = &self.preset;
        let sizes = if self.is_unchanged_preset(bench) {
            format!(
                "preset `{}` (the same as `fabco collect --preset {0} --seed {1} && fabco train-dynamics --preset {0} --split-seed {1}`)",
                p.name, self.seed
            )
        } else {
            format!(
                "preset `{}` with sizes changed: IDM {:?} x {} epochs, FDM {:?} x {} epochs",
                p.name, p.idm.hidden, p.idm.train.epochs, p.fdm.hidden, p.fdm.train.epochs
            )
        };
        format!(
            "the app's Training screen, job {job_id}: {} random-motion trajectories on the {}, seed {}, {sizes}",
            p.trajectories,
            bench.robot.describe(),
            self.seed
        )
    }
}

/// The name of a job's model-set folder (before [`super::claim_job_folders`] makes it unique).
fn folder_name(job_id: i64, s: &DynamicsJobSettings) -> String {
    format!("job{job_id}-{}-seed{}", s.preset.name, s.seed)
}

/// Start a dynamics job. It records itself in the store at `store_path`.
pub fn spawn(
    settings: DynamicsJobSettings,
    bench: BenchConfig,
    store_path: PathBuf,
    models_dir: PathBuf,
    choice: BackendChoice,
    repaint: impl Fn() + Send + Sync + 'static,
) -> Result<TrainingJob> {
    settings.validate()?;
    let title = format!(
        "dynamics models: preset {}, {} trajectories, seed {}",
        settings.preset.name, settings.preset.trajectories, settings.seed
    );
    TrainingJob::spawn(
        "fabco-training-dynamics",
        JobKind::Dynamics,
        title,
        settings.total_epochs(),
        repaint,
        move |ctx| run(ctx, &settings, &bench, &store_path, &models_dir, choice),
    )
}

fn run(
    ctx: &JobContext,
    settings: &DynamicsJobSettings,
    bench: &BenchConfig,
    store_path: &Path,
    models_dir: &Path,
    choice: BackendChoice,
) -> JobEnd {
    let (mut store, selected, job_id) =
        match super::begin_job(ctx, store_path, choice, JobKind::Dynamics, settings) {
            Ok(v) => v,
            Err(end) => return end,
        };
    let build = DynamicsBuild {
        preset: settings.preset.clone(),
        collection_seed: settings.seed,
        split_seed: settings.seed,
    };
    let made_by = settings.made_by(job_id, bench);
    super::run_in_job_folder(
        ctx,
        &mut store,
        job_id,
        models_dir,
        &folder_name(job_id, settings),
        |store, partial| {
            let mut progress = JobProgress::new(ctx, store, job_id);
            let built = build_dynamics_set_into(
                bench,
                &build,
                &selected,
                &mut progress,
                &ModelSetDir::new(partial),
                &made_by,
            );
            progress.finish(built).map(|_set| ())
        },
        |_, _| Ok(()),
    )
}
