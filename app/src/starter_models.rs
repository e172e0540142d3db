//! The first start without any dynamics models: collect random robot motion on the simulated
//! bench and train a small IDM/FDM (the `starter` preset) on a named background thread,
//! reporting progress over a bounded channel. The models are written into a `.partial`
//! folder and renamed when complete, so an interrupted training leaves nothing that looks
//! usable.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, TryRecvError, sync_channel};
use std::thread::JoinHandle;

use anyhow::{Context, Result};
use fabco_hw::{BenchConfig, RandomMotion, sim_bench};
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::collect::collect_random_motion;
use fabco_learning::{DynamicsKind, DynamicsModel, DynamicsPreset};

use crate::dynamics_models::write_provenance;

/// The preset trained on a first start.
pub const STARTER_PRESET: &str = "starter";

/// Progress of the training.
#[derive(Debug, Clone, PartialEq)]
pub enum StarterEvent {
    /// Which backend trains.
    Backend(String),
    /// Random-motion trajectories collected so far.
    Collected {
        /// Done.
        done: usize,
        /// Of.
        total: usize,
    },
    /// An epoch finished.
    Epoch {
        /// "IDM" or "FDM".
        what: &'static str,
        /// 1-based epoch.
        epoch: usize,
        /// Of.
        epochs: usize,
        /// Validation L1.
        val_loss: f64,
    },
    /// Done: the models are in this folder.
    Finished(PathBuf),
    /// Failed, with the reason.
    Failed(String),
}

/// A running (or finished) starter training.
#[derive(Debug)]
pub struct StarterTraining {
    rx: Receiver<StarterEvent>,
    handle: Option<JoinHandle<()>>,
    /// Fraction done, 0..1.
    pub progress: f32,
    /// What it is doing now.
    pub stage: String,
    /// The backend that trains.
    pub backend: String,
    /// Set when finished.
    pub finished: Option<Result<PathBuf, String>>,
}

/// The command line that makes the same models from a shell.
pub fn equivalent_command() -> String {
    format!("fabco collect --preset {STARTER_PRESET} && fabco train-dynamics --preset {STARTER_PRESET}")
}

impl StarterTraining {
    /// Start training into `<models_root>/starter-seed<seed>`; `repaint` is called after each
    /// event so the UI wakes up.
    pub fn spawn(
        bench: BenchConfig,
        models_root: PathBuf,
        choice: BackendChoice,
        seed: u64,
        repaint: impl Fn() + Send + 'static,
    ) -> Result<Self> {
        let (tx, rx) = sync_channel(256);
        let handle = std::thread::Builder::new()
            .name("fabco-starter-training".into())
            .spawn(move || {
                let send = |e: StarterEvent| {
                    // The UI may have closed; then there is no one to tell.
                    let _ = tx.send(e);
                    repaint();
                };
                match run(&bench, &models_root, choice, seed, &tx, &repaint) {
                    Ok(dir) => send(StarterEvent::Finished(dir)),
                    Err(e) => send(StarterEvent::Failed(format!("{e:#}"))),
                }
            })
            .context("starting the training thread")?;
        Ok(Self {
            rx,
            handle: Some(handle),
            progress: 0.0,
            stage: "starting".into(),
            backend: String::new(),
            finished: None,
        })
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
                    if self.finished.is_none() {
                        self.finished = Some(Err("the training thread ended without a result".into()));
                    }
                    break;
                }
            }
        }
        if self.finished.is_some()
            && let Some(h) = self.handle.take()
        {
            let _ = h.join();
        }
        changed
    }

    fn apply(&mut self, e: StarterEvent) {
        // Collection is ~15 % of the time, the IDM ~60 %, the FDM ~25 % (measured on 2 cores).
        match e {
            StarterEvent::Backend(b) => self.backend = b,
            StarterEvent::Collected { done, total } => {
                self.progress = 0.15 * done as f32 / total.max(1) as f32;
                self.stage = format!("collecting robot motion: {done} of {total} trajectories");
            }
            StarterEvent::Epoch {
                what,
                epoch,
                epochs,
                val_loss,
            } => {
                let f = epoch as f32 / epochs.max(1) as f32;
                self.progress = if what == "IDM" {
                    0.15 + 0.6 * f
                } else {
                    0.75 + 0.25 * f
                };
                self.stage =
                    format!("training the {what}: epoch {epoch} of {epochs} (validation L1 {val_loss:.4})");
            }
            StarterEvent::Finished(dir) => {
                self.progress = 1.0;
                self.stage = format!("done: {}", dir.display());
                self.finished = Some(Ok(dir));
            }
            StarterEvent::Failed(why) => {
                self.stage = format!("failed: {why}");
                self.finished = Some(Err(why));
            }
        }
    }
}

fn run(
    bench: &BenchConfig,
    models_root: &Path,
    choice: BackendChoice,
    seed: u64,
    tx: &SyncSender<StarterEvent>,
    repaint: &(impl Fn() + Send),
) -> Result<PathBuf> {
    let send = |e| {
        let _ = tx.send(e);
        repaint();
    };
    let preset = DynamicsPreset::by_name(STARTER_PRESET)?.with_control_period(bench.arm.control_period_secs);
    let selected = backend::select(choice)?;
    send(StarterEvent::Backend(selected.description.clone()));
    let mut arm = sim_bench(bench)?;
    let total = preset.trajectories;
    let data = collect_random_motion(&mut arm, &RandomMotion::new(bench), total, seed, &mut |done| {
        if done % 10 == 0 || done == total {
            send(StarterEvent::Collected { done, total });
        }
    })?;
    let (train, val) = data.split(preset.validation_fraction, seed)?;
    let final_dir = models_root.join(format!("{STARTER_PRESET}-seed{seed}"));
    let partial = models_root.join(format!("{STARTER_PRESET}-seed{seed}.partial"));
    if partial.exists() {
        std::fs::remove_dir_all(&partial).with_context(|| format!("removing {}", partial.display()))?;
    }
    std::fs::create_dir_all(&partial).with_context(|| format!("creating {}", partial.display()))?;
    for (kind, what, settings) in [
        (DynamicsKind::Idm, "IDM", &preset.idm),
        (DynamicsKind::Fdm, "FDM", &preset.fdm),
    ] {
        let model = DynamicsModel::train(kind, &train, &val, settings, &selected, &mut |r| {
            send(StarterEvent::Epoch {
                what,
                epoch: r.epoch,
                epochs: r.epochs,
                val_loss: r.val_loss,
            });
        })?;
        model.save(&partial)?;
    }
    data.save_csv(&partial.join("robot_motion.csv"))?;
    write_provenance(
        &partial,
        &format!(
            "the app's first start: {total} random-motion trajectories on the simulated bench, preset `{STARTER_PRESET}`, seed {seed} (the same as `{}`)",
            equivalent_command()
        ),
    )?;
    if final_dir.exists() {
        std::fs::remove_dir_all(&final_dir).with_context(|| format!("replacing {}", final_dir.display()))?;
    }
    std::fs::rename(&partial, &final_dir).with_context(|| format!("renaming {}", partial.display()))?;
    Ok(final_dir)
}
