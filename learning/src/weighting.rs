//! Weighting rules: how a policy's loss weights each row from the demonstrations' feasibility.
//! The paper's rule is w itself at sigma_w = 0.15 ([`WeightingRule::W`]); the others are the
//! alternatives the weighting experiment compares (`fabco experiment weighting`), which
//! `fabco study --weighting RULE` and the app's policies job take as well. None of them looks at
//! policy success, and none sees a ground-truth tag (the experiment's oracles are its own arms).
//!
//! Every rule maps one demonstration's transitions to one weight each:
//! - `unweighted`: 1 everywhere;
//! - `w`: w_t as scored (the paper, at the scorer's sigma_w);
//! - `w-calibrated`: w_t again at the sigma_w calibrated on the robot's held-out motion (the rule
//!   of [`crate::feasibility`]: its 95th-percentile residual maps to w = 0.5);
//! - `threshold:A`: 1 where w_t >= A, else 0 (A in [0, 1]; the experiment: 0.5);
//! - `dilated:K`: the smallest w within K transitions either side (K >= 0); the experiment's K is
//!   [`dilation_window_steps`], from the arm's limits;
//! - `demo-percentile:Q`: every transition of a demonstration gets the Q-quantile of that
//!   demonstration's w (Q in [0, 1]; the experiment: 0.1), a demonstration-level rule.
//!
//! Invalid transitions (an untracked step) carry no row whatever the rule.

use serde::{Deserialize, Serialize};

use crate::error::{LearningError, LearningResult};
use crate::feasibility::{FeasibilityReport, quantile_sorted};

/// A weighting rule (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "rule")]
pub enum WeightingRule {
    /// Every row at 1.
    Unweighted,
    /// w as scored (the paper).
    W,
    /// w at the calibrated sigma_w.
    WCalibrated,
    /// 1[w >= at].
    Threshold {
        /// The threshold, in [0, 1].
        at: f64,
    },
    /// The minimum w within `window_steps` transitions either side.
    Dilated {
        /// Half-width of the window, transitions.
        window_steps: usize,
    },
    /// The `quantile` of the demonstration's w on every row of it.
    DemoPercentile {
        /// The quantile, in [0, 1].
        quantile: f64,
    },
}

impl Default for WeightingRule {
    /// The paper's: w.
    fn default() -> Self {
        Self::W
    }
}

/// The names `WeightingRule::parse` takes, for messages.
pub const RULE_SYNTAX: &str = "unweighted, w, w-calibrated, threshold:A (A in [0, 1]), dilated:K (K >= 0 transitions), demo-percentile:Q (Q in [0, 1])";

impl WeightingRule {
    /// The paper's threshold of the experiment's `threshold` arm.
    pub const THRESHOLD: Self = Self::Threshold { at: 0.5 };
    /// The experiment's demonstration-level arm: each demonstration's 10th percentile.
    pub const DEMO_P10: Self = Self::DemoPercentile { quantile: 0.1 };

    /// Parse `unweighted`, `w`, `w-calibrated`, `threshold:0.5`, `dilated:2`,
    /// `demo-percentile:0.1`; anything else, or a parameter out of range, is an error naming it.
    pub fn parse(text: &str) -> LearningResult<Self> {
        let bad = |reason: String| LearningError::InvalidSetting {
            field: "weighting rule".into(),
            reason,
        };
        let t = text.trim();
        let (name, arg) = match t.split_once(':') {
            Some((n, a)) => (n.trim(), Some(a.trim())),
            None => (t, None),
        };
        let number = |what: &str| -> LearningResult<f64> {
            let a = arg.ok_or_else(|| bad(format!("`{name}` needs {what}, as `{name}:VALUE`")))?;
            a.parse::<f64>()
                .map_err(|_| bad(format!("`{a}` is not a number ({what} of `{name}`)")))
        };
        let rule = match name {
            "unweighted" => Self::Unweighted,
            "w" => Self::W,
            "w-calibrated" => Self::WCalibrated,
            "threshold" => Self::Threshold {
                at: number("a threshold")?,
            },
            "dilated" => {
                let k = number("a window in transitions")?;
                if k < 0.0 {
                    return Err(bad(format!("the dilation window must not be negative, got {k}")));
                }
                if k.fract() != 0.0 {
                    return Err(bad(format!(
                        "the dilation window is a whole number of transitions, got {k}"
                    )));
                }
                Self::Dilated {
                    window_steps: k as usize,
                }
            }
            "demo-percentile" => Self::DemoPercentile {
                quantile: number("a quantile")?,
            },
            other => return Err(bad(format!("unknown rule `{other}` (use {RULE_SYNTAX})"))),
        };
        if arg.is_some() && matches!(rule, Self::Unweighted | Self::W | Self::WCalibrated) {
            return Err(bad(format!("`{name}` takes no value")));
        }
        rule.validate()?;
        Ok(rule)
    }

