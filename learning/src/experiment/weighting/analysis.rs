//! From the cells to the experiment's tables: success per factor, dose, arm and loss with its
//! hierarchical-bootstrap interval over seeds and trials; the primary contrasts (each arm minus
//! unweighted, averaged over the non-zero doses) with intervals, seed-level paired t-tests and
//! Holm's correction; the harm of each habit; the AUROC of w against both tags; each rule's
//! reading by the design's rule; each rule against the habit oracle; the positive control's
//! verdict and the dose-0 identity check.

use serde::{Deserialize, Serialize};

use super::cell::CellResult;
use super::design::{Arm, Factor, WeightingDesign};
use crate::error::{LearningError, LearningResult};
use crate::resampling::{Interval, hierarchical_bootstrap, paired_difference};
use crate::train::Loss;

/// Success of one arm at one dose of one factor under one loss.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmPoint {
    /// The factor.
    pub factor: Factor,
    /// The dose.
    pub dose: f64,
    /// The arm.
    pub arm: Arm,
    /// The loss.
    pub loss: Loss,
    /// Success rate with its interval.
    pub success: Interval,
    /// Trials in all.
    pub trials: usize,
}

/// How one arm reads for one factor and loss.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reading {
    /// Harm, detected, and the rule beats unweighted (interval above 0, Holm p below alpha).
    Support,
    /// Harm, detected, and the rule gains less than the equivalence margin.
    Refutation,
    /// Harm and detection, but the interval spans both 0 and the margin.
    Inconclusive,
    /// Harm, but w does not detect the infeasible rows.
    NotDetected,
    /// The habit does no harm here.
    NotTestable,
    /// The control (a pause): w does not flag it.
    ControlPasses,
    /// The control: w flags it (a false alarm).
    ControlFlagged,
}

impl Reading {
    /// The words of the report.
    pub fn describe(self) -> &'static str {
        match self {
            Self::Support => "support",
            Self::Refutation => "refutation",
            Self::Inconclusive => "inconclusive",
            Self::NotDetected => "not detected",
            Self::NotTestable => "not testable (no harm)",
            Self::ControlPasses => "control passes",
            Self::ControlFlagged => "control flagged",
        }
    }
}

/// One arm minus unweighted (or minus the habit oracle) for one factor and loss, averaged over
/// the non-zero doses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contrast {
    /// The factor.
    pub factor: Factor,
    /// The loss.
    pub loss: Loss,
    /// The arm.
    pub arm: Arm,
    /// The arm it is compared with (unweighted, or the habit oracle).
    pub reference: Arm,
    /// The difference with its interval (`None`: an arm is missing).
    pub difference: Option<Interval>,
    /// Per seed, the difference of the success rates averaged over the doses.
    pub per_seed: Vec<f64>,
    /// The seed-level paired t-test's two-sided p.
    pub p: Option<f64>,
    /// Holm-corrected within its family (`None`: not in a family).
    pub p_holm: Option<f64>,
    /// The reading (contrasts against unweighted only).
    pub reading: Option<Reading>,
}

/// One factor under one loss.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FactorSummary {
    /// The factor.
    pub factor: Factor,
    /// The loss.
    pub loss: Loss,
    /// Mean AUROC of low w against the habit tag over its cells with a dose above 0.
    pub auroc_habit: Option<f64>,
    /// The same against the infeasibility tag.
    pub auroc_infeasible: Option<f64>,
    /// Mean w of the habit's pose rows and of the clean ones over those cells.
    pub mean_w_habit: f64,
    /// See `mean_w_habit`.
    pub mean_w_clean: f64,
    /// Mean w of the infeasible transitions over those cells.
    pub mean_w_infeasible: f64,
    /// Share of the habit's rows that are infeasible.
    pub infeasible_share_of_habit_rows: f64,
    /// Unweighted success averaged over the non-zero doses minus at dose 0.
    pub harm: Option<Interval>,
}

/// The positive control's verdict (designs with wrong labels only).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControlVerdict {
    /// Per loss: w − unweighted with its interval.
    pub effects: Vec<(Loss, Option<Interval>)>,
    /// Every interval above 0.
    pub passes: bool,
}

