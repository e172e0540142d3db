//! The rows each arm trains on: one set of demonstrations, one set of rows (state, IDM label,
//! w, ground-truth tag), and per arm the weights (or, for `dropped`, the rows) that differ.

use fabco_hw::Demonstration;
use fabco_hw::sim::HabitKind;
use rand::SeedableRng;
use rand::seq::SliceRandom;

use super::design::Arm;
use crate::error::{LearningError, LearningResult};
use crate::feasibility::FeasibilityReport;
use crate::policy::{LabelSource, PolicyData, PolicyFit};
use crate::train::Checkpoint;

/// Seed salt of the within-demonstration shuffle of w.
const SHUFFLE_SALT: u64 = 0x5A0F;

/// The training rows of a cell with w as their weights, and which rows an injected habit made.
#[derive(Debug, Clone, PartialEq)]
pub struct CellRows {
    /// States, IDM labels, w, demonstration of each row.
    pub data: PolicyData,
    /// True for a row (transition) with a habit at either end.
    pub injected: Vec<bool>,
}

impl CellRows {
    /// The rows of `demos` (each with its feasibility and per-pose ground-truth tags), in the
    /// order [`PolicyData::from_pairs`] makes them.
    pub fn new(demos: &[(&Demonstration, &FeasibilityReport, &[Option<HabitKind>])]) -> LearningResult<Self> {
        let data = PolicyData::from_pairs(demos.iter().map(|(d, r, _)| (*d, *r)), true, LabelSource::Idm)?;
        let mut injected = Vec::with_capacity(data.len());
        for (i, (d, r, tags)) in demos.iter().enumerate() {
            if tags.len() != d.len() {
                return Err(LearningError::Dimension {
                    what: format!("habit tags of demonstration {i}"),
                    expected: d.len(),
                    got: tags.len(),
                });
            }
            for t in 0..d.len() - 1 {
                if r.valid[t] {
                    injected.push(tags[t].is_some() || tags[t + 1].is_some());
                }
            }
        }
        debug_assert_eq!(injected.len(), data.len());
        Ok(Self { data, injected })
    }

    /// The rows and the fit of `arm`. `seed` seeds the shuffle.
    pub fn for_arm(&self, arm: Arm, seed: u64) -> (PolicyData, PolicyFit) {
        let fit = |weighted| PolicyFit {
            weighted,
            checkpoint: Checkpoint::LastEpoch,
        };
        let mut data = self.data.clone();
        match arm {
            Arm::Unweighted => {
                data.weights.fill(1.0);
                (data, fit(false))
            }
            Arm::WeightedByW => (data, fit(true)),
            Arm::Oracle => {
                for (w, inj) in data.weights.iter_mut().zip(&self.injected) {
                    *w = if *inj { 0.0 } else { 1.0 };
                }
                (data, fit(true))
            }
            Arm::Shuffled => {
                shuffle_within_demonstrations(&mut data, seed);
                (data, fit(true))
            }
            Arm::Dropped => {
                let keep = |i: &usize| !self.injected[*i];
                let rows: Vec<usize> = (0..data.len()).filter(keep).collect();
                let pick = |v: &[[f64; 6]]| rows.iter().map(|&i| v[i]).collect::<Vec<_>>();
                let out = PolicyData {
                    states: rows.iter().map(|&i| data.states[i]).collect(),
                    actions: pick(&data.actions),
                    weights: vec![1.0; rows.len()],
                    demonstration: rows.iter().map(|&i| data.demonstration[i]).collect(),
                };
                (out, fit(false))
            }
        }
    }
}

/// Permute the weights among the rows of each demonstration (seeded): every demonstration keeps
/// its multiset of weights, the rows lose theirs.
pub fn shuffle_within_demonstrations(data: &mut PolicyData, seed: u64) {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed ^ SHUFFLE_SALT);
    let mut start = 0;
    while start < data.len() {
        let demo = data.demonstration[start];
        let end = (start..data.len())
            .find(|&i| data.demonstration[i] != demo)
            .unwrap_or(data.len());
        data.weights[start..end].shuffle(&mut rng);
        start = end;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three demonstrations of 4, 3 and 5 rows with distinct weights; rows 1, 2 of the first
    /// and 4 of the last injected.
    fn rows() -> CellRows {
        let demos = [4usize, 3, 5];
        let mut data = PolicyData::default();
        let mut injected = Vec::new();
        for (d, n) in demos.iter().enumerate() {
            for t in 0..*n {
                data.states.push([t as f64; crate::policy::STATE_DIM]);
                data.actions.push([d as f64; 6]);
                data.weights.push(0.05 + 0.07 * (d * 10 + t) as f64);
                data.demonstration.push(d);
                injected.push((d == 0 && (t == 1 || t == 2)) || (d == 2 && t == 4));
            }
        }
        CellRows { data, injected }
    }

    fn sorted(mut v: Vec<f64>) -> Vec<f64> {
        v.sort_by(f64::total_cmp);
        v
    }

    #[test]
    fn the_shuffled_arm_keeps_each_demonstrations_multiset_of_weights_and_moves_them() {
        let r = rows();
        let (shuffled, fit) = r.for_arm(Arm::Shuffled, 3);
        assert!(fit.weighted);
        assert_eq!(
            shuffled.states, r.data.states,
            "the rows stay, only their weights move"
        );
        for d in 0..3 {
            let of = |data: &PolicyData| {
                sorted(
                    data.weights
                        .iter()
                        .zip(&data.demonstration)
                        .filter(|(_, x)| **x == d)
                        .map(|(w, _)| *w)
                        .collect(),
                )
            };
            assert_eq!(of(&shuffled), of(&r.data), "demonstration {d}");
        }
        assert_ne!(shuffled.weights, r.data.weights, "a shuffle that moves nothing");
    }

    #[test]
    fn the_oracle_zeroes_exactly_the_injected_rows_and_dropped_removes_them() {
        let r = rows();
        let (oracle, fit) = r.for_arm(Arm::Oracle, 0);
        assert!(fit.weighted && fit.checkpoint == Checkpoint::LastEpoch);
        for (w, inj) in oracle.weights.iter().zip(&r.injected) {
            let one = (w - 1.0).abs() < 1e-12;
            assert!((*w == 0.0) == *inj && one != *inj);
        }
        let (dropped, fit) = r.for_arm(Arm::Dropped, 0);
        assert!(!fit.weighted);
        assert_eq!(dropped.len(), r.data.len() - 3);
        assert!(dropped.weights.iter().all(|w| (w - 1.0).abs() < 1e-12));
        assert_eq!(dropped.demonstration, vec![0, 0, 1, 1, 1, 2, 2, 2, 2]);
        let (unweighted, fit) = r.for_arm(Arm::Unweighted, 0);
        assert!(!fit.weighted && unweighted.weights.iter().all(|w| (w - 1.0).abs() < 1e-12));
        let (by_w, fit) = r.for_arm(Arm::WeightedByW, 0);
        assert!(fit.weighted);
        assert_eq!(by_w.weights, r.data.weights);
    }
}
