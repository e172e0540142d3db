//! One file per subcommand; what they share (default paths, progress bars) is here.

pub mod app;
pub mod check_bench;
pub mod collect;
pub mod demo;
pub mod eval_dynamics;
pub mod export;
pub mod import;
pub mod render;
pub mod report;
pub mod store_soak;
pub mod study;
pub mod tlx_soak;
pub mod train_dynamics;
pub mod twin;

use std::path::{Path, PathBuf};

use fabco_learning::DynamicsPreset;
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};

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

/// How the data was split, stored beside the models so evaluation uses the same split.
#[derive(Debug, Serialize, Deserialize)]
pub struct SplitInfo {
    /// Fraction held out.
    pub validation_fraction: f64,
    /// Seed of the split.
    pub seed: u64,
    /// Trajectories trained on.
    pub train_trajectories: usize,
    /// Trajectories held out.
    pub validation_trajectories: usize,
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
