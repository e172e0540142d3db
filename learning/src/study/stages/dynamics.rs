//! Stage 1: robot motion and the IDM/FDM (the pipeline's dynamics set, reused from the model-set
//! folder when its cache key fits), their held-out errors, and sigma_w calibrated on the robot's
//! own motion.

use fabco_hw::BenchConfig;

use super::super::config::StudyConfig;
use super::super::results::StudyEvent;
use super::StudyProgress;
use crate::backend::SelectedBackend;
use crate::dynamics::DynamicsEval;
use crate::error::LearningResult;
use crate::feasibility::SigmaCalibration;
use crate::label_quality::{LabelQualityRow, robot_label_quality};
use crate::pipeline::{ModelSetDir, Scorer, cached_dynamics_set};

/// What stage 1 hands on.
#[derive(Debug)]
pub struct ScoringModels {
    /// The IDM and FDM as a feasibility model.
    pub scorer: Scorer,
    /// Their held-out errors.
    pub dynamics_eval: Vec<DynamicsEval>,
    /// sigma_w from the robot's held-out motion.
    pub calibration: SigmaCalibration,
    /// The IDM's labels on that held-out motion against the commands sent, by speed.
    pub robot_label_quality: Vec<LabelQualityRow>,
}

/// Collect robot motion and train the IDM/FDM, or load them from the cache.
pub fn dynamics_models(
    bench: &BenchConfig,
    cfg: &StudyConfig,
    backend: &SelectedBackend,
    gate: Option<&mut dyn crate::evaluate::TrialGate>,
    on_event: &mut dyn FnMut(StudyEvent),
) -> LearningResult<ScoringModels> {
    let p = &cfg.preset;
    let cache = cfg.dynamics_cache.as_deref().map(ModelSetDir::new);
    let (set, _reused) = cached_dynamics_set(
        bench,
        &p.dynamics,
        cfg.dynamics_seed.unwrap_or(cfg.seed),
        backend,
        &mut StudyProgress(on_event, gate),
        cache.as_ref(),
        &cfg.made_by,
    )?;
    let val = &set.validation;
    let dynamics_eval = vec![set.idm.evaluate(val)?, set.fdm.evaluate(val)?];
    let mut scorer = Scorer::new(set.idm, set.fdm, cfg.feasibility)?;
    if let Some(dir) = &cache {
        scorer = scorer.with_model_dir(dir.path());
    }
    // Scores the robot's held-out motion once: the calibration also reports its mean w.
    let calibration = scorer.calibrate_sigma_w(val, 0.95, 0.5)?;
    let robot_label_quality = robot_label_quality(scorer.idm(), val)?;
    Ok(ScoringModels {
        scorer,
        dynamics_eval,
        calibration,
        robot_label_quality,
    })
}
