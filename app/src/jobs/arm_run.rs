//! A short run on the bench's arm outside the job table (a replay, a calibration): a named
//! thread, its stage as words for the window, its result, a cancel flag, and the
//! [`GateContext`] an operator gate needs.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender, channel};

use anyhow::{Context, Result};

use super::operator::GateContext;

enum Event<T> {
    Stage(String),
    Done(Result<T, String>),
}

/// What the run's thread holds.
pub struct RunContext<T> {
    tx: Sender<Event<T>>,
    cancel: Arc<AtomicBool>,
    repaint: Arc<dyn Fn() + Send + Sync>,
}

impl<T> std::fmt::Debug for RunContext<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunContext").finish_non_exhaustive()
    }
}

impl<T: Send> GateContext for RunContext<T> {
    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    fn stage(&self, text: String) {
        let _ = self.tx.send(Event::Stage(text));
        (self.repaint)();
    }
}

/// A run on its thread (or ended).
pub struct ArmRun<T> {
    rx: Receiver<Event<T>>,
    cancel: Arc<AtomicBool>,
    /// What it does now.
    pub stage: String,
    /// How it ended.
    pub result: Option<Result<T, String>>,
}

impl<T> std::fmt::Debug for ArmRun<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ArmRun")
            .field("stage", &self.stage)
            .finish_non_exhaustive()
    }
}

impl<T: Send + 'static> ArmRun<T> {
    /// Run `work` on a thread called `name`.
    pub fn spawn(
        name: &str,
        repaint: impl Fn() + Send + Sync + 'static,
        work: impl FnOnce(&RunContext<T>) -> Result<T> + Send + 'static,
    ) -> Result<Self> {
        let (tx, rx) = channel();
        let cancel = Arc::new(AtomicBool::new(false));
        let ctx = RunContext {
            tx,
            cancel: Arc::clone(&cancel),
            repaint: Arc::new(repaint),
        };
        std::thread::Builder::new()
            .name(name.to_owned())
            .spawn(move || {
                let result = work(&ctx).map_err(|e| format!("{e:#}"));
                let _ = ctx.tx.send(Event::Done(result));
                (ctx.repaint)();
            })
            .with_context(|| format!("starting the {name} thread"))?;
        Ok(Self {
            rx,
            cancel,
            stage: "starting".into(),
            result: None,
        })
    }

    /// Take what arrived. A thread that ended without an answer (it panicked) ends the run
    /// with an error, so no window waits on it for ever.
    pub fn poll(&mut self) {
        loop {
            match self.rx.try_recv() {
                Ok(Event::Stage(s)) => self.stage = s,
                Ok(Event::Done(r)) => self.result = Some(r),
                Err(std::sync::mpsc::TryRecvError::Empty) => return,
                Err(std::sync::mpsc::TryRecvError::Disconnected) => {
                    if self.result.is_none() {
                        self.result = Some(Err(format!(
                            "the thread ended without an answer ({})",
                            self.stage
                        )));
                    }
                    return;
                }
            }
        }
    }

    /// True until it ended.
    pub fn is_running(&self) -> bool {
        self.result.is_none()
    }

    /// Ask it to end (at the operator's prompt, or before its next step).
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }
}
