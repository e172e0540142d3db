//! The power calculation that sizes the weighting experiment before anything runs: how many
//! seeds a paired comparison needs to find a stated smallest effect with a stated power, from the
//! between-seed SD of a stated pilot. It is written into `design.toml` with its inputs.
//!
//! The test it sizes is the design's primary contrast: per seed, a rule's success minus
//! unweighted success averaged over the non-zero doses (one number per seed), tested by a paired
//! (one-sample) t-test over seeds. With `n` seeds, SD `s` of the per-seed difference and effect
//! `d`, the power at two-sided level `alpha` is `P(|T'| > t_{1 - alpha/2, n-1})` for `T'` the
//! noncentral t with `n - 1` degrees of freedom and noncentrality `d sqrt(n) / s`, computed by
//! integrating the normal part over the chi-square one (midpoint rule on 4000 quantiles); the
//! smallest `n >= 2` reaching the power is the answer.
//! `alpha` is the family-wise level divided by the size of the Holm family (Holm's first step, so
//! the smallest p-value of the family is covered: a conservative size for Holm).

use serde::{Deserialize, Serialize};
use statrs::distribution::{ChiSquared, ContinuousCDF, Normal, StudentsT};

use crate::error::{LearningError, LearningResult};

/// The inputs and the answer, as the design records them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PowerCalculation {
    /// Where the SD comes from (a results folder and what was measured there).
    pub pilot: String,
    /// Between-seed SD of the per-seed difference, in points of success.
    pub sd_points: f64,
    /// The smallest effect the experiment must find, in points of success.
    pub smallest_effect_points: f64,
    /// Family-wise two-sided level.
    pub alpha: f64,
    /// Tests in one Holm family (the level of one test is `alpha / family_size`).
    pub family_size: usize,
    /// The power wanted.
    pub power: f64,
    /// Seeds needed (the answer; the design's seeds must reach it unless it is marked
    /// underpowered).
    pub seeds_required: usize,
    /// The power the design's seeds give.
    pub power_with_design_seeds: f64,
}

fn invalid(reason: String) -> LearningError {
    LearningError::InvalidSetting {
        field: "power".into(),
        reason,
    }
}

/// The power of the paired t-test with `n` pairs (see the module docs).
pub fn paired_power(n: usize, sd: f64, effect: f64, alpha: f64) -> f64 {
    if n < 2 || sd.is_nan() || sd <= 0.0 {
        return 0.0;
    }
    let df = (n - 1) as f64;
    let (Ok(t), Ok(chi), Ok(z)) = (
        StudentsT::new(0.0, 1.0, df),
        ChiSquared::new(df),
        Normal::new(0.0, 1.0),
    ) else {
        return 0.0;
    };
    let critical = t.inverse_cdf(1.0 - alpha / 2.0);
    let delta = effect.abs() * (n as f64).sqrt() / sd;
    const STEPS: usize = 4000;
    // T' = (Z + delta) / sqrt(V / df): given V, |T'| > c when Z > c s - delta or Z < -c s - delta.
    let (mut sum, mut terms) = (0.0, 0usize);
    for i in 0..STEPS {
        let v = chi.inverse_cdf((i as f64 + 0.5) / STEPS as f64);
        let c = critical * (v / df).sqrt();
        let p = z.sf(c - delta) + z.cdf(-c - delta);
        // statrs' chi-square quantile can fail in the far tails; those terms are left out.
        if p.is_finite() {
            sum += p;
            terms += 1;
        }
    }
    if terms == 0 {
        0.0
    } else {
        (sum / terms as f64).clamp(0.0, 1.0)
    }
}

