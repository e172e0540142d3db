//! The rows each arm trains on: one set of demonstrations, one set of rows (state, IDM label, w,
//! the two ground-truth tags), and per arm the weights (or, for `dropped`, the rows) that
//! differ. Every arm sees the same rows in the same order, so that at dose 0 an arm whose weights
//! are all 1 trains exactly as `unweighted`.

use fabco_hw::Demonstration;
use fabco_hw::InfeasibilityKind;
use fabco_hw::sim::HabitKind;
use rand::SeedableRng;
use rand::seq::SliceRandom;

use super::design::{Arm, LabelCorruption};
use crate::error::{LearningError, LearningResult};
use crate::feasibility::FeasibilityReport;
use crate::policy::{LabelSource, PolicyData, PolicyFit};
use crate::train::Checkpoint;
use crate::weighting::WeightingRule;

/// Seed salt of the shuffle of w.
const SHUFFLE_SALT: u64 = 0x5A0F;

/// One demonstration of a cell: the recording, its feasibility and, per pose, the habit tag;
/// per transition, the infeasibility tag.
#[derive(Debug, Clone, Copy)]
pub struct TaggedDemonstration<'a> {
    /// The recording.
    pub demonstration: &'a Demonstration,
    /// Its feasibility at the design's sigma_w.
    pub report: &'a FeasibilityReport,
    /// Per pose: the habit injected there.
    pub habit: &'a [Option<HabitKind>],
    /// Per transition: the limit it breaks ([`fabco_hw::ArmLimits::tag_transitions`]).
    pub infeasible: &'a [Option<InfeasibilityKind>],
}

/// The training rows of a cell with w as their weights, and the ground truth of each row.
#[derive(Debug, Clone, PartialEq)]
pub struct CellRows {
    /// States, IDM labels (corrupted where the design says), w, demonstration of each row.
    pub data: PolicyData,
    /// True for a row (transition) with a habit at either end.
    pub habit: Vec<bool>,
    /// True for a row whose transition leaves the arm's limits.
    pub infeasible: Vec<bool>,
    /// Per demonstration, its feasibility report.
    reports: Vec<FeasibilityReport>,
    /// sigma_w of the reports, and the calibrated one.
    sigma_w: (f64, f64),
}

