//! Feature statistics as LeRobot keeps them (`meta/stats.json` for the dataset, `stats/...`
//! columns per episode): per dimension min, max, mean, std (population), count and the
//! quantiles q01, q10, q50, q90, q99.
//!
//! LeRobot estimates its quantiles from a 5000-bin histogram per episode and averages them over
//! episodes; here they are exact over the frames they describe (numpy's default linear
//! interpolation between order statistics), which is what the histogram approximates.

use fabco_learning::feasibility::quantile_sorted;
use serde::Serialize;

/// The quantiles LeRobot computes, with their key names.
pub const QUANTILES: [(f64, &str); 5] = [
    (0.01, "q01"),
    (0.10, "q10"),
    (0.50, "q50"),
    (0.90, "q90"),
    (0.99, "q99"),
];

/// Names of the float statistics, in LeRobot's order.
pub const FLOAT_STAT_KEYS: [&str; 9] = ["min", "max", "mean", "std", "q01", "q10", "q50", "q90", "q99"];

/// Statistics of one feature, one entry per dimension.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FeatureStats {
    /// Smallest value.
    pub min: Vec<f64>,
    /// Largest value.
    pub max: Vec<f64>,
    /// Mean.
    pub mean: Vec<f64>,
    /// Population standard deviation.
    pub std: Vec<f64>,
    /// Frames counted (one entry).
    pub count: Vec<u64>,
    /// 1 % quantile.
    pub q01: Vec<f64>,
    /// 10 % quantile.
    pub q10: Vec<f64>,
    /// Median.
    pub q50: Vec<f64>,
    /// 90 % quantile.
    pub q90: Vec<f64>,
    /// 99 % quantile.
    pub q99: Vec<f64>,
}

impl FeatureStats {
    /// Statistics of `values`, frames of `width` values each, row after row. Empty input gives
    /// count 0 and NaN elsewhere (never written: an episode has at least two frames).
    pub fn of(values: &[f64], width: usize) -> Self {
        let n = values.len().checked_div(width).unwrap_or(0);
        let mut s = Self {
            min: Vec::with_capacity(width),
            max: Vec::with_capacity(width),
            mean: Vec::with_capacity(width),
            std: Vec::with_capacity(width),
            count: vec![n as u64],
            q01: Vec::with_capacity(width),
            q10: Vec::with_capacity(width),
            q50: Vec::with_capacity(width),
            q90: Vec::with_capacity(width),
            q99: Vec::with_capacity(width),
        };
        for d in 0..width {
            let mut col: Vec<f64> = (0..n).map(|r| values[r * width + d]).collect();
            if col.is_empty() {
                for v in [&mut s.min, &mut s.max, &mut s.mean, &mut s.std] {
                    v.push(f64::NAN);
                }
                for v in [&mut s.q01, &mut s.q10, &mut s.q50, &mut s.q90, &mut s.q99] {
                    v.push(f64::NAN);
                }
                continue;
            }
            col.sort_by(f64::total_cmp);
            let mean = col.iter().sum::<f64>() / n as f64;
            let var = col.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
            s.min.push(col[0]);
            s.max.push(col[n - 1]);
            s.mean.push(mean);
            s.std.push(var.sqrt());
            let qs: Vec<f64> = QUANTILES.iter().map(|(q, _)| quantile_sorted(&col, *q)).collect();
            s.q01.push(qs[0]);
            s.q10.push(qs[1]);
            s.q50.push(qs[2]);
            s.q90.push(qs[3]);
            s.q99.push(qs[4]);
        }
        s
    }

    /// The float statistics in the order of [`FLOAT_STAT_KEYS`] (count apart).
    pub fn float_stats(&self) -> [&[f64]; 9] {
        [
            &self.min, &self.max, &self.mean, &self.std, &self.q01, &self.q10, &self.q50, &self.q90,
            &self.q99,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_match_numpy_on_a_known_column() {
        // 0..=100 in one dimension, 100 - x in the other.
        let v: Vec<f64> = (0..=100)
            .flat_map(|x| [f64::from(x), 100.0 - f64::from(x)])
            .collect();
        let s = FeatureStats::of(&v, 2);
        assert_eq!(s.count, vec![101]);
        assert!((s.mean[0] - 50.0).abs() < 1e-12 && (s.mean[1] - 50.0).abs() < 1e-12);
        // numpy: np.std(np.arange(101)) = 29.154759474226502
        assert!((s.std[0] - 29.154_759_474_226_502).abs() < 1e-9);
        assert!((s.q01[0] - 1.0).abs() < 1e-12 && (s.q99[1] - 99.0).abs() < 1e-12);
        assert!((s.q50[0] - 50.0).abs() < 1e-12 && (s.min[1]).abs() < 1e-12);
        // Interpolation between order statistics: np.quantile([0, 1, 2, 3], 0.1) = 0.3.
        let s = FeatureStats::of(&[3.0, 0.0, 2.0, 1.0], 1);
        assert!((s.q10[0] - 0.3).abs() < 1e-12, "{}", s.q10[0]);
        assert!((s.q90[0] - 2.7).abs() < 1e-12);
    }
}
