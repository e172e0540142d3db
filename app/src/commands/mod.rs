//! One file per subcommand; what they share (default paths, progress bars) is here.

pub mod app;
pub mod check_bench;
pub mod collect;
pub mod demo;
pub mod eval_dynamics;
pub mod experiment;
pub mod export;
pub mod gpu_check;
pub mod import;
pub mod render;
pub mod report;
pub mod store_soak;
pub mod study;
pub mod tlx_soak;
pub mod train_dynamics;
pub mod twin;
pub mod upgrade_models;

use std::path::{Path, PathBuf};

use fabco_learning::DynamicsPreset;
use indicatif::{ProgressBar, ProgressStyle};

/// `runs/<preset>`.
pub fn run_dir(preset: &str) -> PathBuf {
    Path::new("runs").join(preset)
}

/// The robot-motion CSV and the models folder: as given, else under runs/<preset>/.
pub fn dynamics_paths(
    preset: &DynamicsPreset,
    data: Option<&PathBuf>,
    models: Option<&PathBuf>,
) -> (PathBuf, PathBuf) {
    let dir = run_dir(&preset.name);
    (
        data.cloned().unwrap_or_else(|| dir.join("robot_motion.csv")),
        models.cloned().unwrap_or_else(|| dir.join("dynamics")),
    )
}

/// A progress bar in the project's style.
pub fn progress(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix:>14} [{bar:30}] {pos}/{len} {msg} (elapsed {elapsed}, ETA {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_prefix(what.to_owned());
    bar
}

/// The pipeline's progress on the terminal: a bar for the collection and one per network,
/// each epoch's losses as the bar's message. With an operator's gate ([`Self::with_operator`])
/// it asks it for the go before random motion on a real arm and stops when it says so.
#[derive(Default)]
pub struct TerminalProgress {
    bar: Option<(String, ProgressBar)>,
    operator: Option<std::cell::RefCell<Box<dyn fabco_learning::TrialGate>>>,
    stopped: std::cell::Cell<bool>,
}

impl std::fmt::Debug for TerminalProgress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TerminalProgress")
            .field("bar", &self.bar)
            .field("operator", &self.operator.is_some())
            .field("stopped", &self.stopped)
            .finish()
    }
}

impl TerminalProgress {
    /// Progress whose random motion on a real arm is answered by `operator`.
    pub fn with_operator(operator: Box<dyn fabco_learning::TrialGate>) -> Self {
        Self {
            operator: Some(std::cell::RefCell::new(operator)),
            ..Self::default()
        }
    }

    /// The bar of `what`, started (and the previous one finished) when it changes.
    fn bar_for(&mut self, what: &str, len: usize) -> &ProgressBar {
        if self.bar.as_ref().is_some_and(|(w, _)| w != what) {
            self.finish();
        }
        &self
            .bar
            .get_or_insert_with(|| (what.to_owned(), progress(len as u64, what)))
            .1
    }

    /// Finish the bar in progress.
    pub fn finish(&mut self) {
        if let Some((_, bar)) = self.bar.take() {
            bar.finish();
        }
    }
}

impl fabco_learning::pipeline::PipelineProgress for TerminalProgress {
    fn stage(&mut self, text: &str, _fraction_done: f32) {
        match &self.bar {
            Some((_, bar)) => bar.println(format!("== {text}")),
            None => println!("== {text}"),
        }
    }

    fn collected(&mut self, done: usize, total: usize, _fraction_done: f32) {
        self.bar_for("collect", total).set_position(done as u64);
    }

    fn epoch(
        &mut self,
        model: &str,
        r: &fabco_learning::EpochReport,
        _fraction_done: f32,
    ) -> fabco_learning::EpochControl {
        let bar = self.bar_for(&model.to_lowercase(), r.epochs);
        bar.set_position(r.epoch as u64);
        bar.set_message(format!(
            "train L1 {:.5} val L1 {:.5}{}",
            r.train_loss,
            r.val_loss,
            if r.is_best { " *" } else { "" }
        ));
        fabco_learning::EpochControl::Continue(())
    }

    fn cancelled(&self) -> bool {
        if !self.stopped.get()
            && let Some(gate) = &self.operator
            && gate.borrow_mut().stop_requested()
        {
            self.stopped.set(true);
        }
        self.stopped.get()
    }

    fn robot_motion_go(&mut self, what: &str) -> Result<(), String> {
        match &mut self.operator {
            Some(gate) => gate
                .get_mut()
                .confirm_robot_motion(what)
                .then_some(())
                .ok_or_else(|| "the operator cancelled it".to_owned()),
            None => Err("this command does not move a real arm (use `fabco --bench B.toml collect`)".into()),
        }
    }
}

/// The command line as typed (for provenance files).
pub fn command_line() -> String {
    let mut args = std::env::args();
    let _exe = args.next();
    std::iter::once("fabco".to_owned())
        .chain(args)
        .collect::<Vec<_>>()
        .join(" ")
}
