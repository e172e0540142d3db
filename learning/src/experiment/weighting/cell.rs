//! One cell of the experiment: every participant's demonstrations for the cell's seed (the
//! same starts and motions for every dose and factor of that seed; the habit injected into a
//! seeded choice of `round(dose × demonstrations)` of them, nested across doses), scored with
//! the IDM/FDM of the cell's dynamics seed and tagged by habit and by the arm's limits; then
//! each arm's policy trained on the pooled rows under each loss and rolled out on the seed's
//! paired trials. The result is written as JSON under its cache key.

use std::path::{Path, PathBuf};

use fabco_hw::sim::{HabitKind, Injection, Participant};
use fabco_hw::{ArmLimits, BenchConfig, Demonstration, InfeasibilityKind, TaskScene};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

use super::arms::{CellRows, TaggedDemonstration};
use super::base::RecordedDemonstration;
use super::design::{Arm, Cell, WeightingDesign};
use crate::backend::SelectedBackend;
use crate::data::MinMax;
use crate::error::{LearningError, LearningResult};
use crate::experiment::detection::{TagDetection, TagScores};
use crate::feasibility::FeasibilityReport;
use crate::pipeline::PairedTrials;
use crate::pipeline::simulated_take;
use crate::pipeline::{Scorer, score_demonstration};
use crate::policy::{Method, Policy};
use crate::train::{Loss, keep_training};

/// Seed salt of the choice of the demonstrations that carry the habit.
const CHOICE_SALT: u64 = 0xD05E;
/// Seed salt of one demonstration's motion and capture.
const DEMO_SALT: u64 = 0xDE30;

/// What an arm did in a cell under one loss.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmTrials {
    /// The arm.
    pub arm: Arm,
    /// The policy loss.
    pub loss: Loss,
    /// Rows it trained on (for `dropped`, after the habit's rows left).
    pub training_rows: usize,
    /// The outcome of each trial (the ids of `fabco_hw::OutcomeKind`), in the order of the
    /// seed's paired starts.
    pub outcomes: Vec<String>,
    /// Success per trial.
    pub success: Vec<bool>,
    /// Validation loss of the kept epoch with every row at weight 1 (comparable across arms).
    #[serde(with = "crate::serde_nan")]
    pub final_val_loss_unweighted: f64,
    /// The same under the arm's weights (what its checkpoint selection saw).
    #[serde(with = "crate::serde_nan")]
    pub final_val_loss_weighted: f64,
    /// Every training row had weight 1 (such an arm trains exactly as unweighted).
    pub all_weights_one: bool,
}

/// One training row's ground truth and w (the rows of `rows.csv`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RowTruth {
    /// The demonstration (pooled index in the cell).
    pub demonstration: usize,
    /// w of the row (the design's sigma_w).
    pub w: f64,
    /// A habit at either end of the transition.
    pub habit: bool,
    /// The limit the transition breaks, if any.
    pub infeasible: Option<InfeasibilityKind>,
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
    /// The scoring of that w.
    pub scoring: crate::feasibility::Scoring,
    /// sigma_w of the `w-calibrated` arm (from the dynamics seed's held-out robot motion).
    pub calibrated_sigma_w: f64,
    /// How w told the habit's pose rows from the clean ones.
    pub detection: TagDetection,
    /// How w told the infeasible transitions from the others.
    pub infeasibility_detection: TagDetection,
    /// Each training row's truth.
    pub rows: Vec<RowTruth>,
    /// Each arm's trials, per loss.
    pub arms: Vec<ArmTrials>,
}

impl CellResult {
    /// The trials of `arm` under `loss`.
    pub fn arm(&self, arm: Arm, loss: Loss) -> Option<&ArmTrials> {
        self.arms.iter().find(|a| a.arm == arm && a.loss == loss)
    }
}

/// The IDM/FDM of one dynamics seed, as a scorer, and the calibrated sigma_w.
#[derive(Debug)]
pub struct DynamicsScorer {
    /// The dynamics seed.
    pub seed: u64,
    /// Scores at the design's sigma_w.
    pub scorer: Scorer,
    /// The `w-calibrated` arm's sigma_w.
    pub calibrated_sigma_w: f64,
}