    /// Check the rule's parameter.
    pub fn validate(&self) -> LearningResult<()> {
        let bad = |reason: String| {
            Err(LearningError::InvalidSetting {
                field: "weighting rule".into(),
                reason,
            })
        };
        match *self {
            Self::Threshold { at } if !(at.is_finite() && (0.0..=1.0).contains(&at)) => {
                bad(format!("a threshold must be in [0, 1], got {at}"))
            }
            Self::DemoPercentile { quantile }
                if !(quantile.is_finite() && (0.0..=1.0).contains(&quantile)) =>
            {
                bad(format!("a quantile must be in [0, 1], got {quantile}"))
            }
            _ => Ok(()),
        }
    }

    /// The text [`WeightingRule::parse`] reads back.
    pub fn name(&self) -> String {
        match *self {
            Self::Unweighted => "unweighted".into(),
            Self::W => "w".into(),
            Self::WCalibrated => "w-calibrated".into(),
            Self::Threshold { at } => format!("threshold:{at}"),
            Self::Dilated { window_steps } => format!("dilated:{window_steps}"),
            Self::DemoPercentile { quantile } => format!("demo-percentile:{quantile}"),
        }
    }

    /// False for [`WeightingRule::Unweighted`].
    pub fn is_weighted(&self) -> bool {
        !matches!(self, Self::Unweighted)
    }

    /// True when the rule needs w at the calibrated sigma_w (its reports must be scored so).
    pub fn needs_calibration(&self) -> bool {
        matches!(self, Self::WCalibrated)
    }

    /// The weight of each transition of one demonstration (`report.transition_w.len()` values;
    /// invalid transitions get 0). For [`WeightingRule::WCalibrated`], `report` must be scored at
    /// the calibrated sigma_w (the caller's job: the rule itself is [`WeightingRule::W`] then).
    pub fn transition_weights(&self, report: &FeasibilityReport) -> Vec<f64> {
        let w = &report.transition_w;
        let valid = &report.valid;
        let masked = |v: Vec<f64>| -> Vec<f64> {
            v.into_iter()
                .zip(valid)
                .map(|(x, ok)| if *ok { x } else { 0.0 })
                .collect()
        };
        match *self {
            Self::Unweighted => masked(vec![1.0; w.len()]),
            Self::W | Self::WCalibrated => masked(w.clone()),
            Self::Threshold { at } => masked(w.iter().map(|x| f64::from(u8::from(*x >= at))).collect()),
            Self::Dilated { window_steps } => {
                let n = w.len();
                masked(
                    (0..n)
                        .map(|t| {
                            let lo = t.saturating_sub(window_steps);
                            let hi = (t + window_steps).min(n.saturating_sub(1));
                            (lo..=hi)
                                .filter(|&k| valid[k])
                                .map(|k| w[k])
                                .fold(f64::INFINITY, f64::min)
                        })
                        .map(|x| if x.is_finite() { x } else { 0.0 })
                        .collect(),
                )
            }
            Self::DemoPercentile { quantile } => {
                let mut v: Vec<f64> = w
                    .iter()
                    .zip(valid)
                    .filter(|(_, ok)| **ok)
                    .map(|(x, _)| *x)
                    .collect();
                v.sort_by(f64::total_cmp);
                let q = if v.is_empty() {
                    0.0
                } else {
                    quantile_sorted(&v, quantile)
                };
                masked(vec![q; w.len()])
            }
        }
    }
}