/// The smallest number of pairs (at least 2, at most 10 000) reaching `power`.
pub fn pairs_needed(sd: f64, effect: f64, alpha: f64, power: f64) -> LearningResult<usize> {
    if !(sd.is_finite() && sd > 0.0) {
        return Err(invalid(format!("the pilot's SD must be positive, got {sd}")));
    }
    if !(effect.is_finite() && effect != 0.0) {
        return Err(invalid(format!(
            "the smallest effect must be non-zero, got {effect}"
        )));
    }
    let in_unit = |x: f64| x > 0.0 && x < 1.0;
    if !in_unit(alpha) || !in_unit(power) {
        return Err(invalid(format!(
            "alpha and power are in (0, 1), got {alpha} and {power}"
        )));
    }
    (2..=10_000)
        .find(|&n| paired_power(n, sd, effect, alpha) >= power)
        .ok_or_else(|| invalid("more than 10 000 seeds would be needed".into()))
}

impl PowerCalculation {
    /// The calculation for the inputs, with the power `design_seeds` give.
    pub fn new(
        pilot: &str,
        sd_points: f64,
        smallest_effect_points: f64,
        alpha: f64,
        family_size: usize,
        power: f64,
        design_seeds: usize,
    ) -> LearningResult<Self> {
        if family_size == 0 {
            return Err(invalid("the Holm family needs at least one test".into()));
        }
        let level = alpha / family_size as f64;
        Ok(Self {
            pilot: pilot.to_owned(),
            sd_points,
            smallest_effect_points,
            alpha,
            family_size,
            power,
            seeds_required: pairs_needed(sd_points, smallest_effect_points, level, power)?,
            power_with_design_seeds: paired_power(design_seeds, sd_points, smallest_effect_points, level),
        })
    }

    /// Recompute for `design_seeds` (after an extension).
    pub fn for_seeds(&self, design_seeds: usize) -> LearningResult<Self> {
        Self::new(
            &self.pilot,
            self.sd_points,
            self.smallest_effect_points,
            self.alpha,
            self.family_size,
            self.power,
            design_seeds,
        )
    }

    /// The calculation in a sentence.
    pub fn describe(&self) -> String {
        format!(
            "{} seeds find {:+.0} points with {:.0} % power at two-sided alpha {} / {} (Holm's \
             first step), from a between-seed SD of {:.1} points ({})",
            self.seeds_required,
            self.smallest_effect_points,
            self.power * 100.0,
            self.alpha,
            self.family_size,
            self.sd_points,
            self.pilot
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_calculation_reproduces_the_textbook_paired_t_test_sizes() {
        // Cohen's tables for a paired (one-sample) t-test, two-sided alpha 0.05, power 0.8:
        // d = 0.5 needs 34 pairs, d = 0.8 needs 15, d = 1.0 needs 10 (G*Power: 34, 15, 10).
        assert_eq!(pairs_needed(1.0, 0.5, 0.05, 0.8).expect("n"), 34);
        assert_eq!(pairs_needed(1.0, 0.8, 0.05, 0.8).expect("n"), 15);
        assert_eq!(pairs_needed(1.0, 1.0, 0.05, 0.8).expect("n"), 10);
        assert!((paired_power(34, 1.0, 0.5, 0.05) - 0.8).abs() < 0.02);
    }

    #[test]
    fn a_stricter_level_or_a_smaller_effect_needs_more_seeds() {
        let base = PowerCalculation::new("pilot", 11.0, 10.0, 0.05, 1, 0.8, 5).expect("p");
        let holm = PowerCalculation::new("pilot", 11.0, 10.0, 0.05, 15, 0.8, 5).expect("p");
        let small = PowerCalculation::new("pilot", 11.0, 5.0, 0.05, 1, 0.8, 5).expect("p");
        assert!(holm.seeds_required > base.seeds_required);
        assert!(small.seeds_required > base.seeds_required);
        assert!(base.power_with_design_seeds < 0.8);
        assert!(
            base.for_seeds(base.seeds_required)
                .expect("p")
                .power_with_design_seeds
                >= 0.8
        );
        assert!(pairs_needed(0.0, 10.0, 0.05, 0.8).is_err());
        assert!(pairs_needed(10.0, 0.0, 0.05, 0.8).is_err());
    }
}
