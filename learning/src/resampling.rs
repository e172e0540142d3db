//! Statistics that separate an effect from noise over seeds: the hierarchical (two-stage)
//! bootstrap of a mean over seeds and the trials within each seed, the same for the paired
//! difference of two methods evaluated on the same seeds and trials, and the area under the
//! ROC curve of a score against ground-truth labels.
//!
//! The bootstrap resamples seeds with replacement, then trials with replacement within each
//! drawn seed, and takes the percentile interval of the resampled grand means (equal weight per
//! trial). It is deterministic for a given `seed`.

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

/// A mean with its percentile bootstrap interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// The mean of the data as observed.
    pub mean: f64,
    /// Lower end.
    pub low: f64,
    /// Upper end.
    pub high: f64,
    /// The confidence level (0.95).
    pub level: f64,
}

impl Interval {
    /// True when `x` lies inside.
    pub fn covers(&self, x: f64) -> bool {
        self.low <= x && x <= self.high
    }

    /// "0.62 [0.55, 0.70]".
    pub fn describe(&self, scale: f64, digits: usize) -> String {
        if !self.mean.is_finite() {
            return "–".into();
        }
        format!(
            "{:.d$} [{:.d$}, {:.d$}]",
            self.mean * scale,
            self.low * scale,
            self.high * scale,
            d = digits
        )
    }
}

/// How to bootstrap.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BootstrapSettings {
    /// Resamples (2000 by default).
    pub resamples: usize,
    /// Confidence level (0.95).
    pub level: f64,
    /// Seed of the resampling.
    pub seed: u64,
}

impl Default for BootstrapSettings {
    fn default() -> Self {
        Self {
            resamples: 2000,
            level: 0.95,
            seed: 0xB007,
        }
    }
}

fn grand_mean(groups: &[&Vec<f64>]) -> f64 {
    let (sum, n) = groups
        .iter()
        .copied()
        .flatten()
        .fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { f64::NAN } else { sum / n as f64 }
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    let f = pos - lo as f64;
    sorted[lo] * (1.0 - f) + sorted[hi] * f
}

/// The mean over every value of `groups` (one group per seed, one value per trial) with its
/// two-stage bootstrap interval. Empty groups are left out; no data gives NaN throughout.
pub fn hierarchical_bootstrap(groups: &[Vec<f64>], s: &BootstrapSettings) -> Interval {
    let groups: Vec<&Vec<f64>> = groups.iter().filter(|g| !g.is_empty()).collect();
    let mean = grand_mean(&groups);
    if groups.is_empty() || s.resamples == 0 {
        return Interval {
            mean,
            low: f64::NAN,
            high: f64::NAN,
            level: s.level,
        };
    }
    let mut rng = rand::rngs::StdRng::seed_from_u64(s.seed);
    let mut means = Vec::with_capacity(s.resamples);
    for _ in 0..s.resamples {
        let (mut sum, mut n) = (0.0, 0usize);
        for _ in 0..groups.len() {
            let g = groups[rng.random_range(0..groups.len())];
            for _ in 0..g.len() {
                sum += g[rng.random_range(0..g.len())];
                n += 1;
            }
        }
        means.push(sum / n as f64);
    }
    means.sort_by(f64::total_cmp);
    let tail = (1.0 - s.level) / 2.0;
    Interval {
        mean,
        low: percentile(&means, tail),
        high: percentile(&means, 1.0 - tail),
        level: s.level,
    }
}

/// The paired difference `a - b` of two arms evaluated on the same seeds and trials
/// (`a[s][t]` and `b[s][t]` from the same start), bootstrapped as the pairs. `None` when the
/// two do not pair up (different numbers of seeds or of trials within a seed).
pub fn paired_difference(a: &[Vec<f64>], b: &[Vec<f64>], s: &BootstrapSettings) -> Option<Interval> {
    if a.len() != b.len() || a.iter().zip(b).any(|(x, y)| x.len() != y.len()) {
        return None;
    }
    let diffs: Vec<Vec<f64>> = a
        .iter()
        .zip(b)
        .map(|(x, y)| x.iter().zip(y).map(|(p, q)| p - q).collect())
        .collect();
    Some(hierarchical_bootstrap(&diffs, s))
}

