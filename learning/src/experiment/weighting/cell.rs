//! One cell of the experiment: every participant's demonstrations for the cell's seed (the
//! same starts and motions for every dose and factor of that seed; the habit injected into a
//! seeded choice of `round(dose × demonstrations)` of them, nested across doses), scored with
//! the experiment's IDM/FDM; then each arm's policy trained on the pooled rows and rolled out
//! on the seed's paired trials. The result is written as JSON under its cache key.

use std::path::{Path, PathBuf};

use fabco_hw::BenchConfig;
use fabco_hw::sim::{Injection, Participant};
use fabco_hw::{Demonstration, TaskScene};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

use super::arms::CellRows;
use super::design::{Arm, Cell, WeightingDesign};
use crate::backend::SelectedBackend;
use crate::data::MinMax;
use crate::error::{LearningError, LearningResult};
use crate::experiment::detection::{TagDetection, TagScores};
use crate::experiment::takes::take_with_retries;
use crate::feasibility::{FeasibilityModel, FeasibilityReport};
use crate::pipeline::PairedTrials;
use crate::policy::{Method, Policy};
use crate::train::keep_training;

/// Seed salt of the choice of the demonstrations that carry the habit.
const CHOICE_SALT: u64 = 0xD05E;
/// Seed salt of one demonstration's motion and capture.
const DEMO_SALT: u64 = 0xDE30;

/// What an arm did in a cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmTrials {
    /// The arm.
    pub arm: Arm,
    /// Rows it trained on.
    pub training_rows: usize,
    /// The outcome of each trial (the ids of `fabco_hw::OutcomeKind`), in the order of the
    /// seed's paired starts.
    pub outcomes: Vec<String>,
    /// Success per trial.
    pub success: Vec<bool>,
    /// The unweighted validation L1 of the kept (last) epoch.
    #[serde(with = "crate::serde_nan")]
    pub final_val_loss: f64,
}

/// A finished cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellResult {
    /// The cell's cache key ([`WeightingDesign::cell_key`]).
    pub key: String,
    /// The cell.
    pub cell: Cell,
    /// Demonstrations pooled over the participants.
    pub demonstrations: usize,
    /// Of them, those carrying the habit.
    pub injected_demonstrations: usize,
    /// Takes the motion capture rejected (made again).
    pub rejected_takes: usize,
    /// Mean w of the cell's demonstrations.
    #[serde(with = "crate::serde_nan")]
    pub mean_w: f64,
    /// How w told the injected pose rows from the clean ones.
    pub detection: TagDetection,
    /// Each arm's trials.
    pub arms: Vec<ArmTrials>,
}

impl CellResult {
    /// The trials of `arm`.
    pub fn arm(&self, arm: Arm) -> Option<&ArmTrials> {
        self.arms.iter().find(|a| a.arm == arm)
    }
}

/// What every cell shares: the bench, the scorer, the design, the backend.
#[derive(Debug)]
pub struct CellContext<'a> {
    /// The simulated bench.
    pub bench: &'a BenchConfig,
    /// The IDM/FDM scoring w.
    pub scorer: &'a FeasibilityModel,
    /// The design.
    pub design: &'a WeightingDesign,
    /// Where policies train.
    pub backend: &'a SelectedBackend,
}

/// The demonstrations of one seed that carry the habit at `dose`: the first
/// `round(dose × total)` of a seeded permutation (a larger dose adds to a smaller one's).
pub fn injected_demonstrations(seed: u64, total: usize, dose: f64) -> Vec<bool> {
    let mut order: Vec<usize> = (0..total).collect();
    order.shuffle(&mut rand::rngs::StdRng::seed_from_u64(seed ^ CHOICE_SALT));
    let k = ((dose * total as f64).round() as usize).min(total);
    let mut out = vec![false; total];
    for &i in &order[..k] {
        out[i] = true;
    }
    out
}

