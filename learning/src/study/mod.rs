//! The simulated study of the paper, end to end: robot motion data, IDM/FDM, per participant
//! 50 demonstrations with feedback and 50 without (order counterbalanced), the four policies,
//! 30 paired trials each, and the statistics of the paper's tables and figures.
//!
//! One file per part: `config.rs` (presets and the run's configuration), `stages/` (one function per stage: dynamics models, demonstrations,
//! policies, statistics), `results.rs` (what a run produces), `report.rs` (Markdown),
//! `export.rs` (the CSV files), `seeds.rs` (Table I over seeds, bootstrap intervals) and
//! `cells.rs` (a study of several seeds as cells run apart and merged).

pub mod cells;
mod config;
mod export;
mod report;
mod results;
mod seeds;
pub mod stages;

pub use config::{StudyConfig, StudyPreset, StudyPresetName};
pub use results::{
    DemoRecord, DemonstrationSummary, PolicyRollouts, RejectedTake, StudyEvent, StudyResults, SuccessCell,
};
pub use seeds::{PairedRow, SeedRow, SeedSummary, summarize_seeds};

use fabco_hw::BenchConfig;

use crate::backend::SelectedBackend;
use crate::error::{LearningError, LearningResult};

/// Train (or read back from the cache) the robot motion and IDM/FDM of `cfg` and stop: the
/// first job of a study spread as cells that share one model set (`dynamics_seed`).
pub fn prepare_dynamics(
    bench: &BenchConfig,
    cfg: &StudyConfig,
    backend: &SelectedBackend,
    gate: Option<&mut dyn crate::evaluate::TrialGate>,
    on_event: &mut dyn FnMut(StudyEvent),
) -> LearningResult<()> {
    stages::dynamics::dynamics_models(bench, cfg, backend, gate, on_event).map(|_| ())
}

/// Run the whole study on the simulated bench.
pub fn run_study(
    bench: &BenchConfig,
    cfg: &StudyConfig,
    backend: &SelectedBackend,
    mut gate: Option<&mut dyn crate::evaluate::TrialGate>,
    on_event: &mut dyn FnMut(StudyEvent),
) -> LearningResult<StudyResults> {
    let start_time = std::time::Instant::now();
    let p = &cfg.preset;
    if cfg.participants.is_empty() {
        return Err(LearningError::InvalidSetting {
            field: "participants".into(),
            reason: "a study needs at least one participant".into(),
        });
    }
    if p.demonstrations_per_condition < 3 || p.trials == 0 {
        return Err(LearningError::InvalidSetting {
            field: "preset".into(),
            reason: "needs at least 3 demonstrations per condition and 1 trial".into(),
        });
    }
    let models = stages::dynamics::dynamics_models(
        bench,
        cfg,
        backend,
        gate.as_deref_mut()
            .map(|g| g as &mut dyn crate::evaluate::TrialGate),
        on_event,
    )?;
    let demonstrations = stages::demonstrations::demonstrations(bench, cfg, &models.scorer, on_event)?;
    let policies = stages::policies::policies(bench, cfg, &models, &demonstrations, backend, gate, on_event)?;
    let table1 = stages::statistics::table1(&policies);
    let mut label_quality = crate::label_quality::demonstration_label_quality(
        bench,
        demonstrations.iter().map(|d| (&d.demonstration, &d.feasibility)),
    )?;
    label_quality.extend(models.robot_label_quality);
    let idm_input = models.scorer.idm().meta.settings.idm_input;
    let demonstration_summary = stages::statistics::demonstration_summary(
        &fabco_hw::TaskScene::new(bench),
        &cfg.participants,
        &demonstrations,
    );
    Ok(StudyResults {
        preset: p.name.clone(),
        seed: cfg.seed,
        dynamics_seed: cfg.dynamics_seed,
        backend: backend.description.clone(),
        feasibility: cfg.feasibility,
        scoring: models.scorer.scoring().clone(),
        labels: cfg.labels,
        idm_input,
        dynamics_eval: models.dynamics_eval,
        calibration: models.calibration,
        demonstrations,
        policies,
        table1,
        label_quality,
        demonstration_summary,
        wall_secs: start_time.elapsed().as_secs_f64(),
    })
}
