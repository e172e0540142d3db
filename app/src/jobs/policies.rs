//! The policies job: for each participant, the four methods of the paper (FABCO, FABCO w/o
//! weighting, FABCO w/o FB, BCO) from that participant's accepted demonstrations in the store.
//! The loop over participants and methods is the pipeline's (`train_policy_set`, as in
//! `fabco study`). Every demonstration is taken under the job's scoring (the selected IDM / FDM
//! with its sigma_w and norm): a demonstration the bench scored with exactly that scoring keeps
//! its stored w, any other is scored again by the pipeline's scoring stage; the job's scoring and
//! every demonstration's scores under it are recorded in the store before any policy trains, so
//! the report can show the w the policies learned from. The same labels and w serve all four
//! methods; the policies go into `<models_dir>/job<id>-policies/<participant>/<method>/`,
//! complete or not at all, each recording its scoring in its metadata.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use fabco_hw::Demonstration;
use fabco_learning::backend::BackendChoice;
use fabco_learning::pipeline::{
    ModelSetDir, ParticipantDemonstrations, PoseSequence, Scorer, score_or_reuse, train_policy_set,
};
use fabco_learning::policy::LabelSource;
use fabco_learning::{
    FeasibilityReport, FeasibilitySettings, Method, PolicySettings, SelectedBackend, StudyPresetName,
};
use serde::{Deserialize, Serialize};

use super::{JobContext, JobEnd, JobEvent, JobProgress, TrainingJob};
use crate::domain::Condition;
use crate::store::{JobKind, StepRow, Store};

/// What a policies job trains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoliciesJobSettings {
    /// The study preset the policy sizes come from (stored as `smoke`, `quick`, `paper`).
    pub preset: StudyPresetName,
    /// Network and training of every policy.
    pub policy: PolicySettings,
    /// Participants (store ids) to train for.
    pub participants: Vec<i64>,
    /// The IDM / FDM folder that labels and weights the demonstrations.
    pub dynamics_dir: PathBuf,
    /// Feasibility settings (σ, residual norm).
    pub feasibility: FeasibilitySettings,
    /// How FABCO and FABCO w/o FB weight their rows (jobs written before it: w, the paper's).
    #[serde(default)]
    pub weighting: fabco_learning::WeightingRule,
}

impl Default for PoliciesJobSettings {
    /// The Training screen's first choice: the `smoke` study preset's policy sizes, no
    /// participants yet and no IDM / FDM folder chosen (`dynamics_dir` empty: set it before the
    /// job starts), the default feasibility settings and the paper's weighting.
    fn default() -> Self {
        Self::from_preset(
            StudyPresetName::Smoke,
            Vec::new(),
            PathBuf::new(),
            FeasibilitySettings::default(),
        )
    }
}