/// What every cell shares: the bench, the scorers, the design, the backend.
#[derive(Debug)]
pub struct CellContext<'a> {
    /// The simulated bench.
    pub bench: &'a BenchConfig,
    /// One scorer per dynamics seed the cells need.
    pub scorers: &'a [DynamicsScorer],
    /// The design.
    pub design: &'a WeightingDesign,
    /// Where policies train.
    pub backend: &'a SelectedBackend,
    /// The recorded base's demonstrations (`None`: synthetic participants).
    pub recorded: Option<&'a [RecordedDemonstration]>,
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

/// A cell's demonstrations, each with the habit tag of every step.
type Takes = Vec<(Demonstration, Vec<Option<HabitKind>>)>;

/// Per demonstration of the cell (in the order of `carry`): the take and its habit tags, and
/// the takes the motion capture rejected, from the synthetic participants.
fn synthetic_takes(
    ctx: &CellContext<'_>,
    cell: &Cell,
    carry: &[bool],
    injection: Option<&Injection>,
) -> LearningResult<(Takes, usize)> {
    let d = ctx.design;
    let n = d.demonstrations_per_participant;
    let scene = TaskScene::new(ctx.bench);
    let (mut out, mut rejected_takes) = (Vec::with_capacity(carry.len()), 0);
    for (j, pc) in d.participants.iter().enumerate() {
        let mut person = Participant::new(pc.clone(), ctx.bench);
        person.restore(pc.best)?;
        for i in 0..n {
            let k = j * n + i;
            let mut rng = demo_rng(cell.seed, k);
            let inject = if carry[k] { injection } else { None };
            let take = simulated_take(
                &scene,
                ctx.bench,
                &mut rng,
                &mut |start, rng| person.demonstrate_with(&scene, start, rng, inject),
                &mut |_| {},
            )?;
            rejected_takes += take.rejected.len();
            let habit = take.motion.habit_tags(&take.demonstration.time_secs);
            out.push((take.demonstration, habit));
        }
    }
    Ok((out, rejected_takes))
}

/// The same from the recorded base: per participant, a seeded choice of up to
/// `demonstrations_per_participant` of theirs, the habit injected into those `carry` marks.
fn recorded_takes(
    ctx: &CellContext<'_>,
    cell: &Cell,
    recorded: &[RecordedDemonstration],
    carry: &[bool],
    injection: Option<&Injection>,
) -> LearningResult<Takes> {
    let d = ctx.design;
    let base = d.recorded.as_ref().ok_or_else(|| LearningError::InvalidSetting {
        field: "recorded".into(),
        reason: "recorded demonstrations given to a design without a recorded base".into(),
    })?;
    let scene = TaskScene::new(ctx.bench);
    let mut out = Vec::with_capacity(carry.len());
    for (j, p) in base.participants.iter().enumerate() {
        let mut theirs: Vec<&Demonstration> = recorded
            .iter()
            .filter(|r| r.participant == p.code)
            .map(|r| &r.demonstration)
            .collect();
        let mut pick = rand::rngs::StdRng::seed_from_u64(cell.seed ^ CHOICE_SALT ^ ((j as u64) << 40));
        theirs.shuffle(&mut pick);
        theirs.truncate(d.demonstrations_per_participant);
        for demo in theirs {
            let k = out.len();
            let mut rng = demo_rng(cell.seed, k);
            match injection.filter(|_| carry[k]) {
                Some(inj) => out.push(fabco_hw::sim::inject_into_recorded(
                    demo, &scene, ctx.bench, inj, &mut rng,
                )?),
                None => out.push((demo.clone(), vec![None; demo.len()])),
            }
        }
    }
    Ok(out)
}

/// The generator of demonstration `k` of a cell of `seed` (its motion, capture, habit side).
fn demo_rng(seed: u64, k: usize) -> rand::rngs::StdRng {
    rand::rngs::StdRng::seed_from_u64(
        seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ DEMO_SALT ^ ((k as u64) << 20),
    )
}

/// One demonstration of a cell with its truth.
struct Recorded {
    demo: Demonstration,
    report: FeasibilityReport,
    habit: Vec<Option<HabitKind>>,
    infeasible: Vec<Option<InfeasibilityKind>>,
}

