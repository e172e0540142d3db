//! A hardware call of the Setup screen (a connection check, a dashboard command, a sensor
//! check) on a worker thread, as the arm's runs are ([`ArmRun`]): the window keeps drawing
//! while the call waits on the network or a serial port, shows a spinner with what it is doing,
//! then what the call answered.

use crate::jobs::arm_run::ArmRun;

/// One slot of calls (the arm's, or the sensors'): at most one runs, the last answer stays.
#[derive(Debug, Default)]
pub struct BenchTask {
    running: Option<(String, ArmRun<String>)>,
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
        let ctx = ctx.clone();
        match ArmRun::spawn("fabco-bench-call", move || ctx.request_repaint(), move |_| call()) {
            Ok(run) => self.running = Some((what.to_owned(), run)),
            Err(e) => self.status = Some((false, format!("{what}: {e:#}"))),
        }
    }

    /// Take the answer of the running call if it has come.
    pub fn poll(&mut self) {
        let Some((_, run)) = &mut self.running else {
            return;
        };
        run.poll();
        if let Some(answer) = run.result.take() {
            self.status = Some(match answer {
                Ok(text) => (true, text),
                Err(e) => (false, e),
            });
            self.running = None;
        }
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
        match (&self.status, idle) {
            (Some(status), _) => status_ui(ui, status),
            (None, Some(idle)) => {
                ui.label(idle);
            }
            (None, None) => {}
        }
    }
}

/// A status line: the text, in the error colour when it is not a success.
pub fn status_ui(ui: &mut egui::Ui, (ok, text): &(bool, String)) {
    if *ok {
        ui.label(text);
    } else {
        ui.colored_label(ui.visuals().error_fg_color, text);
    }
}
