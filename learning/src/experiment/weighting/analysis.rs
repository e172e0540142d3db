//! From the cells to the experiment's tables: success per factor, dose and arm with its
//! hierarchical-bootstrap interval over seeds and trials, the paired differences between arms
//! (and the harm of the dose), the AUROC of w against the tags, and each factor's reading by
//! the rule of the design.

use serde::{Deserialize, Serialize};

use super::cell::CellResult;
use super::design::{Arm, Factor, WeightingDesign};
use crate::error::{LearningError, LearningResult};
use crate::resampling::{Interval, hierarchical_bootstrap, paired_difference};

/// Success of one arm at one dose of one factor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmPoint {
    /// The factor.
    pub factor: Factor,
    /// The dose.
    pub dose: f64,
    /// The arm.
    pub arm: Arm,
    /// Success rate with its interval.
    pub success: Interval,
    /// Trials in all.
    pub trials: usize,
}

/// A paired difference of two arms (or of one arm at two doses) for one factor and dose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contrast {
    /// The factor.
    pub factor: Factor,
    /// The dose.
    pub dose: f64,
    /// What is compared ("weighted_by_w − unweighted").
    pub what: String,
    /// The difference with its interval (`None`: an arm is missing).
    pub difference: Option<Interval>,
}

/// How a factor reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reading {
    /// Harm, detected, and weighting by w beats no weighting.
    Support,
    /// Harm, detected, and weighting by w gains less than the equivalence margin.
    Refutation,
    /// Harm and detection, but the interval spans both 0 and the margin.
    Inconclusive,
    /// Harm, but w does not detect the habit.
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
            Self::Support => "support: the habit harms, w detects it, weighting by w recovers success",
            Self::Refutation => {
                "refutation: the habit harms and w detects it, yet weighting by w gains less than the margin"
            }
            Self::Inconclusive => {
                "inconclusive: harm and detection, the weighting effect's interval is too wide"
            }
            Self::NotDetected => "not detected: the habit harms, but w does not tell its rows apart",
            Self::NotTestable => "not testable on this bench: the habit does no measurable harm",
            Self::ControlPasses => "control passes: w does not flag the feasible pause",
            Self::ControlFlagged => "control fails: w flags the feasible pause",
        }
    }
}

/// One factor's summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FactorSummary {
    /// The factor.
    pub factor: Factor,
    /// Mean AUROC of low w against the tags over its cells with a dose above 0.
    pub auroc: Option<f64>,
    /// Lowest and highest AUROC of those cells.
    pub auroc_range: Option<(f64, f64)>,
    /// Mean w of the injected and of the clean pose rows over those cells.
    pub mean_w_injected: f64,
    /// See `mean_w_injected`.
    pub mean_w_clean: f64,
    /// Unweighted success at the top dose minus at dose 0.
    pub harm: Option<Interval>,
    /// weighted_by_w − unweighted at the top dose.
    pub weighting_effect: Option<Interval>,
    /// The reading.
    pub reading: Reading,
}

/// Everything the report shows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExperimentSummary {
    /// Success per factor, dose and arm.
    pub points: Vec<ArmPoint>,
    /// The paired differences.
    pub contrasts: Vec<Contrast>,
    /// Per factor.
    pub factors: Vec<FactorSummary>,
}

/// The contrasts the report gives at every non-zero dose: (a, b) means a − b.
pub const CONTRASTS: [(Arm, Arm); 4] = [
    (Arm::WeightedByW, Arm::Unweighted),
    (Arm::WeightedByW, Arm::Shuffled),
    (Arm::Oracle, Arm::Unweighted),
    (Arm::Dropped, Arm::Unweighted),
];

/// Per seed (in the design's order), the trials' successes of `arm` in the cell of `factor`
/// at `dose` (the baseline cell at dose 0).
fn groups(
    design: &WeightingDesign,
    results: &[CellResult],
    factor: Factor,
    dose: f64,
    arm: Arm,
) -> Vec<Vec<f64>> {
    design
        .seeds
        .iter()
        .map(|&seed| {
            results
                .iter()
                .find(|r| {
                    r.cell.seed == seed
                        && if dose > 0.0 {
                            r.cell.factor == Some(factor) && same_dose(r.cell.dose, dose)
                        } else {
                            r.cell.factor.is_none()
                        }
                })
                .and_then(|r| r.arm(arm))
                .map(|a| a.success.iter().map(|s| f64::from(u8::from(*s))).collect())
                .unwrap_or_default()
        })
        .collect()
}

