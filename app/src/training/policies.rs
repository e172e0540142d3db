//! The policies job: for each participant, the four methods of the paper (FABCO, FABCO w/o
//! weighting, FABCO w/o FB, BCO) from that participant's accepted demonstrations in the store.
//! The loop over participants and methods is the pipeline's (`train_policy_set`, as in
//! `fabco study`). Every demonstration is scored again with the selected IDM / FDM (the same labels and w for
//! all four methods, whatever models scored it at the bench); the policies go into
//! `<models_dir>/job<id>-policies/<participant>/<method>/`, complete or not at all.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use fabco_hw::Demonstration;
use fabco_learning::backend::BackendChoice;
use fabco_learning::pipeline::{ModelSetDir, ParticipantDemonstrations, train_policy_set};
use fabco_learning::policy::LabelSource;
use fabco_learning::{
    FeasibilityModel, FeasibilityReport, FeasibilitySettings, Method, PolicySettings, SelectedBackend,
    StudyPreset,
};
use serde::{Deserialize, Serialize};

use super::{JobContext, JobEnd, JobEvent, JobProgress, TrainingJob};
use crate::domain::Condition;
use crate::store::{JobKind, StepRow, Store};

/// What a policies job trains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoliciesJobSettings {
    /// The study preset the policy sizes come from (`smoke`, `quick`, `paper`).
    pub preset: String,
    /// Network and training of every policy.
    pub policy: PolicySettings,
    /// Participants (store ids) to train for.
    pub participants: Vec<i64>,
    /// The IDM / FDM folder that labels and weights the demonstrations.
    pub dynamics_dir: PathBuf,
    /// Feasibility settings (σ, residual norm).
    pub feasibility: FeasibilitySettings,
}

impl PoliciesJobSettings {
    /// A study preset's policy sizes for `participants`, labelled by the models in `dynamics_dir`.
    pub fn from_preset(
        name: &str,
        participants: Vec<i64>,
        dynamics_dir: PathBuf,
        feasibility: FeasibilitySettings,
    ) -> Result<Self> {
        Ok(Self {
            preset: name.to_owned(),
            policy: StudyPreset::by_name(name)?.policy,
            participants,
            dynamics_dir,
            feasibility,
        })
    }

    /// Epochs of every policy together.
    pub fn total_epochs(&self) -> usize {
        self.participants.len() * Method::ALL.len() * self.policy.train.epochs
    }
}

/// Where a trained policy lies inside a job's folder.
pub fn policy_dir(job_dir: &Path, participant_code: &str, method: Method) -> PathBuf {
    job_dir.join(participant_code).join(method.slug())
}

/// A stored demonstration as the learning layer sees it.
pub fn demonstration_of(steps: &[StepRow], control_period_secs: f64) -> Demonstration {
    Demonstration {
        control_period_secs,
        time_secs: steps.iter().map(|s| s.time_s).collect(),
        interface: steps.iter().map(|s| s.interface).collect(),
        pipette: steps.iter().map(|s| s.pipette).collect(),
        gripper_opening_m: steps.iter().map(|s| s.gripper_opening_m).collect(),
        tracked: steps.iter().map(|s| s.tracked).collect(),
        stats: Default::default(),
    }
}

/// A participant's accepted demonstrations per condition, scored by `scorer`.
struct Scored {
    code: String,
    with_feedback: Vec<(Demonstration, FeasibilityReport)>,
    without_feedback: Vec<(Demonstration, FeasibilityReport)>,
}

fn load_scored(store: &Store, participant: i64, scorer: &FeasibilityModel, period_s: f64) -> Result<Scored> {
    let p = store.participant(participant)?;
    let mut out = Scored {
        code: p.code.clone(),
        with_feedback: Vec::new(),
        without_feedback: Vec::new(),
    };
    for (condition, row) in store.accepted_demonstrations(participant)? {
        let stored = store.load_demonstration(row.id)?;
        let demo = demonstration_of(&stored.steps, period_s);
        let report = scorer
            .score(&demo.interface, Some(&demo.tracked))
            .with_context(|| format!("scoring demonstration {} of {}", row.id, p.code))?;
        match condition {
            Condition::WithFeedback => out.with_feedback.push((demo, report)),
            Condition::WithoutFeedback => out.without_feedback.push((demo, report)),
        }
    }
    Ok(out)
}