/// Everything the report shows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExperimentSummary {
    /// The seeds it reads (the design's, or with its extensions).
    pub seeds: Vec<u64>,
    /// Success per factor, dose, arm and loss.
    pub points: Vec<ArmPoint>,
    /// The primary contrasts (against unweighted) and each rule against the habit oracle.
    pub contrasts: Vec<Contrast>,
    /// Per factor and loss.
    pub factors: Vec<FactorSummary>,
    /// The positive control, when the design is one.
    pub control: Option<ControlVerdict>,
    /// At dose 0, every arm whose weights were all 1 gave the trials of unweighted.
    pub dose0_identical: bool,
}

impl ExperimentSummary {
    /// The contrast of `arm` against `reference`.
    pub fn contrast(&self, factor: Factor, loss: Loss, arm: Arm, reference: Arm) -> Option<&Contrast> {
        self.contrasts
            .iter()
            .find(|c| c.factor == factor && c.loss == loss && c.arm == arm && c.reference == reference)
    }
}

fn same_dose(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

/// The cell of `seed` for `factor` at `dose` (the baseline at dose 0).
fn cell_of(results: &[CellResult], seed: u64, factor: Factor, dose: f64) -> Option<&CellResult> {
    results.iter().find(|r| {
        r.cell.seed == seed
            && if dose > 0.0 {
                r.cell.factor == Some(factor) && same_dose(r.cell.dose, dose)
            } else {
                r.cell.factor.is_none()
            }
    })
}

/// Per seed, the trials' successes of `arm` under `loss` at each of `doses`, concatenated
/// (trial i of dose a paired with trial i of dose a in another arm).
fn groups(
    design: &WeightingDesign,
    results: &[CellResult],
    factor: Factor,
    doses: &[f64],
    arm: Arm,
    loss: Loss,
) -> Vec<Vec<f64>> {
    design
        .seeds
        .iter()
        .map(|&seed| {
            doses
                .iter()
                .flat_map(|&dose| {
                    cell_of(results, seed, factor, dose)
                        .and_then(|r| r.arm(arm, loss))
                        .map(|a| {
                            a.success
                                .iter()
                                .map(|s| f64::from(u8::from(*s)))
                                .collect::<Vec<_>>()
                        })
                        .unwrap_or_default()
                })
                .collect()
        })
        .collect()
}

fn mean(v: &[f64]) -> f64 {
    crate::stats::mean_sd(v).0
}

/// Holm's step-down adjustment of `p` (in place; `None` stays).
pub fn holm(p: &mut [Option<f64>]) {
    let mut order: Vec<usize> = (0..p.len()).filter(|&i| p[i].is_some()).collect();
    order.sort_by(|&a, &b| p[a].unwrap_or(1.0).total_cmp(&p[b].unwrap_or(1.0)));
    let m = order.len();
    let mut running: f64 = 0.0;
    for (rank, &i) in order.iter().enumerate() {
        let adjusted = (p[i].unwrap_or(1.0) * (m - rank) as f64).min(1.0);
        running = running.max(adjusted);
        p[i] = Some(running);
    }
}

/// An error naming the cells of `design` that `results` does not hold yet.
fn check_every_cell_done(design: &WeightingDesign, results: &[CellResult]) -> LearningResult<()> {
    let cells = design.cells();
    let missing: Vec<usize> = cells
        .iter()
        .filter(|c| {
            let key = design.cell_key(c);
            !results.iter().any(|r| {
                r.cell.seed == c.seed
                    && r.cell.factor == c.factor
                    && same_dose(r.cell.dose, c.dose)
                    && r.key == key
            })
        })
        .map(|c| c.index)
        .collect();
    if !missing.is_empty() {
        return Err(LearningError::NotEnoughData(format!(
            "{} of {} cells are not done yet (for example cell {})",
            missing.len(),
            cells.len(),
            missing[0]
        )));
    }
    Ok(())
}

/// How well w found `factor`'s habit over its injected cells, and the harm the habit did.
fn factor_summary(
    results: &[CellResult],
    factor: Factor,
    loss: Loss,
    harm: Option<Interval>,
) -> FactorSummary {
    let injected: Vec<&CellResult> = results
        .iter()
        .filter(|r| r.cell.factor == Some(factor) && r.cell.dose > 0.0)
        .collect();
    let avg = |f: &dyn Fn(&CellResult) -> Option<f64>| {
        let v: Vec<f64> = injected
            .iter()
            .filter_map(|r| f(r))
            .filter(|x| x.is_finite())
            .collect();
        (!v.is_empty()).then(|| mean(&v))
    };
    let habit_rows: usize = injected
        .iter()
        .map(|r| r.rows.iter().filter(|x| x.habit).count())
        .sum();
    let both: usize = injected
        .iter()
        .map(|r| {
            r.rows
                .iter()
                .filter(|x| x.habit && x.infeasible.is_some())
                .count()
        })
        .sum();
    FactorSummary {
        factor,
        loss,
        auroc_habit: avg(&|r| r.detection.auroc),
        auroc_infeasible: avg(&|r| r.infeasibility_detection.auroc),
        mean_w_habit: avg(&|r| Some(r.detection.mean_w_injected)).unwrap_or(f64::NAN),
        mean_w_clean: avg(&|r| Some(r.detection.mean_w_clean)).unwrap_or(f64::NAN),
        mean_w_infeasible: avg(&|r| Some(r.infeasibility_detection.mean_w_injected)).unwrap_or(f64::NAN),
        infeasible_share_of_habit_rows: if habit_rows == 0 {
            f64::NAN
        } else {
            both as f64 / habit_rows as f64
        },
        harm,
    }
}

/// Holm's step-down within `loss`: the weighting rules × infeasible factors as one family, the
/// oracles and controls as another.
fn holm_per_loss(contrasts: &mut [Contrast], loss: Loss) {
    for rules in [true, false] {
        let members: Vec<usize> = contrasts
            .iter()
            .enumerate()
            .filter(|(_, c)| {
                c.loss == loss
                    && c.reference == Arm::UNWEIGHTED
                    && c.factor.kind.is_infeasible()
                    && c.arm.is_weighting_rule() == rules
            })
            .map(|(i, _)| i)
            .collect();
        let mut p: Vec<Option<f64>> = members.iter().map(|&i| contrasts[i].p).collect();
        holm(&mut p);
        for (&i, q) in members.iter().zip(p) {
            contrasts[i].p_holm = q;
        }
    }
}

/// The positive control's verdict: w − unweighted above zero under every loss.
fn control_verdict(design: &WeightingDesign, contrasts: &[Contrast]) -> Option<ControlVerdict> {
    design.label_corruption.map(|_| {
        let effects: Vec<(Loss, Option<Interval>)> = design
            .losses
            .iter()
            .map(|&loss| {
                let e = design.factors.iter().find_map(|&f| {
                    contrasts
                        .iter()
                        .find(|c| {
                            c.factor == f
                                && c.loss == loss
                                && c.arm == Arm::W
                                && c.reference == Arm::UNWEIGHTED
                        })
                        .and_then(|c| c.difference)
                });
                (loss, e)
            })
            .collect();
        ControlVerdict {
            passes: effects.iter().all(|(_, e)| e.is_some_and(|e| e.low > 0.0)),
            effects,
        }
    })
}

/// Summarise `results`, which must hold every cell of `design`.
pub fn summarize(design: &WeightingDesign, results: &[CellResult]) -> LearningResult<ExperimentSummary> {
    check_every_cell_done(design, results)?;
    let b = &design.bootstrap;
    let nonzero: Vec<f64> = design.doses.iter().copied().filter(|d| *d > 0.0).collect();
    let zero_per_dose: Vec<f64> = vec![0.0; nonzero.len()];
    let mut points = Vec::new();
    let mut contrasts = Vec::new();
    let mut factors = Vec::new();
    for &loss in &design.losses {
        for &factor in &design.factors {
            for &dose in &design.doses {
                for &arm in &design.arms {
                    let g = groups(design, results, factor, &[dose], arm, loss);
                    points.push(ArmPoint {
                        factor,
                        dose,
                        arm,
                        loss,
                        trials: g.iter().map(Vec::len).sum(),
                        success: hierarchical_bootstrap(&g, b),
                    });
                }
            }
            let unweighted = groups(design, results, factor, &nonzero, Arm::UNWEIGHTED, loss);
            let baseline = groups(design, results, factor, &zero_per_dose, Arm::UNWEIGHTED, loss);
            let harm = paired_difference(&unweighted, &baseline, b);
            factors.push(factor_summary(results, factor, loss, harm));
            for &arm in design.arms.iter().filter(|a| **a != Arm::UNWEIGHTED) {
                let a = groups(design, results, factor, &nonzero, arm, loss);
                contrasts.push(contrast(
                    design,
                    factor,
                    loss,
                    arm,
                    Arm::UNWEIGHTED,
                    &a,
                    &unweighted,
                ));
                if arm.is_weighting_rule() && design.arms.contains(&Arm::HabitOracle) {
                    let o = groups(design, results, factor, &nonzero, Arm::HabitOracle, loss);
                    contrasts.push(contrast(design, factor, loss, arm, Arm::HabitOracle, &a, &o));
                }
            }
        }
        holm_per_loss(&mut contrasts, loss);
    }
    for c in &mut contrasts {
        if c.reference == Arm::UNWEIGHTED {
            let f = factors
                .iter()
                .find(|f| f.factor == c.factor && f.loss == c.loss)
                .expect("every factor and loss is summarised");
            c.reading = Some(read(design, f, c));
        }
    }
    let control = control_verdict(design, &contrasts);
    Ok(ExperimentSummary {
        seeds: design.seeds.clone(),
        points,
        contrasts,
        factors,
        control,
        dose0_identical: dose0_identical(results),
    })
}

/// One contrast of `a` against `reference` (per-seed groups over the non-zero doses).
fn contrast(
    design: &WeightingDesign,
    factor: Factor,
    loss: Loss,
    arm: Arm,
    reference: Arm,
    a: &[Vec<f64>],
    r: &[Vec<f64>],
) -> Contrast {
    let per_seed: Vec<f64> = a
        .iter()
        .zip(r)
        .filter(|(x, y)| !x.is_empty() && x.len() == y.len())
        .map(|(x, y)| mean(x) - mean(y))
        .collect();
    let zeros = vec![0.0; per_seed.len()];
    let p = if per_seed.iter().all(|d| *d == 0.0) && per_seed.len() >= 2 {
        Some(1.0)
    } else {
        crate::stats::paired_t_test(&per_seed, &zeros).map(|t| t.p_two_sided)
    };
    Contrast {
        factor,
        loss,
        arm,
        reference,
        difference: paired_difference(a, r, &design.bootstrap),
        per_seed,
        p,
        p_holm: None,
        reading: None,
    }
}

/// The design's rule applied to one contrast against unweighted.
pub fn read(design: &WeightingDesign, f: &FactorSummary, c: &Contrast) -> Reading {
    let rule = &design.rule;
    let detected = f.auroc_infeasible.is_some_and(|a| a >= rule.min_auroc);
    if !f.factor.kind.is_infeasible() {
        let flagged = f.auroc_habit.is_some_and(|a| a >= rule.min_auroc);
        return if flagged {
            Reading::ControlFlagged
        } else {
            Reading::ControlPasses
        };
    }
    let harmed = f.harm.is_some_and(|h| h.high < 0.0);
    let significant = c.p_holm.is_none_or(|p| p < rule.alpha);
    match (harmed, detected, c.difference) {
        (false, _, _) => Reading::NotTestable,
        (true, false, _) => Reading::NotDetected,
        (true, true, Some(e)) if e.low > 0.0 && significant => Reading::Support,
        (true, true, Some(e)) if e.high < rule.equivalence_margin => Reading::Refutation,
        (true, true, _) => Reading::Inconclusive,
    }
}

/// At dose 0, every arm whose rows all had weight 1 gave exactly the outcomes of unweighted.
pub fn dose0_identical(results: &[CellResult]) -> bool {
    results.iter().filter(|r| r.cell.factor.is_none()).all(|r| {
        r.arms.iter().filter(|a| a.all_weights_one).all(|a| {
            r.arm(Arm::UNWEIGHTED, a.loss)
                .is_some_and(|u| u.outcomes == a.outcomes && u.success == a.success)
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::weighting::presets::DesignBase;
    use fabco_hw::sim::{HabitKind, InjectionPhase, ParticipantConfig};

    fn iv(low: f64, high: f64) -> Option<Interval> {
        Some(Interval {
            mean: (low + high) / 2.0,
            low,
            high,
            level: 0.95,
        })
    }

    fn design() -> WeightingDesign {
        let p = ParticipantConfig::shipped();
        WeightingDesign::preset(
            "smoke",
            DesignBase {
                participants: &p,
                bench_sha256: "b",
                window_steps: 2,
            },
        )
        .expect("d")
    }

    fn factor(kind: HabitKind) -> FactorSummary {
        FactorSummary {
            factor: Factor {
                kind,
                phase: InjectionPhase::Approach,
            },
            loss: Loss::L2,
            auroc_habit: Some(0.9),
            auroc_infeasible: Some(0.9),
            mean_w_habit: 0.2,
            mean_w_clean: 0.8,
            mean_w_infeasible: 0.1,
            infeasible_share_of_habit_rows: 0.5,
            harm: iv(-0.4, -0.1),
        }
    }

    fn contrast_with(difference: Option<Interval>, p_holm: Option<f64>) -> Contrast {
        Contrast {
            factor: factor(HabitKind::Jump).factor,
            loss: Loss::L2,
            arm: Arm::W,
            reference: Arm::UNWEIGHTED,
            difference,
            per_seed: vec![],
            p: p_holm,
            p_holm,
            reading: None,
        }
    }

    #[test]
    fn the_rule_reads_each_case() {
        let d = design();
        let jump = factor(HabitKind::Jump);
        let read_with = |f: &FactorSummary, e, p| read(&d, f, &contrast_with(e, p));
        assert_eq!(read_with(&jump, iv(0.02, 0.2), Some(0.01)), Reading::Support);
        assert_eq!(
            read_with(&jump, iv(0.02, 0.2), Some(0.2)),
            Reading::Inconclusive,
            "an interval above 0 that Holm does not keep is not support"
        );
        assert_eq!(read_with(&jump, iv(-0.1, 0.04), Some(0.5)), Reading::Refutation);
        assert_eq!(read_with(&jump, iv(-0.1, 0.2), Some(0.5)), Reading::Inconclusive);
        let mut undetected = jump.clone();
        undetected.auroc_infeasible = Some(0.6);
        assert_eq!(
            read_with(&undetected, iv(0.02, 0.2), Some(0.01)),
            Reading::NotDetected
        );
        let mut harmless = jump.clone();
        harmless.harm = iv(-0.2, 0.05);
        assert_eq!(
            read_with(&harmless, iv(0.02, 0.2), Some(0.01)),
            Reading::NotTestable
        );
        let mut pause = factor(HabitKind::Pause);
        pause.auroc_habit = Some(0.3);
        assert_eq!(read_with(&pause, None, None), Reading::ControlPasses);
        pause.auroc_habit = Some(0.85);
        assert_eq!(read_with(&pause, None, None), Reading::ControlFlagged);
    }

    #[test]
    fn holm_adjusts_step_down_and_keeps_the_order() {
        let mut p = vec![Some(0.01), Some(0.04), None, Some(0.03)];
        holm(&mut p);
        assert_eq!(p[2], None);
        let close = |a: Option<f64>, b: f64| (a.expect("p") - b).abs() < 1e-12;
        assert!(close(p[0], 0.03), "{p:?}");
        assert!(close(p[3], 0.06), "{p:?}");
        assert!(close(p[1], 0.06), "monotone: {p:?}");
    }

    #[test]
    fn a_summary_needs_every_cell() {
        let e = summarize(&design(), &[]).unwrap_err().to_string();
        assert!(e.contains("6 of 6 cells are not done"), "{e}");
    }
}