/// Area under the ROC curve of `score` for telling `positive` items from the others, with ties
/// counted half (the Mann-Whitney statistic over the number of pairs). `None` without both a
/// positive and a negative item. A score that is lower for the positives gives an AUROC below
/// 0.5: pass `-w` to ask how well a low w finds infeasible rows.
pub fn auroc(score: &[f64], positive: &[bool]) -> Option<f64> {
    let mut items: Vec<(f64, bool)> = score
        .iter()
        .zip(positive)
        .filter(|(s, _)| s.is_finite())
        .map(|(&s, &p)| (s, p))
        .collect();
    let n_pos = items.iter().filter(|(_, p)| *p).count();
    let n_neg = items.len() - n_pos;
    if n_pos == 0 || n_neg == 0 {
        return None;
    }
    items.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Ranks with ties averaged; AUROC = (sum of positive ranks - n_pos (n_pos + 1) / 2) / (n_pos n_neg).
    let mut rank_sum = 0.0;
    let mut i = 0;
    while i < items.len() {
        let mut j = i;
        while j + 1 < items.len() && items[j + 1].0.total_cmp(&items[i].0).is_eq() {
            j += 1;
        }
        let rank = (i + j) as f64 / 2.0 + 1.0;
        rank_sum += items[i..=j].iter().filter(|(_, p)| *p).count() as f64 * rank;
        i = j + 1;
    }
    let np = n_pos as f64;
    Some((rank_sum - np * (np + 1.0) / 2.0) / (np * n_neg as f64))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_distr::{Distribution, Normal};

    #[test]
    fn the_interval_covers_a_known_mean_at_about_its_rate() {
        // Seeds with their own offsets (between-seed spread) and trials around them.
        let truth = 0.6;
        let between = Normal::new(0.0, 0.1).expect("sd");
        let within = Normal::new(0.0, 0.3).expect("sd");
        let mut rng = rand::rngs::StdRng::seed_from_u64(42);
        let runs = 300;
        let mut covered = 0;
        for r in 0..runs {
            let groups: Vec<Vec<f64>> = (0..10)
                .map(|_| {
                    let offset = between.sample(&mut rng);
                    (0..20)
                        .map(|_| truth + offset + within.sample(&mut rng))
                        .collect()
                })
                .collect();
            let s = BootstrapSettings {
                resamples: 400,
                seed: r,
                ..BootstrapSettings::default()
            };
            covered += usize::from(hierarchical_bootstrap(&groups, &s).covers(truth));
        }
        let rate = covered as f64 / runs as f64;
        // The percentile bootstrap with 10 seeds runs a little narrow; 95 % nominal.
        assert!((0.88..=0.99).contains(&rate), "coverage {rate}");
    }

    #[test]
    fn paired_differences_need_pairs_and_see_a_constant_shift() {
        let a = vec![vec![1.0, 0.0, 1.0], vec![1.0, 1.0]];
        let b = vec![vec![0.0, 0.0, 1.0], vec![0.0, 1.0]];
        let d = paired_difference(&a, &b, &BootstrapSettings::default()).expect("pairs");
        assert!((d.mean - 0.4).abs() < 1e-12);
        assert!(d.low >= 0.0 && d.high <= 1.0);
        assert!(paired_difference(&a, &b[..1], &BootstrapSettings::default()).is_none());
        let same = paired_difference(&a, &a, &BootstrapSettings::default()).expect("pairs");
        assert_eq!((same.mean, same.low, same.high), (0.0, 0.0, 0.0));
    }

    #[test]
    fn auroc_of_perfect_random_and_tied_scores() {
        assert_eq!(
            auroc(&[0.1, 0.2, 0.8, 0.9], &[false, false, true, true]),
            Some(1.0)
        );
        assert_eq!(
            auroc(&[0.9, 0.8, 0.2, 0.1], &[false, false, true, true]),
            Some(0.0)
        );
        assert_eq!(
            auroc(&[0.5, 0.5, 0.5, 0.5], &[false, true, false, true]),
            Some(0.5)
        );
        assert_eq!(auroc(&[0.1, 0.2], &[true, true]), None);
        let a = auroc(&[0.1, 0.4, 0.35, 0.8], &[false, false, true, true]).expect("auroc");
        assert!((a - 0.75).abs() < 1e-12, "{a}");
    }

    #[test]
    fn no_data_gives_nan_not_a_panic() {
        let i = hierarchical_bootstrap(&[vec![], vec![]], &BootstrapSettings::default());
        assert!(i.mean.is_nan() && i.low.is_nan());
        assert_eq!(i.describe(100.0, 0), "–");
    }
}