impl CellRows {
    /// The rows of `demos`, in the order [`PolicyData::from_pairs_weighted`] makes them, the
    /// labels of the injected habit's infeasible rows corrupted by `corruption`; `sigma_w` is the reports' and
    /// `calibrated_sigma_w` the `w-calibrated` arm's.
    pub fn new(
        demos: &[TaggedDemonstration<'_>],
        corruption: Option<&LabelCorruption>,
        sigma_w: f64,
        calibrated_sigma_w: f64,
    ) -> LearningResult<Self> {
        let mut data = PolicyData::from_pairs_weighted(
            demos.iter().map(|d| (d.demonstration, d.report)),
            &WeightingRule::W,
            LabelSource::Idm,
        )?;
        let (mut habit, mut infeasible) = (Vec::with_capacity(data.len()), Vec::with_capacity(data.len()));
        for (i, d) in demos.iter().enumerate() {
            let n = d.demonstration.len();
            if d.habit.len() != n || d.infeasible.len() + 1 != n {
                return Err(LearningError::Dimension {
                    what: format!("tags of demonstration {i}"),
                    expected: n,
                    got: d.habit.len().min(d.infeasible.len() + 1),
                });
            }
            for t in 0..n - 1 {
                if d.report.valid[t] {
                    habit.push(d.habit[t].is_some() || d.habit[t + 1].is_some());
                    infeasible.push(d.infeasible[t].is_some());
                }
            }
        }
        debug_assert_eq!(habit.len(), data.len());
        if let Some(c) = corruption {
            for ((a, bad), injected) in data.actions.iter_mut().zip(&infeasible).zip(&habit) {
                if *bad && *injected {
                    for (x, o) in a.iter_mut().zip(&c.offset_twist) {
                        *x += o;
                    }
                }
            }
        }
        Ok(Self {
            data,
            habit,
            infeasible,
            reports: demos.iter().map(|d| d.report.clone()).collect(),
            sigma_w: (sigma_w, calibrated_sigma_w),
        })
    }

    /// The rows of weight-1 copies of `self.data` with `weights`.
    fn with_weights(&self, weights: Vec<f64>) -> PolicyData {
        PolicyData {
            weights,
            ..self.data.clone()
        }
    }

    /// The weights `rule` gives the rows (the same rows as `self.data`).
    pub fn rule_weights(&self, rule: &WeightingRule) -> Vec<f64> {
        let (sigma, calibrated) = self.sigma_w;
        let mut out = Vec::with_capacity(self.data.len());
        for r in &self.reports {
            let weights = match (rule.needs_calibration(), r.at_sigma_w(sigma, calibrated)) {
                (true, Ok(at)) => WeightingRule::W.transition_weights(&at),
                (true, Err(_)) => vec![f64::NAN; r.transition_w.len()],
                (false, _) => rule.transition_weights(r),
            };
            out.extend(
                weights
                    .iter()
                    .zip(&r.valid)
                    .filter(|(_, ok)| **ok)
                    .map(|(w, _)| *w),
            );
        }
        debug_assert_eq!(out.len(), self.data.len());
        out
    }

    /// The rows and the fit of `arm` under the design's `checkpoint`. `seed` seeds the shuffle.
    pub fn for_arm(&self, arm: Arm, seed: u64, checkpoint: Checkpoint) -> (PolicyData, PolicyFit) {
        let fit = |weighted, drop| PolicyFit {
            weighted,
            checkpoint,
            drop_zero_weight_rows: drop,
        };
        let zero_on = |tags: &[bool]| tags.iter().map(|t| if *t { 0.0 } else { 1.0 }).collect();
        match arm {
            Arm::Rule(WeightingRule::Unweighted) => {
                (self.with_weights(vec![1.0; self.data.len()]), fit(false, false))
            }
            Arm::Rule(rule) => (self.with_weights(self.rule_weights(&rule)), fit(true, false)),
            Arm::InfeasibilityOracle => (self.with_weights(zero_on(&self.infeasible)), fit(true, false)),
            Arm::HabitOracle => (self.with_weights(zero_on(&self.habit)), fit(true, false)),
            Arm::Dropped => (self.with_weights(zero_on(&self.habit)), fit(false, true)),
            Arm::Shuffled => {
                let mut w = self.data.weights.clone();
                w.shuffle(&mut rand::rngs::StdRng::seed_from_u64(seed ^ SHUFFLE_SALT));
                (self.with_weights(w), fit(true, false))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three demonstrations of 4, 3 and 5 rows with distinct weights; rows 1, 2 of the first
    /// and 4 of the last of a habit, row 2 of the first infeasible.
    fn rows() -> CellRows {
        let demos = [4usize, 3, 5];
        let mut data = PolicyData::default();
        let (mut habit, mut infeasible, mut reports) = (Vec::new(), Vec::new(), Vec::new());
        for (d, n) in demos.iter().enumerate() {
            let mut w = Vec::new();
            for t in 0..*n {
                data.states.push([t as f64; crate::policy::STATE_DIM]);
                data.actions.push([d as f64; 6]);
                let x = 0.05 + 0.07 * (d * 10 + t) as f64;
                data.weights.push(x);
                w.push(x);
                data.demonstration.push(d);
                habit.push((d == 0 && (t == 1 || t == 2)) || (d == 2 && t == 4));
                infeasible.push(d == 0 && t == 2);
            }
            reports.push(FeasibilityReport {
                transition_w: w.clone(),
                residual: vec![[0.0; 6]; *n],
                idm_actions: vec![[0.0; 6]; *n],
                valid: vec![true; *n],
                pose_w: w,
                scoring: Default::default(),
            });
        }
        CellRows {
            data,
            habit,
            infeasible,
            reports,
            sigma_w: (0.15, 0.3),
        }
    }

    #[test]
    fn the_oracles_zero_exactly_their_tags_and_dropped_removes_the_habit_rows() {
        let r = rows();
        let (oracle, fit) = r.for_arm(Arm::HabitOracle, 0, Checkpoint::LastEpoch);
        assert!(fit.weighted && fit.checkpoint == Checkpoint::LastEpoch && !fit.drop_zero_weight_rows);
        for (w, inj) in oracle.weights.iter().zip(&r.habit) {
            assert_eq!(*w == 0.0, *inj);
        }
        let (inf, _) = r.for_arm(Arm::InfeasibilityOracle, 0, Checkpoint::LastEpoch);
        assert_eq!(inf.weights.iter().filter(|w| **w == 0.0).count(), 1);
        assert!(
            inf.weights[2].abs() < 1e-12,
            "only the infeasible row, not the habit's feasible ones"
        );
        let (dropped, fit) = r.for_arm(Arm::Dropped, 0, Checkpoint::BestValidation);
        assert!(!fit.weighted && fit.drop_zero_weight_rows && fit.checkpoint == Checkpoint::BestValidation);
        assert_eq!(
            dropped.weights, oracle.weights,
            "the same rows go; the fit drops them after the split"
        );
        let (unweighted, fit) = r.for_arm(Arm::UNWEIGHTED, 0, Checkpoint::LastEpoch);
        assert!(!fit.weighted && unweighted.weights.iter().all(|w| (w - 1.0).abs() < 1e-12));
        let (by_w, fit) = r.for_arm(Arm::W, 0, Checkpoint::LastEpoch);
        assert!(fit.weighted);
        assert_eq!(by_w.weights, r.data.weights);
        assert_eq!(by_w.states, unweighted.states, "every arm sees the same rows");
    }

    #[test]
    fn the_calibrated_arm_rescales_w_and_the_shuffle_moves_weights_across_demonstrations() {
        let r = rows();
        let (cal, _) = r.for_arm(Arm::Rule(WeightingRule::WCalibrated), 0, Checkpoint::LastEpoch);
        for (c, w) in cal.weights.iter().zip(&r.data.weights) {
            assert!((c - w.powf(0.25)).abs() < 1e-12, "sigma 0.15 -> 0.3: w^(1/4)");
        }
        let (shuffled, _) = r.for_arm(Arm::Shuffled, 3, Checkpoint::LastEpoch);
        let mut a = shuffled.weights.clone();
        let mut b = r.data.weights.clone();
        a.sort_by(f64::total_cmp);
        b.sort_by(f64::total_cmp);
        assert_eq!(a, b, "the same weights");
        let first_demo: f64 = shuffled.weights[..4].iter().sum();
        assert!(
            (first_demo - r.data.weights[..4].iter().sum::<f64>()).abs() > 1e-9,
            "moved across demonstrations"
        );
    }
}
