//! `fabco` / `fabco app`: the bench app in a window.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Result, bail};
use fabco_hw::BenchConfig;
use fabco_learning::backend::BackendChoice;

use crate::cli::AppArgs;
use crate::gui::script::{SCRIPT_NAMES, Script};
use crate::gui::{self, AppOptions};

/// Where the app writes the models it trains: `<user data dir>/fabco/models`.
pub fn default_models_dir() -> PathBuf {
    dirs::data_dir()
        .unwrap_or_else(|| PathBuf::from("."))
        .join("fabco")
        .join("models")
}

/// Run it.
pub fn run(bench: BenchConfig, a: &AppArgs, backend: BackendChoice, store: &Path) -> Result<ExitCode> {
    if ![1, 4].contains(&a.msaa) {
        bail!("--msaa must be 1 or 4, got {}", a.msaa);
    }
    let script =
        match &a.script {
            Some(name) => Some(Script::by_name(name, a.hold_feedback_secs).ok_or_else(|| {
                anyhow::anyhow!("unknown script `{name}` (use {})", SCRIPT_NAMES.join(", "))
            })?),
            None => None,
        };
    // The folders named on the command line come first (the first pair found is selected).
    let mut model_roots = a.models.clone();
    model_roots.push(PathBuf::from("runs"));
    gui::run(AppOptions {
        store_path: store.to_path_buf(),
        bench,
        model_roots,
        models_dir: default_models_dir(),
        backend,
        msaa: a.msaa,
        script,
        frame_stats: a.frame_stats,
        full_quality: a.full_quality,
    })
}
