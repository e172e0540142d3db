//! The statistics of the study: mean and sample SD, Welch's t-test and the paired t-test
//! (distributions from `statrs`), the Wilcoxon signed-rank test (exact for small samples) and
//! the Wilson score interval of a success rate.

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

/// Result of a paired t-test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairedTest {
    /// Mean of the differences a - b.
    pub mean_difference: f64,
    /// t statistic.
    pub t: f64,
    /// Degrees of freedom (pairs - 1).
    pub df: f64,
    /// Two-sided p-value.
    pub p_two_sided: f64,
}

/// The paired t-test of `a` against `b` (same length, pair by pair), two-sided. `None` with
/// fewer than two pairs, unequal lengths, or differences that are all equal.
pub fn paired_t_test(a: &[f64], b: &[f64]) -> Option<PairedTest> {
    if a.len() != b.len() || a.len() < 2 {
        return None;
    }
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let (mean, sd) = mean_sd(&d);
    if !(sd.is_finite() && sd > 0.0) {
        return None;
    }
    let df = (d.len() - 1) as f64;
    let t = mean / (sd / (d.len() as f64).sqrt());
    let dist = StudentsT::new(0.0, 1.0, df).ok()?;
    Some(PairedTest {
        mean_difference: mean,
        t,
        df,
        p_two_sided: (2.0 * dist.sf(t.abs())).min(1.0),
    })
}

/// Result of the Wilcoxon signed-rank test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WilcoxonTest {
    /// Pairs with a non-zero difference (zeros are dropped).
    pub n: usize,
    /// Sum of the ranks of the positive differences (ties share their mean rank).
    pub w_plus: f64,
    /// Two-sided p-value.
    pub p_two_sided: f64,
    /// True when the p-value is exact (the permutation distribution), false for the normal
    /// approximation (n > [`WILCOXON_EXACT_MAX_N`]).
    pub exact: bool,
}

/// Largest number of non-zero differences for which the exact distribution is computed.
pub const WILCOXON_EXACT_MAX_N: usize = 30;