/// Start a policies job. It records itself in the store at `store_path`.
pub fn spawn(
    settings: PoliciesJobSettings,
    store_path: PathBuf,
    models_dir: PathBuf,
    control_period_s: f64,
    choice: BackendChoice,
    repaint: impl Fn() + Send + Sync + 'static,
) -> Result<TrainingJob> {
    if settings.participants.is_empty() {
        bail!("choose at least one participant");
    }
    settings.policy.train.validate()?;
    let title = format!(
        "the four policies of {} participant(s), preset {}",
        settings.participants.len(),
        settings.preset
    );
    TrainingJob::spawn(
        "fabco-training-policies",
        JobKind::Policies,
        title,
        settings.total_epochs(),
        repaint,
        move |ctx| run(ctx, &settings, &store_path, &models_dir, control_period_s, choice),
    )
}

fn run(
    ctx: &JobContext,
    settings: &PoliciesJobSettings,
    store_path: &Path,
    models_dir: &Path,
    period_s: f64,
    choice: BackendChoice,
) -> JobEnd {
    let (mut store, selected, job_id) =
        match super::begin_job(ctx, store_path, choice, JobKind::Policies, settings) {
            Ok(v) => v,
            Err(end) => return end,
        };
    let final_dir = models_dir.join(format!("job{job_id}-policies"));
    let partial = models_dir.join(format!("job{job_id}-policies.partial"));
    let result = train(ctx, settings, &mut store, job_id, &selected, period_s, &partial)
        .and_then(|()| {
            std::fs::rename(&partial, &final_dir)
                .with_context(|| format!("renaming {} to {}", partial.display(), final_dir.display()))
        })
        .and_then(|()| register_policies(&mut store, &final_dir, job_id).map(|_| ()));
    super::end_job(ctx, &mut store, job_id, &partial, result.map(|()| final_dir))
}

/// Register every policy of a finished job's folder in the store's `models` table (by the hash
/// of its record, with its metadata), as the dynamics models are. Returns their ids.
pub fn register_policies(store: &mut Store, job_dir: &Path, job_id: i64) -> Result<Vec<i64>> {
    let mut ids = Vec::new();
    for code in super::evaluation::participants_in(job_dir) {
        for method in Method::ALL {
            let (record, meta) = fabco_learning::policy::policy_paths(&policy_dir(job_dir, &code, method));
            if !record.exists() {
                continue;
            }
            ids.push(store.register_model(&crate::store::NewModel {
                kind: crate::store::ModelKind::Policy,
                path: record.display().to_string(),
                sha256: crate::dynamics_models::sha256_file(&record)?,
                config_json:
                    std::fs::read_to_string(&meta).with_context(|| format!("reading {}", meta.display()))?,
                made_by: format!("policies job {job_id}: {code} {}", method.label()),
            })?);
        }
    }
    Ok(ids)
}

fn train(
    ctx: &JobContext,
    settings: &PoliciesJobSettings,
    store: &mut Store,
    job_id: i64,
    selected: &SelectedBackend,
    period_s: f64,
    partial: &Path,
) -> Result<()> {
    let (idm, fdm) = ModelSetDir::new(&settings.dynamics_dir).load_models(&selected.device)?;
    let scorer = FeasibilityModel::new(idm, fdm, settings.feasibility)?;
    let action_norm = scorer.idm().meta.normalization.action.clone();
    if partial.exists() {
        std::fs::remove_dir_all(partial).with_context(|| format!("removing {}", partial.display()))?;
    }
    let mut scored = Vec::with_capacity(settings.participants.len());
    for &participant in &settings.participants {
        ctx.send(JobEvent::Stage {
            text: format!("scoring the demonstrations of participant {participant}"),
            progress: 0.0,
        });
        scored.push(load_scored(store, participant, &scorer, period_s)?);
    }
    let participants: Vec<ParticipantDemonstrations<'_>> = scored
        .iter()
        .map(|s| ParticipantDemonstrations {
            participant: s.code.clone(),
            with_feedback: s.with_feedback.iter().map(|(d, r)| (d, r)).collect(),
            without_feedback: s.without_feedback.iter().map(|(d, r)| (d, r)).collect(),
        })
        .collect();
    let mut progress = JobProgress::new(ctx, store, job_id);
    let trained = train_policy_set(
        &participants,
        &settings.policy,
        LabelSource::Idm,
        &action_norm,
        selected,
        &mut progress,
        &mut |t| t.policy.save(&policy_dir(partial, t.participant, t.method)),
    );
    progress.finish(trained)
}
