//! The statistics of the study: mean and sample SD, Welch's t-test (distribution from `statrs`)
//! and the Wilson score interval of a success rate.

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

/// Mean and sample standard deviation (n - 1); NaN for an empty slice, SD NaN for one value.
pub fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    if x.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

/// Result of Welch's two-sample t-test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WelchTest {
    /// t statistic (a - b).
    pub t: f64,
    /// Welch-Satterthwaite degrees of freedom.
    pub df: f64,
    /// Two-sided p-value.
    pub p_two_sided: f64,
}

/// Welch's t-test of `a` against `b` (unequal variances), two-sided. `None` when a sample
/// has fewer than two values or both variances are zero.
pub fn welch_t_test(a: &[f64], b: &[f64]) -> Option<WelchTest> {
    if a.len() < 2 || b.len() < 2 {
        return None;
    }
    let (ma, sa) = mean_sd(a);
    let (mb, sb) = mean_sd(b);
    let va = sa * sa / a.len() as f64;
    let vb = sb * sb / b.len() as f64;
    let se2 = va + vb;
    if se2.is_nan() || se2 <= 0.0 {
        return None;
    }
    let t = (ma - mb) / se2.sqrt();
    let df = se2 * se2 / (va * va / (a.len() as f64 - 1.0) + vb * vb / (b.len() as f64 - 1.0));
    let dist = StudentsT::new(0.0, 1.0, df).ok()?;
    let p_two_sided = (2.0 * dist.sf(t.abs())).min(1.0);
    Some(WelchTest { t, df, p_two_sided })
}

/// A proportion with its confidence interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Proportion {
    /// Successes.
    pub successes: usize,
    /// Trials.
    pub trials: usize,
    /// successes / trials.
    pub rate: f64,
    /// Lower end of the interval.
    pub low: f64,
    /// Upper end of the interval.
    pub high: f64,
}

/// The Wilson score interval at `confidence` (e.g. 0.95): well behaved at 0 % and 100 %,
/// unlike the normal approximation.
pub fn wilson_interval(successes: usize, trials: usize, confidence: f64) -> Proportion {
    if trials == 0 {
        return Proportion {
            successes,
            trials,
            rate: f64::NAN,
            low: f64::NAN,
            high: f64::NAN,
        };
    }
    let n = trials as f64;
    let p = successes as f64 / n;
    let z = Normal::new(0.0, 1.0)
        .map(|d| d.inverse_cdf(0.5 + 0.5 * confidence))
        .unwrap_or(1.959_963_984_540_054);
    let denom = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denom;
    Proportion {
        successes,
        trials,
        rate: p,
        low: (centre - half).max(0.0),
        high: (centre + half).min(1.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn welch_matches_a_hand_checked_case() {
        // Two samples with a clear difference; t and df computed by hand:
        // a: mean 3, var 2.5 (n 5); b: mean 6, var 2.5 (n 5) -> t = -3 / sqrt(1) = -3, df = 8.
        let a = [1.0, 2.0, 3.0, 4.0, 5.0];
        let b = [4.0, 5.0, 6.0, 7.0, 8.0];
        let r = welch_t_test(&a, &b).expect("test");
        assert!((r.t + 3.0).abs() < 1e-12);
        assert!((r.df - 8.0).abs() < 1e-9);
        // Two-sided p of |t| = 3 at 8 df is 0.01707 (t tables).
        assert!((r.p_two_sided - 0.01707).abs() < 2e-4, "{r:?}");
        assert!(welch_t_test(&[1.0], &b).is_none());
        assert!(welch_t_test(&[1.0, 1.0], &[1.0, 1.0]).is_none());
    }

    #[test]
    fn wilson_interval_is_inside_zero_one_and_contains_the_rate() {
        let p = wilson_interval(28, 30, 0.95);
        assert!(p.low < p.rate && p.rate < p.high && p.high <= 1.0);
        // Known value: 28/30 -> [0.787, 0.982].
        assert!(
            (p.low - 0.787).abs() < 2e-3 && (p.high - 0.982).abs() < 2e-3,
            "{p:?}"
        );
        let z = wilson_interval(0, 30, 0.95);
        assert!(z.low.abs() < 1e-12 && z.high > 0.05, "{z:?}");
    }
}
