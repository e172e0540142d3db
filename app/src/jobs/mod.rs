//! Training jobs of the app: each runs on a named background thread, creates its own burn
//! device there (wgpu when a hardware GPU is found, flex otherwise — never eframe's device),
//! and talks to the UI only through a bounded channel of [`JobEvent`]s. The job itself records
//! its settings, every epoch and its end in the store (its own connection), and writes its
//! models into a `.partial` folder renamed into place when complete, so a cancelled, failed
//! or killed job leaves nothing that looks usable and the models from before stay selected.
//!
//! One file per kind of job: [`dynamics`] (robot data, IDM and FDM), [`policies`] (the four
//! methods per participant from the store's demonstrations) and [`evaluation`] (their paired
//! rollouts on the bench).

pub mod arm_run;
pub mod calibration;
pub mod dynamics;
pub mod evaluation;
pub mod operator;
pub mod policies;
pub mod replay;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TryRecvError, sync_channel};
use std::thread::JoinHandle;
use std::time::Instant;

use anyhow::{Context, Result};
use fabco_learning::{EpochReport, LearningError};

use crate::store::{JobKind, JobState, Store};

/// Events a job sends; at most [`CHANNEL_CAPACITY`] wait in the channel.
#[derive(Debug, Clone, PartialEq)]
pub enum JobEvent {
    /// The job is recorded in the store and trains on this backend.
    Started {
        /// Its store id.
        job_id: i64,
        /// e.g. "flex (CPU)" or "wgpu on NVIDIA H100 (DiscreteGpu, Vulkan)".
        backend: String,
    },
    /// What it is doing, with the fraction of the whole job done (0..1).
    Stage {
        /// Words for the experimenter.
        text: String,
        /// Fraction done (NaN: unchanged).
        progress: f32,
    },
    /// An epoch of one network finished.
    Epoch {
        /// Which network ("IDM", "FDM", a policy's name).
        model: String,
        /// Its numbers.
        report: EpochReport,
        /// Fraction of the whole job done after it.
        progress: f32,
    },
    /// How the job ended.
    Ended(JobEnd),
}

/// How a job ended.
#[derive(Debug, Clone, PartialEq)]
pub enum JobEnd {
    /// Its models are complete in this folder.
    Finished(PathBuf),
    /// Stopped by the experimenter (after this many epochs of the network in training).
    Cancelled(String),
    /// An error, with the reason.
    Failed(String),
}

/// Events waiting for the UI at most; a job that gets ahead waits for the UI, which drains the
/// channel every frame (`AppState::poll_training`, called by the app whatever the screen).
pub const CHANNEL_CAPACITY: usize = 256;

/// The job's side: send events, see a cancel.
#[derive(Clone)]
pub struct JobContext {
    tx: SyncSender<JobEvent>,
    cancel: Arc<AtomicBool>,
    repaint: Arc<dyn Fn() + Send + Sync>,
    started: Instant,
}

impl std::fmt::Debug for JobContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("JobContext")
            .field("cancelled", &self.cancelled())
            .finish_non_exhaustive()
    }
}

impl JobContext {
    /// Tell the UI (and wake it). A UI that went away is no one to tell.
    pub fn send(&self, e: JobEvent) {
        let _ = self.tx.send(e);
        (self.repaint)();
    }

    /// True once the experimenter asked to stop (or the UI went away).
    pub fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// Seconds since the job started.
    pub fn elapsed_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }
}

/// Open the job's own store connection and burn device, record the job with its settings and
/// tell the UI; a failure here is the job's end (nothing was recorded to end).
pub(crate) fn begin_job(
    ctx: &JobContext,
    store_path: &Path,
    choice: fabco_learning::BackendChoice,
    kind: JobKind,
    settings: &impl serde::Serialize,
) -> Result<(Store, fabco_learning::SelectedBackend, i64), JobEnd> {
    let setup = || -> Result<(Store, fabco_learning::SelectedBackend, i64)> {
        let mut store = Store::open(store_path)?;
        let selected = fabco_learning::backend::select(choice)?;
        let json = serde_json::to_string(settings)?;
        let id = store.create_training_job(kind, &json, &selected.description)?;
        Ok((store, selected, id))
    };
    let (store, selected, job_id) = setup().map_err(|e| JobEnd::Failed(format!("{e:#}")))?;
    ctx.send(JobEvent::Started {
        job_id,
        backend: selected.description.clone(),
    });
    Ok((store, selected, job_id))
}

