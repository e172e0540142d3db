//! Stage 1: robot motion and the IDM/FDM (from the cache when its key fits), their held-out
//! errors, and sigma_w calibrated on the robot's own motion.

use fabco_hw::{BenchConfig, RandomMotion, open_bench};

use super::super::cache::{cached_dynamics, save_dynamics};
use super::super::config::StudyConfig;
use super::super::results::StudyEvent;
use crate::backend::SelectedBackend;
use crate::collect::collect_random_motion;
use crate::dynamics::{DynamicsEval, DynamicsKind, DynamicsModel};
use crate::error::LearningResult;
use crate::feasibility::{FeasibilityModel, SigmaCalibration};
use crate::label_quality::{LabelQualityRow, robot_label_quality};

/// What stage 1 hands on.
#[derive(Debug)]
pub struct ScoringModels {
    /// The IDM and FDM as a feasibility model.
    pub scorer: FeasibilityModel,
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
    on_event: &mut dyn FnMut(StudyEvent),
) -> LearningResult<ScoringModels> {
    let p = &cfg.preset;
    let key = serde_json::json!({ "bench": bench, "dynamics": p.dynamics, "seed": cfg.seed }).to_string();
    let cached = cfg
        .dynamics_cache
        .as_deref()
        .and_then(|dir| cached_dynamics(dir, &key, &backend.device));
    let (idm, fdm, val) = match cached {
        Some((idm, fdm, data)) => {
            on_event(StudyEvent::Stage(
                "reusing the cached robot data and IDM/FDM".into(),
            ));
            let (_, val) = data.split(p.dynamics.validation_fraction, cfg.seed)?;
            (idm, fdm, val)
        }
        None => {
            on_event(StudyEvent::Stage(format!(
                "collecting {} random-motion trajectories",
                p.dynamics.trajectories
            )));
            let mut arm = open_bench(bench)?;
            let data = collect_random_motion(
                &mut arm,
                &RandomMotion::new(bench),
                p.dynamics.trajectories,
                cfg.seed,
                &mut |_| {},
            )?;
            let (train, val) = data.split(p.dynamics.validation_fraction, cfg.seed)?;
            let mut train_model = |kind: DynamicsKind, settings| {
                let what = kind.stem().to_uppercase();
                on_event(StudyEvent::Stage(format!("training the {what}")));
                DynamicsModel::train(kind, &train, &val, settings, backend, &mut |r| {
                    on_event(StudyEvent::Epoch {
                        what: what.clone(),
                        epoch: r.epoch,
                        epochs: r.epochs,
                    });
                    crate::train::EpochControl::Continue(())
                })
            };
            let idm = train_model(DynamicsKind::Idm, &p.dynamics.idm)?;
            let fdm = train_model(DynamicsKind::Fdm, &p.dynamics.fdm)?;
            if let Some(dir) = &cfg.dynamics_cache {
                save_dynamics(dir, &key, &idm, &fdm, &data)?;
            }
            (idm, fdm, val)
        }
    };
    let dynamics_eval = vec![idm.evaluate(&val)?, fdm.evaluate(&val)?];
    let scorer = FeasibilityModel::new(idm, fdm, cfg.feasibility)?;
    // Scores the robot's held-out motion once: the calibration also reports its mean w.
    let calibration = scorer.calibrate_sigma_w(&val, 0.95, 0.5)?;
    let robot_label_quality = robot_label_quality(scorer.idm(), &val)?;
    Ok(ScoringModels {
        scorer,
        dynamics_eval,
        calibration,
        robot_label_quality,
    })
}