/// Run `cell`.
pub fn run_cell(ctx: &CellContext<'_>, cell: &Cell) -> LearningResult<CellResult> {
    let d = ctx.design;
    let n = d.demonstrations_per_participant;
    let total = n * d.participants.len();
    let carry = injected_demonstrations(cell.seed, total, cell.dose);
    let injection = cell.factor.map(|f| Injection {
        kind: f.kind,
        phase: f.phase,
        sizes: d.sizes,
    });
    let scene = TaskScene::new(ctx.bench);
    let mut demos: Vec<(
        Demonstration,
        FeasibilityReport,
        Vec<Option<fabco_hw::sim::HabitKind>>,
    )> = Vec::with_capacity(total);
    let (mut rejected_takes, mut scores) = (0, TagScores::default());
    for (j, pc) in d.participants.iter().enumerate() {
        let mut person = Participant::new(pc.clone(), ctx.bench);
        person.restore(pc.best)?;
        for i in 0..n {
            let k = j * n + i;
            let mut rng = rand::rngs::StdRng::seed_from_u64(
                cell.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ DEMO_SALT ^ ((k as u64) << 20),
            );
            let inject = if carry[k] { injection.as_ref() } else { None };
            let (motion, demo, rejected) = take_with_retries(&person, &scene, ctx.bench, &mut rng, inject)?;
            rejected_takes += rejected;
            let report = ctx.scorer.score(&demo.interface, Some(&demo.tracked))?;
            let tags = motion.habit_tags(&demo.time_secs);
            scores.push(&report.pose_w, &tags);
            demos.push((demo, report, tags));
        }
    }
    let mean_w = crate::stats::mean_sd(&demos.iter().map(|(_, r, _)| r.mean_w()).collect::<Vec<_>>()).0;
    let refs: Vec<(
        &Demonstration,
        &FeasibilityReport,
        &[Option<fabco_hw::sim::HabitKind>],
    )> = demos.iter().map(|(a, b, c)| (a, b, c.as_slice())).collect();
    let rows = CellRows::new(&refs)?;
    let trials = PairedTrials::new(ctx.bench, d.trials, cell.seed);
    let action_norm: MinMax = ctx.scorer.idm().meta.normalization.action.clone();
    let mut settings = d.policy.clone();
    settings.train.seed = settings.train.seed.wrapping_add(cell.seed);
    let mut arms = Vec::with_capacity(d.arms.len());
    for &arm in &d.arms {
        let (data, fit) = rows.for_arm(arm, cell.seed);
        let method = if fit.weighted {
            Method::Fabco
        } else {
            Method::FabcoNoWeighting
        };
        let policy = Policy::train_with(
            &data,
            method,
            fit,
            &settings,
            &action_norm,
            ctx.backend,
            &mut keep_training,
        )?;
        let rollouts = trials.evaluate(&policy, ctx.bench, None, &mut |_| {})?;
        arms.push(ArmTrials {
            arm,
            training_rows: data.len(),
            outcomes: rollouts
                .iter()
                .map(|r| r.outcome.kind().as_str().to_owned())
                .collect(),
            success: rollouts.iter().map(|r| r.outcome.is_success()).collect(),
            final_val_loss: policy.meta.history.best_val_loss,
        });
    }
    Ok(CellResult {
        key: d.cell_key(cell),
        cell: *cell,
        demonstrations: total,
        injected_demonstrations: carry.iter().filter(|c| **c).count(),
        rejected_takes,
        mean_w,
        detection: scores.summary(),
        arms,
    })
}

/// The cells folder of an experiment folder.
pub fn cells_dir(out: &Path) -> PathBuf {
    out.join("cells")
}

/// The file of `cell` with `key`.
pub fn cell_path(out: &Path, cell: &Cell, key: &str) -> PathBuf {
    cells_dir(out).join(format!(
        "cell-{:04}-{}.json",
        cell.index,
        &key[..16.min(key.len())]
    ))
}

/// Write a finished cell (atomically: a run killed while writing leaves no half file).
pub fn save_cell(out: &Path, result: &CellResult) -> LearningResult<()> {
    let dir = cells_dir(out);
    std::fs::create_dir_all(&dir).map_err(crate::error::io_err(&dir))?;
    let path = cell_path(out, &result.cell, &result.key);
    let text = serde_json::to_string(result).map_err(|e| LearningError::Malformed {
        path: path.display().to_string(),
        record: 0,
        reason: e.to_string(),
    })?;
    crate::error::write_atomically(&path, text.as_bytes())
}

/// The finished result of `cell` in `out` when there is one with the expected `key` (a file
/// that does not parse or has another key is ignored with a warning and the cell runs again).
pub fn load_cell(out: &Path, cell: &Cell, key: &str) -> Option<CellResult> {
    let path = cell_path(out, cell, key);
    let text = std::fs::read_to_string(&path).ok()?;
    match serde_json::from_str::<CellResult>(&text) {
        Ok(r) if r.key == key && r.cell == *cell => Some(r),
        Ok(_) => {
            log::warn!(
                "{} belongs to another design; running the cell again",
                path.display()
            );
            None
        }
        Err(e) => {
            log::warn!("{} does not parse ({e}); running the cell again", path.display());
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn doses_choose_nested_sets_of_demonstrations_of_the_right_size() {
        let quarter = injected_demonstrations(4, 40, 0.25);
        let half = injected_demonstrations(4, 40, 0.5);
        assert_eq!(quarter.iter().filter(|c| **c).count(), 10);
        assert_eq!(half.iter().filter(|c| **c).count(), 20);
        assert!(
            quarter.iter().zip(&half).all(|(q, h)| !*q || *h),
            "25 % inside 50 %"
        );
        assert!(injected_demonstrations(4, 40, 0.0).iter().all(|c| !*c));
        assert_ne!(
            injected_demonstrations(5, 40, 0.5),
            half,
            "another seed, another choice"
        );
    }
}