/// What a training job does with each finished epoch of network `model`: commit it to the
/// store, tell the UI (with the job's `progress` after it), and say whether to go on (a cancel,
/// or a store that refused the epoch, whose error lands in `store_error`, stop the fit).
pub(crate) fn epoch_finished(
    ctx: &JobContext,
    store: &mut Store,
    job_id: i64,
    model: &str,
    r: &EpochReport,
    progress: f32,
    store_error: &mut Option<crate::store::StoreError>,
) -> fabco_learning::EpochControl {
    let row = crate::store::EpochRow {
        model: model.to_owned(),
        epoch: r.epoch,
        epochs: r.epochs,
        train_loss: r.train_loss,
        val_loss: r.val_loss,
        is_best: r.is_best,
        elapsed_s: ctx.elapsed_s(),
    };
    if let Err(e) = store.record_epoch(job_id, &row) {
        *store_error = Some(e);
        return fabco_learning::EpochControl::Break(());
    }
    ctx.send(JobEvent::Epoch {
        model: model.to_owned(),
        report: r.clone(),
        progress,
    });
    if ctx.cancelled() {
        fabco_learning::EpochControl::Break(())
    } else {
        fabco_learning::EpochControl::Continue(())
    }
}

/// The pipeline's progress as a job's events: stages and every 10th collected trajectory to
/// the UI, every epoch committed to the store first ([`epoch_finished`]), the job's cancel
/// flag as the pipeline's. A store that refused an epoch stops the fit; its error is kept in
/// `store_error` for the job to report.
pub(crate) struct JobProgress<'a> {
    ctx: &'a JobContext,
    store: &'a mut Store,
    job_id: i64,
    /// The store's refusal of an epoch, when there was one.
    pub store_error: Option<crate::store::StoreError>,
}

impl<'a> JobProgress<'a> {
    /// Progress of job `job_id`, recorded in `store`.
    pub fn new(ctx: &'a JobContext, store: &'a mut Store, job_id: i64) -> Self {
        Self {
            ctx,
            store,
            job_id,
            store_error: None,
        }
    }

    /// The store's refusal of an epoch as the job's error, else `result` as it is.
    pub fn finish<T>(self, result: fabco_learning::LearningResult<T>) -> Result<T> {
        match self.store_error {
            Some(e) => Err(e).context("recording an epoch"),
            None => Ok(result?),
        }
    }
}

impl fabco_learning::pipeline::PipelineProgress for JobProgress<'_> {
    fn stage(&mut self, text: &str, fraction_done: f32) {
        self.ctx.send(JobEvent::Stage {
            text: text.to_owned(),
            progress: fraction_done,
        });
    }

    fn collected(&mut self, done: usize, total: usize, fraction_done: f32) {
        if done.is_multiple_of(10) || done == total {
            self.stage(
                &format!("collecting robot motion: {done} of {total} trajectories"),
                fraction_done,
            );
        }
    }

    fn epoch(
        &mut self,
        model: &str,
        report: &EpochReport,
        fraction_done: f32,
    ) -> fabco_learning::EpochControl {
        epoch_finished(
            self.ctx,
            self.store,
            self.job_id,
            model,
            report,
            fraction_done,
            &mut self.store_error,
        )
    }

    fn cancelled(&self) -> bool {
        self.ctx.cancelled()
    }
}

/// Close a job whose work gave `result` (the folder of its complete models): on an error its
/// `.partial` folder (if it has one) is removed, a cancel (asked for, or the learning layer's) is told apart
/// from a failure, and the end is recorded in the store.
pub(crate) fn end_job(
    ctx: &JobContext,
    store: &mut Store,
    job_id: i64,
    partial: Option<&Path>,
    result: Result<PathBuf>,
) -> JobEnd {
    let end = match result {
        Ok(dir) => JobEnd::Finished(dir),
        Err(e) => {
            if let Some(partial) = partial.filter(|p| p.exists())
                && let Err(rm) = std::fs::remove_dir_all(partial)
            {
                log::warn!("could not remove {}: {rm}", partial.display());
            }
            let cancelled = ctx.cancelled()
                || e.chain().any(|c| {
                    matches!(
                        c.downcast_ref::<LearningError>(),
                        Some(LearningError::Cancelled { .. })
                    )
                });
            if cancelled {
                JobEnd::Cancelled(format!("{e:#}"))
            } else {
                JobEnd::Failed(format!("{e:#}"))
            }
        }
    };
    let (state, message, dir) = match &end {
        JobEnd::Finished(d) => (JobState::Finished, None, Some(d.display().to_string())),
        JobEnd::Cancelled(m) => (JobState::Cancelled, Some(m.as_str()), None),
        JobEnd::Failed(m) => (JobState::Failed, Some(m.as_str()), None),
    };
    if let Err(e) = store.end_training_job(job_id, state, message, dir.as_deref()) {
        return JobEnd::Failed(format!(
            "the job ended ({}) but the store refused it: {e}",
            state.as_str()
        ));
    }
    end
}