fn same_dose(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

/// Summarise `results`, which must hold every cell of `design`.
pub fn summarize(design: &WeightingDesign, results: &[CellResult]) -> LearningResult<ExperimentSummary> {
    let cells = design.cells();
    let missing: Vec<usize> = cells
        .iter()
        .filter(|c| {
            !results
                .iter()
                .any(|r| r.cell.index == c.index && r.key == design.cell_key(c))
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
    let b = &design.bootstrap;
    let top = design.doses.iter().copied().fold(0.0, f64::max);
    let mut points = Vec::new();
    let mut contrasts = Vec::new();
    let mut factors = Vec::new();
    for &factor in &design.factors {
        for &dose in &design.doses {
            for &arm in &design.arms {
                let g = groups(design, results, factor, dose, arm);
                points.push(ArmPoint {
                    factor,
                    dose,
                    arm,
                    trials: g.iter().map(Vec::len).sum(),
                    success: hierarchical_bootstrap(&g, b),
                });
            }
            if dose > 0.0 {
                for (a, c) in CONTRASTS {
                    if design.arms.contains(&a) && design.arms.contains(&c) {
                        contrasts.push(Contrast {
                            factor,
                            dose,
                            what: format!("{} − {}", a.as_str(), c.as_str()),
                            difference: paired_difference(
                                &groups(design, results, factor, dose, a),
                                &groups(design, results, factor, dose, c),
                                b,
                            ),
                        });
                    }
                }
            }
        }
        let harm = paired_difference(
            &groups(design, results, factor, top, Arm::Unweighted),
            &groups(design, results, factor, 0.0, Arm::Unweighted),
            b,
        );
        contrasts.push(Contrast {
            factor,
            dose: top,
            what: format!("unweighted at {:.0} % − at 0 %", top * 100.0),
            difference: harm,
        });
        let weighting_effect = paired_difference(
            &groups(design, results, factor, top, Arm::WeightedByW),
            &groups(design, results, factor, top, Arm::Unweighted),
            b,
        );
        let injected: Vec<&CellResult> = results
            .iter()
            .filter(|r| r.cell.factor == Some(factor) && r.cell.dose > 0.0)
            .collect();
        let aurocs: Vec<f64> = injected.iter().filter_map(|r| r.detection.auroc).collect();
        let mean_of = |f: &dyn Fn(&CellResult) -> f64| {
            let v: Vec<f64> = injected.iter().map(|r| f(r)).filter(|x| x.is_finite()).collect();
            crate::stats::mean_sd(&v).0
        };
        let auroc = (!aurocs.is_empty()).then(|| aurocs.iter().sum::<f64>() / aurocs.len() as f64);
        let reading = read(design, factor, auroc, harm, weighting_effect);
        factors.push(FactorSummary {
            factor,
            auroc,
            auroc_range: (!aurocs.is_empty()).then(|| {
                (
                    aurocs.iter().copied().fold(f64::INFINITY, f64::min),
                    aurocs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                )
            }),
            mean_w_injected: mean_of(&|r| r.detection.mean_w_injected),
            mean_w_clean: mean_of(&|r| r.detection.mean_w_clean),
            harm,
            weighting_effect,
            reading,
        });
    }
    Ok(ExperimentSummary {
        points,
        contrasts,
        factors,
    })
}

/// The design's rule applied to one factor.
pub fn read(
    design: &WeightingDesign,
    factor: Factor,
    auroc: Option<f64>,
    harm: Option<Interval>,
    effect: Option<Interval>,
) -> Reading {
    let rule = &design.rule;
    let detected = auroc.is_some_and(|a| a >= rule.min_auroc);
    if !factor.kind.is_infeasible() {
        return if detected {
            Reading::ControlFlagged
        } else {
            Reading::ControlPasses
        };
    }
    let harmed = harm.is_some_and(|h| h.high < 0.0);
    match (harmed, detected, effect) {
        (false, _, _) => Reading::NotTestable,
        (true, false, _) => Reading::NotDetected,
        (true, true, Some(e)) if e.low > 0.0 => Reading::Support,
        (true, true, Some(e)) if e.high < rule.equivalence_margin => Reading::Refutation,
        (true, true, _) => Reading::Inconclusive,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fabco_hw::sim::{HabitKind, InjectionPhase, ParticipantConfig};

    fn iv(low: f64, high: f64) -> Option<Interval> {
        Some(Interval {
            mean: (low + high) / 2.0,
            low,
            high,
            level: 0.95,
        })
    }

    #[test]
    fn the_rule_reads_each_case() {
        let d = WeightingDesign::preset("smoke", &ParticipantConfig::shipped(), "b").expect("d");
        let jump = Factor {
            kind: HabitKind::Jump,
            phase: InjectionPhase::Approach,
        };
        let pause = Factor {
            kind: HabitKind::Pause,
            phase: InjectionPhase::Approach,
        };
        let harm = iv(-0.4, -0.1);
        assert_eq!(read(&d, jump, Some(0.9), harm, iv(0.02, 0.2)), Reading::Support);
        assert_eq!(
            read(&d, jump, Some(0.9), harm, iv(-0.1, 0.04)),
            Reading::Refutation
        );
        assert_eq!(
            read(&d, jump, Some(0.9), harm, iv(-0.1, 0.2)),
            Reading::Inconclusive
        );
        assert_eq!(
            read(&d, jump, Some(0.6), harm, iv(0.02, 0.2)),
            Reading::NotDetected
        );
        assert_eq!(
            read(&d, jump, Some(0.9), iv(-0.2, 0.05), iv(0.02, 0.2)),
            Reading::NotTestable
        );
        assert_eq!(read(&d, pause, Some(0.3), harm, None), Reading::ControlPasses);
        assert_eq!(read(&d, pause, Some(0.85), harm, None), Reading::ControlFlagged);
    }

    #[test]
    fn a_summary_needs_every_cell() {
        let d = WeightingDesign::preset("smoke", &ParticipantConfig::shipped(), "b").expect("d");
        let e = summarize(&d, &[]).unwrap_err().to_string();
        assert!(e.contains("6 of 6 cells are not done"), "{e}");
    }
}