impl PoliciesJobSettings {
    /// A study preset's policy sizes for `participants`, labelled by the models in `dynamics_dir`.
    pub fn from_preset(
        preset: StudyPresetName,
        participants: Vec<i64>,
        dynamics_dir: PathBuf,
        feasibility: FeasibilitySettings,
    ) -> Self {
        Self {
            preset,
            policy: preset.preset().policy,
            participants,
            dynamics_dir,
            feasibility,
            weighting: fabco_learning::WeightingRule::default(),
        }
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

/// The participants with a policy folder in `dir` (sorted).
pub fn participants_in(dir: &Path) -> Vec<String> {
    let mut out: Vec<String> = std::fs::read_dir(dir)
        .map(|r| {
            r.flatten()
                .filter(|e| e.path().is_dir())
                .filter_map(|e| e.file_name().to_str().map(str::to_owned))
                .collect()
        })
        .unwrap_or_default();
    out.sort();
    out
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

/// A participant's accepted demonstrations per condition, under the job's scoring.
struct Scored {
    code: String,
    with_feedback: Vec<(Demonstration, FeasibilityReport)>,
    without_feedback: Vec<(Demonstration, FeasibilityReport)>,
}

/// One accepted demonstration as stored, with its bench scoring.
struct Loaded {
    id: i64,
    condition: Condition,
    demo: Demonstration,
    stored: Option<FeasibilityReport>,
}

/// The accepted demonstrations of `participant` under `scorer`'s scoring, recorded in the store
/// as scores of the store's scoring `scoring_id` (in one transaction).
fn load_scored(
    store: &mut Store,
    participant: i64,
    scorer: &Scorer,
    scoring_id: i64,
    period_s: f64,
) -> Result<Scored> {
    let p = store.participant(participant)?;
    let scorings = store.scorings()?;
    let mut loaded = Vec::new();
    for (condition, row) in store.accepted_demonstrations(participant)? {
        let stored = store.load_demonstration(row.id)?;
        let bench_scoring = row
            .scoring_id
            .and_then(|id| scorings.iter().find(|s| s.id == id))
            .map(|s| s.scoring.clone());
        loaded.push(Loaded {
            id: row.id,
            condition,
            demo: demonstration_of(&stored.steps, period_s),
            stored: bench_scoring.and_then(|s| stored.stored_report(&s)),
        });
    }
    let seqs: Vec<(PoseSequence<'_>, Option<&FeasibilityReport>)> = loaded
        .iter()
        .map(|l| ((&l.demo).into(), l.stored.as_ref()))
        .collect();
    let rescored =
        score_or_reuse(scorer, &seqs).with_context(|| format!("scoring the demonstrations of {}", p.code))?;
    log::info!(
        "{}: {} demonstrations under {}, {} kept as the bench scored them",
        p.code,
        loaded.len(),
        scorer.scoring().describe(),
        rescored.reused
    );
    let ids: Vec<(i64, &FeasibilityReport)> = loaded.iter().map(|l| l.id).zip(&rescored.reports).collect();
    store.record_scores(scoring_id, &ids)?;
    let mut out = Scored {
        code: p.code.clone(),
        with_feedback: Vec::new(),
        without_feedback: Vec::new(),
    };
    for (l, report) in loaded.into_iter().zip(rescored.reports) {
        match l.condition {
            Condition::WithFeedback => out.with_feedback.push((l.demo, report)),
            Condition::WithoutFeedback => out.without_feedback.push((l.demo, report)),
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
    super::run_in_job_folder(
        ctx,
        &mut store,
        job_id,
        models_dir,
        &format!("job{job_id}-policies"),
        |store, partial| train(ctx, settings, store, job_id, &selected, period_s, partial),
        |store, dir| register_policies(store, dir, job_id).map(|_| ()),
    )
}

/// Register every policy of a finished job's folder in the store's `models` table (by the hash
/// of its record, with its metadata), as the dynamics models are. Returns their ids.
pub fn register_policies(store: &mut Store, job_dir: &Path, job_id: i64) -> Result<Vec<i64>> {
    let mut ids = Vec::new();
    for code in participants_in(job_dir) {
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
    let scorer = Scorer::load(
        &ModelSetDir::new(&settings.dynamics_dir),
        settings.feasibility,
        &selected.device,
    )?;
    let ids =
        crate::dynamics_models::register(store, &settings.dynamics_dir, &format!("policies job {job_id}"))?;
    let scoring_id = crate::dynamics_models::register_scoring(store, &scorer, ids)?;
    store.set_job_scoring(job_id, scoring_id)?;
    let action_norm = scorer.idm().meta.normalization.action.clone();
    let mut scored = Vec::with_capacity(settings.participants.len());
    for &participant in &settings.participants {
        ctx.send(JobEvent::Stage {
            text: format!("scoring the demonstrations of participant {participant}"),
            progress: 0.0,
        });
        scored.push(load_scored(store, participant, &scorer, scoring_id, period_s)?);
    }
    settings.weighting.validate()?;
    if settings.weighting.needs_calibration() {
        let held_out = ModelSetDir::new(&settings.dynamics_dir).held_out_robot_motion()?;
        let calibrated = scorer.calibrate_sigma_w(&held_out, 0.95, 0.5)?.sigma_w;
        let from = scorer.settings().sigma_w;
        for s in &mut scored {
            for (_, r) in s.with_feedback.iter_mut().chain(s.without_feedback.iter_mut()) {
                *r = r.at_sigma_w(from, calibrated)?;
            }
        }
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
        &fabco_learning::pipeline::PolicySetSettings {
            policy: &settings.policy,
            weighting: &settings.weighting,
            labels: LabelSource::Idm,
        },
        &action_norm,
        selected,
        &mut progress,
        &mut |t| t.policy.save(&policy_dir(partial, t.participant, t.method)),
    );
    progress.finish(trained)
}