/// The folder a job's models go to, `models_dir/<name>`, and the `.partial` one they are
/// written in until complete, which this creates (claiming the name). The models folder is
/// shared by every store on the machine, and job ids count per store, so where another store's
/// job already took `<name>` (or is writing it now) the next free `<name>-2`, `<name>-3`, … is
/// taken: a job never writes into, removes or renames onto another job's folder. The `.partial`
/// folder names this process in [`OWNER_FILE`] until [`complete_job_folder`] renames it.
pub(crate) fn claim_job_folders(models_dir: &Path, name: &str) -> Result<(PathBuf, PathBuf)> {
    std::fs::create_dir_all(models_dir).with_context(|| format!("creating {}", models_dir.display()))?;
    for k in 1..=1000 {
        let name = if k == 1 {
            name.to_owned()
        } else {
            format!("{name}-{k}")
        };
        let final_dir = models_dir.join(&name);
        let partial = models_dir.join(format!("{name}.partial"));
        if final_dir.exists() {
            continue;
        }
        match std::fs::create_dir(&partial) {
            Ok(()) => {
                let owner = partial.join(OWNER_FILE);
                std::fs::write(&owner, std::process::id().to_string())
                    .with_context(|| format!("writing {}", owner.display()))?;
                return Ok((final_dir, partial));
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(e).with_context(|| format!("creating {}", partial.display())),
        }
    }
    anyhow::bail!(
        "no free folder for `{name}` in {} (1000 taken)",
        models_dir.display()
    )
}

/// A job that writes models: claim its folder `name` in `models_dir` ([`claim_job_folders`]),
/// let `work` write into the `.partial` folder, rename it to its final name
/// ([`complete_job_folder`]), let `after` register what is in it, and close the job
/// ([`end_job`]: the `.partial` folder removed if anything failed).
pub(crate) fn run_in_job_folder(
    ctx: &JobContext,
    store: &mut Store,
    job_id: i64,
    models_dir: &Path,
    name: &str,
    work: impl FnOnce(&mut Store, &Path) -> Result<()>,
    after: impl FnOnce(&mut Store, &Path) -> Result<()>,
) -> JobEnd {
    let (final_dir, partial) = match claim_job_folders(models_dir, name) {
        Ok(v) => v,
        Err(e) => return end_job(ctx, store, job_id, None, Err(e)),
    };
    let result = work(store, &partial)
        .and_then(|()| complete_job_folder(&partial, &final_dir))
        .and_then(|()| after(store, &final_dir));
    end_job(ctx, store, job_id, Some(&partial), result.map(|()| final_dir))
}

/// The file in a `.partial` folder that holds the id of the process writing it.
pub const OWNER_FILE: &str = "owner.pid";

/// A finished job's `.partial` folder becomes its models folder: the owner file goes, then the
/// rename (which fails rather than replace a folder that appeared meanwhile).
pub(crate) fn complete_job_folder(partial: &Path, final_dir: &Path) -> Result<()> {
    let owner = partial.join(OWNER_FILE);
    if owner.exists() {
        std::fs::remove_file(&owner).with_context(|| format!("removing {}", owner.display()))?;
    }
    std::fs::rename(partial, final_dir)
        .with_context(|| format!("renaming {} to {}", partial.display(), final_dir.display()))
}

/// Whether the process named in `partial`'s owner file is still running (another app training
/// into the shared models folder). Where that cannot be known (no owner file, no `/proc`), no.
fn owner_is_running(partial: &Path) -> bool {
    std::fs::read_to_string(partial.join(OWNER_FILE))
        .ok()
        .and_then(|t| t.trim().parse::<u32>().ok())
        .is_some_and(|pid| pid != std::process::id() && Path::new("/proc").join(pid.to_string()).exists())
}

/// Remove the `.partial` folders a cut-off job left in `models_dir` (call when no job of this
/// app runs, i.e. when it starts). They never hold a model that was in use. A folder whose
/// owner process still runs (another app on another store, training now) is left alone.
pub fn remove_partial_folders(models_dir: &Path) {
    let Ok(entries) = std::fs::read_dir(models_dir) else {
        return;
    };
    for p in entries.flatten().map(|e| e.path()) {
        if p.is_dir() && p.extension().is_some_and(|e| e == "partial") {
            if owner_is_running(&p) {
                log::info!("{} belongs to a training that is running: left", p.display());
                continue;
            }
            match std::fs::remove_dir_all(&p) {
                Ok(()) => log::warn!("removed {}, left by a training that was cut off", p.display()),
                Err(e) => log::warn!("could not remove {}: {e}", p.display()),
            }
        }
    }
}

/// One network's curve as the UI draws it.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// Which network.
    pub model: String,
    /// Its epochs so far.
    pub epochs: Vec<EpochReport>,
}