impl std::fmt::Display for WeightingRule {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

impl std::str::FromStr for WeightingRule {
    type Err = LearningError;
    fn from_str(s: &str) -> LearningResult<Self> {
        Self::parse(s)
    }
}

/// The dilation window derived from the arm's limits: the control steps the arm needs to reverse
/// its speed at its acceleration limit, `ceil(2 v_max / a_max / dt)` for the linear and the
/// angular part, the larger of the two. A transition the arm cannot follow leaves it behind for
/// about that long, so the rows around it are not what it can do either. The shipped bench:
/// 2 x 0.25 / 2.5 s = 0.2 s (and 2 x 0.6 / 6 s = 0.2 s) at 0.1 s: 2 transitions either side.
pub fn dilation_window_steps(bench: &fabco_hw::BenchConfig) -> usize {
    let a = &bench.arm;
    let secs = (2.0 * a.tcp_speed_limit_mps / a.tcp_accel_limit_mps2)
        .max(2.0 * a.tcp_angular_speed_limit_radps / a.tcp_angular_accel_limit_radps2);
    (secs / a.control_period_secs - 1e-9).ceil().max(0.0) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A report with the given transition w, every transition valid but `invalid`.
    fn report(w: &[f64], invalid: &[usize]) -> FeasibilityReport {
        let mut pose_w = w.to_vec();
        pose_w.push(*w.last().unwrap_or(&0.0));
        FeasibilityReport {
            transition_w: w.to_vec(),
            residual: vec![[0.0; 6]; w.len()],
            idm_actions: vec![[0.0; 6]; w.len()],
            valid: (0..w.len()).map(|t| !invalid.contains(&t)).collect(),
            pose_w,
            scoring: Default::default(),
        }
    }

    fn close(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    #[test]
    fn each_rule_weights_a_hand_made_sequence() {
        let r = report(&[0.9, 0.8, 0.2, 0.7, 0.95, 0.5, 0.6], &[]);
        assert!(close(
            &WeightingRule::Unweighted.transition_weights(&r),
            &[1.0; 7]
        ));
        assert!(close(&WeightingRule::W.transition_weights(&r), &r.transition_w));
        assert!(close(
            &WeightingRule::THRESHOLD.transition_weights(&r),
            &[1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0]
        ));
        assert!(close(
            &WeightingRule::Threshold { at: 0.75 }.transition_weights(&r),
            &[1.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0]
        ));
        // The minimum within 1 either side; at the ends the window is cut.
        assert!(close(
            &WeightingRule::Dilated { window_steps: 1 }.transition_weights(&r),
            &[0.8, 0.2, 0.2, 0.2, 0.5, 0.5, 0.5]
        ));
        assert!(close(
            &WeightingRule::Dilated { window_steps: 0 }.transition_weights(&r),
            &r.transition_w
        ));
        // Sorted: 0.2 0.5 0.6 0.7 0.8 0.9 0.95; the 10th percentile at position 0.6: 0.2 + 0.6 x 0.3.
        let p10 = 0.2 + 0.6 * 0.3;
        assert!(close(&WeightingRule::DEMO_P10.transition_weights(&r), &[p10; 7]));
        assert!(close(
            &WeightingRule::DemoPercentile { quantile: 0.5 }.transition_weights(&r),
            &[0.7; 7]
        ));
    }

    #[test]
    fn invalid_transitions_get_no_weight_and_do_not_spread() {
        let r = report(&[0.9, 0.0, 0.8], &[1]);
        assert!(close(
            &WeightingRule::Unweighted.transition_weights(&r),
            &[1.0, 0.0, 1.0]
        ));
        assert!(close(
            &WeightingRule::Dilated { window_steps: 1 }.transition_weights(&r),
            &[0.9, 0.0, 0.8]
        ));
        assert!(close(
            &WeightingRule::DemoPercentile { quantile: 0.0 }.transition_weights(&r),
            &[0.8, 0.0, 0.8]
        ));
    }

    #[test]
    fn rules_parse_back_and_bad_ones_say_why() {
        for rule in [
            WeightingRule::Unweighted,
            WeightingRule::W,
            WeightingRule::WCalibrated,
            WeightingRule::THRESHOLD,
            WeightingRule::Dilated { window_steps: 2 },
            WeightingRule::DEMO_P10,
        ] {
            assert_eq!(WeightingRule::parse(&rule.name()).expect("parse"), rule);
        }
        let why = |t: &str| WeightingRule::parse(t).unwrap_err().to_string();
        assert!(why("wobble").contains("unknown rule `wobble`"));
        assert!(why("threshold:1.5").contains("must be in [0, 1]"));
        assert!(why("threshold:-0.1").contains("must be in [0, 1]"));
        assert!(why("threshold").contains("needs a threshold"));
        assert!(why("dilated:-1").contains("must not be negative"));
        assert!(why("dilated:1.5").contains("whole number"));
        assert!(why("demo-percentile:2").contains("must be in [0, 1]"));
        assert!(why("w:3").contains("takes no value"));
    }

    #[test]
    fn the_dilation_window_comes_from_the_arm_limits() {
        assert_eq!(dilation_window_steps(&fabco_hw::BenchConfig::default_sim()), 2);
    }
}