/// Run `cell`.
pub fn run_cell(ctx: &CellContext<'_>, cell: &Cell) -> LearningResult<CellResult> {
    let d = ctx.design;
    let dynamics = ctx
        .scorers
        .iter()
        .find(|s| s.seed == cell.dynamics_seed)
        .ok_or_else(|| LearningError::InvalidSetting {
            field: "dynamics_seed".into(),
            reason: format!("no IDM/FDM of dynamics seed {} was prepared", cell.dynamics_seed),
        })?;
    let total = d.demonstrations_per_cell();
    let carry = injected_demonstrations(cell.seed, total, cell.dose);
    let injection = cell.factor.map(|f| Injection {
        kind: f.kind,
        phase: f.phase,
        sizes: d.sizes,
    });
    let (takes, rejected_takes) = match ctx.recorded {
        Some(recorded) => (
            recorded_takes(ctx, cell, recorded, &carry, injection.as_ref())?,
            0,
        ),
        None => synthetic_takes(ctx, cell, &carry, injection.as_ref())?,
    };
    let limits = ArmLimits::of_bench(ctx.bench);
    let mut demos: Vec<Recorded> = Vec::with_capacity(total);
    let (mut scores, mut inf_scores) = (TagScores::default(), TagScores::default());
    for (demo, habit) in takes {
        let report = score_demonstration(&dynamics.scorer, (&demo).into())?;
        let infeasible = limits.tag_transitions(&demo.interface, Some(&demo.tracked));
        scores.push(&report.pose_w, &habit);
        inf_scores.push_flags(
            &report.transition_w,
            &infeasible.iter().map(Option::is_some).collect::<Vec<_>>(),
            &report.valid,
        );
        demos.push(Recorded {
            demo,
            report,
            habit,
            infeasible,
        });
    }
    let mean_w = crate::stats::mean_sd(&demos.iter().map(|r| r.report.mean_w()).collect::<Vec<_>>()).0;
    let tagged: Vec<TaggedDemonstration<'_>> = demos
        .iter()
        .map(|r| TaggedDemonstration {
            demonstration: &r.demo,
            report: &r.report,
            habit: &r.habit,
            infeasible: &r.infeasible,
        })
        .collect();
    let rows = CellRows::new(
        &tagged,
        d.label_corruption.as_ref(),
        d.sigma_w,
        dynamics.calibrated_sigma_w,
    )?;
    let truth = row_truth(&demos, &rows);
    let trials = PairedTrials::new(ctx.bench, d.trials, cell.seed);
    let action_norm: MinMax = dynamics.scorer.idm().meta.normalization.action.clone();
    let mut arms = Vec::with_capacity(d.arms.len() * d.losses.len());
    for &loss in &d.losses {
        let mut settings = d.policy.clone();
        settings.train.seed = settings.train.seed.wrapping_add(cell.seed);
        settings.train.loss = loss;
        for &arm in &d.arms {
            let (data, fit) = rows.for_arm(arm, cell.seed, d.checkpoint);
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
            let h = &policy.meta.history;
            arms.push(ArmTrials {
                arm,
                loss,
                training_rows: if fit.drop_zero_weight_rows {
                    data.weights.iter().filter(|w| **w > 0.0).count()
                } else {
                    data.len()
                },
                outcomes: rollouts
                    .iter()
                    .map(|r| r.outcome.kind().as_str().to_owned())
                    .collect(),
                success: rollouts.iter().map(|r| r.outcome.is_success()).collect(),
                final_val_loss_unweighted: h.kept_val_loss_unweighted.unwrap_or(f64::NAN),
                final_val_loss_weighted: h.best_val_loss,
                all_weights_one: data.weights.iter().all(|w| w.to_bits() == 1.0_f64.to_bits()),
            });
        }
    }
    Ok(CellResult {
        key: d.cell_key(cell),
        cell: *cell,
        demonstrations: total,
        injected_demonstrations: carry.iter().filter(|c| **c).count(),
        rejected_takes,
        mean_w,
        scoring: dynamics.scorer.scoring().clone(),
        calibrated_sigma_w: dynamics.calibrated_sigma_w,
        detection: scores.summary(),
        infeasibility_detection: inf_scores.summary(),
        rows: truth,
        arms,
    })
}

/// The truth of every training row, in the rows' order.
fn row_truth(demos: &[Recorded], rows: &CellRows) -> Vec<RowTruth> {
    let mut out = Vec::with_capacity(rows.data.len());
    for (i, r) in demos.iter().enumerate() {
        for t in 0..r.demo.len() - 1 {
            if r.report.valid[t] {
                out.push(RowTruth {
                    demonstration: i,
                    w: r.report.transition_w[t],
                    habit: rows.habit[out.len()],
                    infeasible: r.infeasible[t],
                });
            }
        }
    }
    out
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
