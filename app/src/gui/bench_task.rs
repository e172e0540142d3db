//! A hardware call of the Setup screen (a connection check, a dashboard command, a sensor
//! check) on a worker thread: the window keeps drawing while the call waits on the network or
//! a serial port, shows a spinner with what it is doing, then what the call answered.

use std::sync::mpsc::{self, Receiver, TryRecvError};

/// One slot of calls (the arm's, or the sensors'): at most one runs, the last answer stays.
#[derive(Debug, Default)]
pub struct BenchTask {
    running: Option<(String, Receiver<anyhow::Result<String>>)>,
    /// The last answer: success and its text.
    pub status: Option<(bool, String)>,
}

impl BenchTask {
    /// True while a call runs (the slot's buttons are disabled).
    pub fn is_running(&self) -> bool {
        self.running.is_some()
    }

    /// Forget the last answer (the settings it was about changed).
    pub fn clear(&mut self) {
        self.status = None;
    }

    /// Run `call` on a worker thread; `what` names it beside the spinner ("checking the
    /// connection"). The window is asked to repaint when the answer arrives. Ignored while
    /// another call of this slot runs.
    pub fn start(
        &mut self,
        ctx: &egui::Context,
        what: &str,
        call: impl FnOnce() -> anyhow::Result<String> + Send + 'static,
    ) {
        if self.is_running() {
            return;
        }
        let (tx, rx) = mpsc::channel();
        let ctx = ctx.clone();
        let spawned = std::thread::Builder::new()
            .name("fabco-bench-call".into())
            .spawn(move || {
                let _ = tx.send(call());
                ctx.request_repaint();
            });
        match spawned {
            Ok(_) => self.running = Some((what.to_owned(), rx)),
            Err(e) => self.status = Some((false, format!("{what}: cannot start a worker thread: {e}"))),
        }
    }

    /// Take the answer of the running call if it has come.
    pub fn poll(&mut self) {
        let Some((what, rx)) = &self.running else {
            return;
        };
        let answer = match rx.try_recv() {
            Ok(r) => match r {
                Ok(text) => (true, text),
                Err(e) => (false, format!("{e:#}")),
            },
            Err(TryRecvError::Empty) => return,
            Err(TryRecvError::Disconnected) => (false, format!("{what}: the worker ended without an answer")),
        };
        self.status = Some(answer);
        self.running = None;
    }

    /// The spinner while a call runs, else the last answer (errors in the error colour), else
    /// `idle` when given.
    pub fn ui(&mut self, ui: &mut egui::Ui, idle: Option<&str>) {
        self.poll();
        if let Some((what, _)) = &self.running {
            ui.horizontal(|ui| {
                ui.spinner();
                ui.label(format!("{what}…"));
            });
            return;
        }
        match &self.status {
            Some((true, text)) => {
                ui.label(text);
            }
            Some((false, text)) => {
                ui.colored_label(ui.visuals().error_fg_color, text);
            }
            None => {
                if let Some(idle) = idle {
                    ui.label(idle);
                }
            }
        }
    }
}
