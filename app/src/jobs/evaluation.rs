//! The evaluation job: every policy of a finished policies job rolled out on the simulated
//! bench from the same seeded starts (the pipeline's `PairedTrials`, as in `fabco study`), every
//! command through the safety layer; each policy's rollouts committed to the store as one transaction. On a UR5e
//! bench the trials run one by one on the arm, each after the operator's go in the window
//! ([`super::operator`]); any key stops a trial.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use fabco_hw::BenchConfig;
use fabco_learning::backend::BackendChoice;
use fabco_learning::pipeline::PairedTrials;
use fabco_learning::{EvalProgress, LearningError, Method, Policy, SelectedBackend};
use serde::{Deserialize, Serialize};

use super::operator::OperatorPanel;
use super::policies::policy_dir;
use super::{JobContext, JobEnd, JobEvent, TrainingJob};
use crate::store::{JobKind, Store};

/// What an evaluation job rolls out.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvaluationSettings {
    /// The policies job whose policies are evaluated.
    pub policies_job: i64,
    /// Its folder (`<participant>/<method>/policy.*`).
    pub policies_dir: PathBuf,
    /// Participant codes, as in that folder.
    pub participants: Vec<String>,
    /// Trials per policy (paper: 30).
    pub trials: usize,
    /// Seed of the starts and of the tracking noise.
    pub seed: u64,
}

/// Start an evaluation job. It records itself in the store at `store_path`.
pub fn spawn(
    settings: EvaluationSettings,
    bench: BenchConfig,
    store_path: PathBuf,
    choice: BackendChoice,
    operator: Arc<OperatorPanel>,
    repaint: impl Fn() + Send + Sync + 'static,
) -> Result<TrainingJob> {
    if settings.participants.is_empty() {
        bail!(
            "the policies job {} has no participant's policies",
            settings.policies_job
        );
    }
    if settings.trials == 0 {
        bail!("trials must be at least 1");
    }
    let title = format!(
        "evaluation of policies job {}: {} trial(s) per policy, seed {}",
        settings.policies_job, settings.trials, settings.seed
    );
    TrainingJob::spawn(
        "fabco-evaluation",
        JobKind::Evaluation,
        title,
        0,
        repaint,
        move |ctx| run(ctx, &settings, &bench, &store_path, choice, &operator),
    )
}

fn run(
    ctx: &JobContext,
    settings: &EvaluationSettings,
    bench: &BenchConfig,
    store_path: &Path,
    choice: BackendChoice,
    operator: &OperatorPanel,
) -> JobEnd {
    let (mut store, selected, job_id) =
        match super::begin_job(ctx, store_path, choice, JobKind::Evaluation, settings) {
            Ok(v) => v,
            Err(end) => return end,
        };
    let result = evaluate(ctx, settings, bench, &mut store, job_id, &selected, operator)
        .map(|()| settings.policies_dir.clone());
    // No folder is written: the "models" of an evaluation are the policies it evaluated.
    super::end_job(ctx, &mut store, job_id, None, result)
}

fn evaluate(
    ctx: &JobContext,
    settings: &EvaluationSettings,
    bench: &BenchConfig,
    store: &mut Store,
    job_id: i64,
    selected: &SelectedBackend,
    operator: &OperatorPanel,
) -> Result<()> {
    // The policies' scoring travels with their rollouts: Table I names the w they learned from.
    if let Some(scoring) = store.job_scoring(settings.policies_job)? {
        store.set_job_scoring(job_id, scoring)?;
    }
    let trials = PairedTrials::new(bench, settings.trials, settings.seed);
    let total = (settings.participants.len() * Method::ALL.len()).max(1);
    let mut done = 0usize;
    for code in &settings.participants {
        for method in Method::ALL {
            if ctx.cancelled() {
                return Err(LearningError::Cancelled {
                    after_epoch: done,
                    epochs: total,
                }
                .into());
            }
            ctx.send(JobEvent::Stage {
                text: format!("{code} {}: {} trials", method.label(), settings.trials),
                progress: done as f32 / total as f32,
            });
            let dir = policy_dir(&settings.policies_dir, code, method);
            let policy = Policy::load(&dir, &selected.device)?;
            // On the simulator the gate is not asked; on a UR5e every trial waits for the window.
            let label = format!("{code} {}", method.label());
            let mut gate = operator.gate(ctx, label.clone());
            // Progress per trial and every 10 control steps (the channel is bounded).
            let mut shown = None;
            let mut on_step = |p: EvalProgress| {
                let key = (p.trials_done, p.step / 10);
                if shown != Some(key) {
                    shown = Some(key);
                    ctx.send(JobEvent::Stage {
                        text: format!(
                            "{label}: {} of {} trials ended, step {} of {}",
                            p.trials_done, p.trials, p.step, p.steps
                        ),
                        progress: (done as f32 + p.fraction()) / total as f32,
                    });
                }
            };
            let rollouts = trials
                .evaluate(&policy, bench, Some(&mut gate), &mut on_step)
                .with_context(|| format!("rolling out {label}"))?;
            store.record_rollouts(job_id, code, method, &rollouts)?;
            done += 1;
        }
    }
    ctx.send(JobEvent::Stage {
        text: format!("{done} policies evaluated"),
        progress: 1.0,
    });
    Ok(())
}