impl Curve {
    /// The epoch of the kept checkpoint (lowest validation loss so far).
    pub fn best(&self) -> Option<&EpochReport> {
        self.epochs.iter().rev().find(|e| e.is_best)
    }
}

/// Add `report` of `model` to `curves` (a new curve when the model is new).
pub fn push_epoch(curves: &mut Vec<Curve>, model: &str, report: EpochReport) {
    match curves.iter_mut().find(|c| c.model == model) {
        Some(c) => c.epochs.push(report),
        None => curves.push(Curve {
            model: model.to_owned(),
            epochs: vec![report],
        }),
    }
}

/// The UI's handle of a running (or ended) job.
#[derive(Debug)]
pub struct TrainingJob {
    rx: Receiver<JobEvent>,
    handle: Option<JoinHandle<()>>,
    cancel: Arc<AtomicBool>,
    started: Instant,
    /// What it trains.
    pub kind: JobKind,
    /// What the job is (for the screen: "dynamics models, preset smoke").
    pub title: String,
    /// Its store id, once recorded.
    pub job_id: Option<i64>,
    /// The backend that trains.
    pub backend: String,
    /// What it is doing now.
    pub stage: String,
    /// Fraction done, 0..1.
    pub progress: f32,
    /// The curves so far.
    pub curves: Vec<Curve>,
    /// Epochs of every network, to finish (for the time left).
    pub total_epochs: usize,
    /// Set when the job ended.
    pub ended: Option<JobEnd>,
    /// When each epoch arrived (for the rate).
    epoch_times: Vec<Instant>,
}

impl TrainingJob {
    /// Start `run` on a thread named `name`. `repaint` wakes the UI after each event.
    pub fn spawn(
        name: &str,
        kind: JobKind,
        title: String,
        total_epochs: usize,
        repaint: impl Fn() + Send + Sync + 'static,
        run: impl FnOnce(&JobContext) -> JobEnd + Send + 'static,
    ) -> Result<Self> {
        let (tx, rx) = sync_channel(CHANNEL_CAPACITY);
        let cancel = Arc::new(AtomicBool::new(false));
        let started = Instant::now();
        let ctx = JobContext {
            tx,
            cancel: cancel.clone(),
            repaint: Arc::new(repaint),
            started,
        };
        let handle = std::thread::Builder::new()
            .name(name.to_owned())
            .spawn(move || {
                let end = run(&ctx);
                ctx.send(JobEvent::Ended(end));
            })
            .context("starting the training thread")?;
        Ok(Self {
            rx,
            handle: Some(handle),
            cancel,
            started,
            kind,
            title,
            job_id: None,
            backend: String::new(),
            stage: "starting".into(),
            progress: 0.0,
            curves: Vec::new(),
            total_epochs,
            ended: None,
            epoch_times: Vec::new(),
        })
    }

    /// Ask the job to stop after the epoch in progress.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// True while the thread has not reported its end.
    pub fn is_running(&self) -> bool {
        self.ended.is_none()
    }

    /// True once a cancel was asked for.
    pub fn cancel_requested(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// Take the events that arrived; returns true when something changed.
    pub fn poll(&mut self) -> bool {
        let mut changed = false;
        loop {
            match self.rx.try_recv() {
                Ok(e) => {
                    changed = true;
                    self.apply(e);
                }
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    if self.ended.is_none() {
                        changed = true;
                        self.ended = Some(JobEnd::Failed(
                            "the training thread ended without a result".into(),
                        ));
                    }
                    break;
                }
            }
        }
        if self.ended.is_some()
            && let Some(h) = self.handle.take()
        {
            let _ = h.join();
        }
        changed
    }