/// The Wilcoxon signed-rank test of `a` against `b` (paired), two-sided. Exact (all 2^n sign
/// patterns, by dynamic programming over doubled ranks so that ties stay exact) up to
/// [`WILCOXON_EXACT_MAX_N`] pairs, the normal approximation with tie correction above. `None`
/// with unequal lengths or no non-zero difference.
pub fn wilcoxon_signed_rank(a: &[f64], b: &[f64]) -> Option<WilcoxonTest> {
    if a.len() != b.len() {
        return None;
    }
    let d: Vec<f64> = a
        .iter()
        .zip(b)
        .map(|(x, y)| x - y)
        .filter(|v| *v != 0.0)
        .collect();
    let n = d.len();
    if n == 0 {
        return None;
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| d[i].abs().total_cmp(&d[j].abs()));
    // Doubled ranks (integers even with ties: a tie group over ranks r..=s gets r + s).
    let mut rank2 = vec![0usize; n];
    let mut k = 0;
    while k < n {
        let mut e = k;
        while e + 1 < n && (d[order[e + 1]].abs() - d[order[k]].abs()).abs() <= 1e-12 {
            e += 1;
        }
        for &i in &order[k..=e] {
            rank2[i] = (k + 1) + (e + 1);
        }
        k = e + 1;
    }
    let w2: usize = (0..n).filter(|&i| d[i] > 0.0).map(|i| rank2[i]).sum();
    let w_plus = w2 as f64 / 2.0;
    if n <= WILCOXON_EXACT_MAX_N {
        let total2: usize = rank2.iter().sum();
        // counts[s] = number of sign patterns whose positive doubled ranks sum to s.
        let mut counts = vec![0.0_f64; total2 + 1];
        counts[0] = 1.0;
        for &r in &rank2 {
            for s in (r..=total2).rev() {
                counts[s] += counts[s - r];
            }
        }
        let all = 2f64.powi(n as i32);
        let lower: f64 = counts[..=w2].iter().sum::<f64>() / all;
        let upper: f64 = counts[w2..].iter().sum::<f64>() / all;
        return Some(WilcoxonTest {
            n,
            w_plus,
            p_two_sided: (2.0 * lower.min(upper)).min(1.0),
            exact: true,
        });
    }
    let nf = n as f64;
    let mean = nf * (nf + 1.0) / 4.0;
    let mut tie_term = 0.0;
    let mut sorted2 = rank2.clone();
    sorted2.sort_unstable();
    for g in sorted2.chunk_by(|x, y| x == y) {
        let t = g.len() as f64;
        tie_term += t * t * t - t;
    }
    let var = nf * (nf + 1.0) * (2.0 * nf + 1.0) / 24.0 - tie_term / 48.0;
    let z = (w_plus - mean).abs() / var.sqrt();
    let normal = Normal::new(0.0, 1.0).ok()?;
    Some(WilcoxonTest {
        n,
        w_plus,
        p_two_sided: (2.0 * normal.sf(z)).min(1.0),
        exact: false,
    })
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
    fn paired_t_test_matches_a_hand_computed_case() {
        // d = 1, 2, 3: mean 2, SD 1, t = 2 sqrt(3), df 2; for df 2 the tail is
        // (1 - t / sqrt(t^2 + 2)) / 2, so p = 1 - sqrt(12 / 14).
        let r = paired_t_test(&[2.0, 4.0, 6.0], &[1.0, 2.0, 3.0]).expect("test");
        assert!((r.t - 2.0 * 3f64.sqrt()).abs() < 1e-12, "{r:?}");
        assert!(
            (r.p_two_sided - (1.0 - (12.0_f64 / 14.0).sqrt())).abs() < 1e-9,
            "{r:?}"
        );
        assert!(
            paired_t_test(&[1.0, 2.0], &[0.0, 1.0]).is_none(),
            "constant differences"
        );
        assert!(paired_t_test(&[1.0], &[0.0]).is_none());
    }

    #[test]
    fn paired_t_test_of_four_participants_matches_the_closed_form_for_three_df() {
        // d = -5, -2, -8, -1: mean -4, SD sqrt(10), t = -4 / (sqrt(10) / 2), df 3. For three
        // degrees of freedom the t CDF has a closed form:
        // F(t) = 1/2 + (u / (1 + u^2) + atan(u)) / pi with u = t / sqrt(3).
        let r = paired_t_test(&[10.0, 20.0, 30.0, 40.0], &[15.0, 22.0, 38.0, 41.0]).expect("test");
        let t = -4.0 / (10f64.sqrt() / 2.0);
        assert!((r.t - t).abs() < 1e-12 && (r.df - 3.0).abs() < 1e-12, "{r:?}");
        let u = t.abs() / 3f64.sqrt();
        let cdf = 0.5 + (u / (1.0 + u * u) + u.atan()) / std::f64::consts::PI;
        assert!(
            (r.p_two_sided - 2.0 * (1.0 - cdf)).abs() < 1e-9,
            "{r:?} vs {}",
            2.0 * (1.0 - cdf)
        );
        assert!((r.p_two_sided - 0.0854).abs() < 1e-3);
    }

    #[test]
    fn wilcoxon_exact_p_values_match_hand_counts() {
        // Five positive differences: W+ = 15 is the most extreme of 32 sign patterns.
        let r = wilcoxon_signed_rank(&[1.0, 2.0, 3.0, 4.0, 5.0], &[0.0; 5]).expect("test");
        assert!(r.exact && (r.w_plus - 15.0).abs() < 1e-12);
        assert!((r.p_two_sided - 2.0 / 32.0).abs() < 1e-12, "{r:?}");
        // Ties and a zero: d = 1, 1, -2, 3, 0 -> ranks 1.5, 1.5, 3, 4, W+ = 7; five of the 16
        // patterns reach 7 or more, so p = 10 / 16.
        let r = wilcoxon_signed_rank(&[1.0, 1.0, -2.0, 3.0, 5.0], &[0.0, 0.0, 0.0, 0.0, 5.0]).expect("test");
        assert_eq!(r.n, 4);
        assert!((r.w_plus - 7.0).abs() < 1e-12, "{r:?}");
        assert!((r.p_two_sided - 10.0 / 16.0).abs() < 1e-12, "{r:?}");
        assert!(wilcoxon_signed_rank(&[1.0], &[1.0]).is_none());
    }

    #[test]
    fn wilcoxon_normal_approximation_is_close_to_exact_at_the_switch() {
        let a: Vec<f64> = (0..WILCOXON_EXACT_MAX_N)
            .map(|i| (i as f64 * 0.37).sin() + 0.3)
            .collect();
        let zeros = vec![0.0; a.len()];
        let exact = wilcoxon_signed_rank(&a, &zeros).expect("exact");
        let mut longer = a.clone();
        longer.push(0.31);
        let approx = wilcoxon_signed_rank(&longer, &vec![0.0; longer.len()]).expect("approx");
        assert!(exact.exact && !approx.exact);
        assert!(
            (exact.p_two_sided - approx.p_two_sided).abs() < 0.05,
            "{exact:?} {approx:?}"
        );
    }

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