    fn apply(&mut self, e: JobEvent) {
        match e {
            JobEvent::Started { job_id, backend } => {
                self.job_id = Some(job_id);
                self.backend = backend;
            }
            JobEvent::Stage { text, progress } => {
                self.stage = text;
                // NaN: the words changed, the fraction did not (a trial waiting for the operator).
                if progress.is_finite() {
                    self.progress = progress;
                }
            }
            JobEvent::Epoch {
                model,
                report,
                progress,
            } => {
                self.epoch_times.push(Instant::now());
                self.progress = progress;
                self.stage = format!(
                    "training the {model}: epoch {} of {} (validation L1 {:.4})",
                    report.epoch, report.epochs, report.val_loss
                );
                push_epoch(&mut self.curves, &model, report);
            }
            JobEvent::Ended(end) => {
                self.stage = match &end {
                    JobEnd::Finished(dir) => format!("done: {}", dir.display()),
                    JobEnd::Cancelled(why) => format!("cancelled: {why}"),
                    JobEnd::Failed(why) => format!("failed: {why}"),
                };
                if matches!(end, JobEnd::Finished(_)) {
                    self.progress = 1.0;
                }
                self.ended = Some(end);
            }
        }
    }

    /// Epochs finished per second over the last few epochs (None before two epochs).
    pub fn epochs_per_s(&self) -> Option<f64> {
        let n = self.epoch_times.len();
        if n < 2 {
            return None;
        }
        let first = n.saturating_sub(10);
        let span = self.epoch_times[n - 1]
            .duration_since(self.epoch_times[first])
            .as_secs_f64();
        (span > 0.0).then(|| (n - 1 - first) as f64 / span)
    }

    /// Seconds left at the current rate (an estimate: the networks differ in size).
    pub fn eta_s(&self) -> Option<f64> {
        let done: usize = self.curves.iter().map(|c| c.epochs.len()).sum();
        let rate = self.epochs_per_s()?;
        Some(self.total_epochs.saturating_sub(done) as f64 / rate)
    }

    /// Seconds since the job started.
    pub fn elapsed_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }
}

impl Drop for TrainingJob {
    fn drop(&mut self) {
        // The app is closing: stop the job at its next epoch; its thread ends on its own
        // and removes its `.partial` folder.
        self.cancel();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_store_takes_the_next_name_and_a_start_keeps_a_running_owners_partial() {
        let dir = tempfile::tempdir().expect("tmp");
        let models = dir.path().join("models");
        // A cut-off job's folder: its owner (a process that has ended) is not running.
        let mut ended = std::process::Command::new("true").spawn().expect("spawn");
        let ended_pid = ended.id();
        ended.wait().expect("wait");
        let stale = models.join("job2-policies.partial");
        std::fs::create_dir_all(&stale).expect("stale");
        std::fs::write(stale.join(OWNER_FILE), ended_pid.to_string()).expect("owner");
        // Another app's job, being written now: its owner runs (this test's parent stands in).
        let running = models.join("job3-policies.partial");
        std::fs::create_dir_all(&running).expect("running");
        std::fs::write(
            running.join(OWNER_FILE),
            std::os::unix::process::parent_id().to_string(),
        )
        .expect("owner");
        remove_partial_folders(&models);
        assert!(!stale.exists(), "a cut-off job's folder is removed");
        assert!(running.exists(), "a running job's folder is left");

        // Another store's job 1, finished: this store's job 1 takes the next name.
        std::fs::create_dir_all(models.join("job1-smoke-seed0")).expect("finished");
        let (final_dir, partial) = claim_job_folders(&models, "job1-smoke-seed0").expect("claim");
        assert_eq!(final_dir, models.join("job1-smoke-seed0-2"));
        assert_eq!(partial, models.join("job1-smoke-seed0-2.partial"));
        let (next, _) = claim_job_folders(&models, "job1-smoke-seed0").expect("claim again");
        assert_eq!(
            next,
            models.join("job1-smoke-seed0-3"),
            "a partial folder is taken too"
        );
        complete_job_folder(&partial, &final_dir).expect("complete");
        assert!(final_dir.is_dir() && !partial.exists());
        assert!(
            !final_dir.join(OWNER_FILE).exists(),
            "the owner file does not stay in the models"
        );
    }
}
