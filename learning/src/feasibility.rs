//! Feasibility of a demonstrated pose sequence (the paper's eq. 3):
//!
//! `w_t = exp(-|FDM(p_t, IDM(p_{t-1}, p_t, p_{t+1})) - p_{t+1}| / (2 sigma_w^2))`
//!
//! computed in the normalised pose space (each axis divided by the width of its min-max range
//! from the robot data). `|.|` is the L1 norm over the six axes by default (as in the paper's
//! losses); the Euclidean norm is a setting. The per-axis residual of every step is kept, so a
//! view can say which axis the robot could not follow.
//!
//! **Ends of a sequence.** `w_t` judges the transition `p_t -> p_{t+1}`, so a sequence of T poses
//! has T-1 transitions. The first transition has no `p_{-1}`: it is taken as `p_0`, i.e. the
//! motion starts at rest (as the robot's own trajectories do, and as a demonstration from the
//! start area does). Per pose (for colouring a path) pose t gets the w of the transition
//! leaving it, and the last pose, which has no successor, gets the w of the transition entering
//! it. Transitions touching an untracked step are invalid: their w is 0 and they are excluded
//! from means and from policy learning.
//!
//! **Calibrating sigma_w.** Rule: the `quantile` (0.95) of the residuals of the robot's own
//! held-out motion maps to w = `w_at_quantile` (0.5): motion the robot itself produced is
//! at least half feasible 95 % of the time. `sigma_w = sqrt(r_q / (2 ln(1 / w_q)))`.

use fabco_hw::{POSE_DIM, Pose6, RobotTrajectory};
use serde::{Deserialize, Serialize};

use crate::dynamics::{DynamicsKind, DynamicsModel};
use crate::error::{LearningError, LearningResult};

/// The paper's sigma_w.
pub const PAPER_SIGMA_W: f64 = 0.15;

/// Norm of the residual vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum ResidualNorm {
    /// Sum of absolute values (default).
    #[default]
    L1,
    /// Euclidean norm.
    L2,
}

impl std::str::FromStr for ResidualNorm {
    type Err = LearningError;
    fn from_str(s: &str) -> LearningResult<Self> {
        match s {
            "l1" | "L1" => Ok(Self::L1),
            "l2" | "L2" => Ok(Self::L2),
            other => Err(LearningError::InvalidSetting {
                field: "feasibility norm".into(),
                reason: format!("`{other}` (use l1 or l2)"),
            }),
        }
    }
}

impl ResidualNorm {
    /// "l1" or "l2".
    pub fn as_str(self) -> &'static str {
        match self {
            Self::L1 => "l1",
            Self::L2 => "l2",
        }
    }
}

impl std::fmt::Display for ResidualNorm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Settings of the feasibility.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FeasibilitySettings {
    /// Scale of the feasibility (paper: 0.15), normalised pose units.
    pub sigma_w: f64,
    /// Norm of the residual.
    pub norm: ResidualNorm,
}

impl Default for FeasibilitySettings {
    fn default() -> Self {
        Self {
            sigma_w: PAPER_SIGMA_W,
            norm: ResidualNorm::L1,
        }
    }
}

impl FeasibilitySettings {
    /// Check the settings.
    pub fn validate(&self) -> LearningResult<()> {
        if !(self.sigma_w.is_finite() && self.sigma_w > 0.0) {
            return Err(LearningError::InvalidSetting {
                field: "sigma_w".into(),
                reason: format!("must be a positive number, got {}", self.sigma_w),
            });
        }
        Ok(())
    }

    /// w for a residual norm.
    pub fn weight(&self, residual_norm: f64) -> f64 {
        (-residual_norm / (2.0 * self.sigma_w * self.sigma_w)).exp()
    }

    /// The norm of a per-axis residual.
    pub fn norm_of(&self, r: &[f64; POSE_DIM]) -> f64 {
        match self.norm {
            ResidualNorm::L1 => r.iter().sum(),
            ResidualNorm::L2 => r.iter().map(|v| v * v).sum::<f64>().sqrt(),
        }
    }
}

/// Which scoring made a w: the IDM/FDM pair (the SHA-256 of both models' weights and settings,
/// [`crate::DynamicsModel::sha256`]), sigma_w and the residual norm. Two scorings with the same
/// fields give the same w for the same poses. Made only by the scoring stage
/// (`crate::pipeline::scoring`); read back from files and stores.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scoring {
    /// SHA-256 (hex) of the model set: the IDM's and the FDM's digests together. Empty when not
    /// recorded (w written before scorings were recorded, or a dataset from elsewhere).
    pub model_set_sha256: String,
    /// sigma_w, normalised pose units.
    pub sigma_w: f64,
    /// The residual norm.
    pub norm: ResidualNorm,
}

impl Default for Scoring {
    /// Not recorded, with the paper's settings.
    fn default() -> Self {
        Self {
            model_set_sha256: String::new(),
            sigma_w: PAPER_SIGMA_W,
            norm: ResidualNorm::L1,
        }
    }
}

impl Scoring {
    /// True when the model set is known.
    pub fn is_recorded(&self) -> bool {
        !self.model_set_sha256.is_empty()
    }

    /// SHA-256 (hex) of the whole scoring (model set, sigma_w, norm): equal exactly when the
    /// scorings are; empty when the model set is not recorded.
    pub fn sha256(&self) -> String {
        if !self.is_recorded() {
            return String::new();
        }
        crate::digest::sha256_hex(
            format!(
                "{}|{:016x}|{}",
                self.model_set_sha256,
                self.sigma_w.to_bits(),
                self.norm.as_str()
            )
            .as_bytes(),
        )
    }

    /// The first 12 hex digits of the model set (what tables show), or "not recorded".
    pub fn model_set_short(&self) -> &str {
        if self.is_recorded() {
            &self.model_set_sha256[..12.min(self.model_set_sha256.len())]
        } else {
            "not recorded"
        }
    }

    /// "model set 1a2b3c4d5e6f, sigma_w 0.15, l1 norm".
    pub fn describe(&self) -> String {
        format!(
            "model set {}, sigma_w {}, {} norm",
            self.model_set_short(),
            self.sigma_w,
            self.norm
        )
    }
}

/// The feasibility of one pose sequence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FeasibilityReport {
    /// w of each transition t -> t+1 (T-1 values; 0 where invalid).
    pub transition_w: Vec<f64>,
    /// |FDM(p_t, IDM(..)) - p_{t+1}| per pose axis, normalised units (T-1 rows).
    pub residual: Vec<[f64; POSE_DIM]>,
    /// The IDM's action for each transition, physical units (m/s, rad/s): the action label of
    /// policy learning.
    pub idm_actions: Vec<[f64; 6]>,
    /// False where a transition touches an untracked step.
    pub valid: Vec<bool>,
    /// One w per pose (T values) for colouring a path (see the module docs).
    pub pose_w: Vec<f64>,
    /// The scoring that made these numbers (reports written before it was recorded: not
    /// recorded).
    #[serde(default)]
    pub scoring: Scoring,
}

/// The feasibility of one transition (see [`FeasibilityModel::score_transition`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransitionScore {
    /// w of the transition.
    pub w: f64,
    /// Per-axis residual, normalised units.
    pub residual: [f64; POSE_DIM],
    /// The IDM's action, m/s and rad/s.
    pub idm_action: [f64; 6],
}

/// Names of the pose axes, for "which axis failed".
pub const POSE_AXIS_NAMES: [&str; POSE_DIM] = ["x", "y", "z", "rx", "ry", "rz"];

impl FeasibilityReport {
    /// The same report at another sigma_w (`from` the one it was scored at): w' = w^(from² /
    /// to²), since w = exp(-r / (2 sigma_w²)); the scoring records the new sigma_w.
    pub fn at_sigma_w(&self, from: f64, to: f64) -> LearningResult<Self> {
        for (what, s) in [("the scored sigma_w", from), ("the new sigma_w", to)] {
            if !(s.is_finite() && s > 0.0) {
                return Err(LearningError::InvalidSetting {
                    field: "sigma_w".into(),
                    reason: format!("{what} must be positive, got {s}"),
                });
            }
        }
        let power = (from / to).powi(2);
        let mut out = self.clone();
        for w in out.transition_w.iter_mut().chain(out.pose_w.iter_mut()) {
            if w.is_finite() {
                *w = w.powf(power);
            }
        }
        out.scoring.sigma_w = to;
        Ok(out)
    }

    /// Mean w over the valid transitions (the feasibility of the demonstration).
    pub fn mean_w(&self) -> f64 {
        self.mean_over_valid(|w| w)
    }

    /// Share of the valid transitions with w < 0.5 (NaN when none is valid).
    pub fn share_below_half(&self) -> f64 {
        self.mean_over_valid(|w| f64::from(u8::from(w < 0.5)))
    }

    /// Mean of `f(w)` over the valid transitions (NaN when none is valid).
    fn mean_over_valid(&self, f: impl Fn(f64) -> f64) -> f64 {
        let (sum, n) = self
            .transition_w
            .iter()
            .zip(&self.valid)
            .filter(|(_, v)| **v)
            .fold((0.0, 0usize), |(s, n), (w, _)| (s + f(*w), n + 1));
        if n == 0 { f64::NAN } else { sum / n as f64 }
    }

    /// The pose axis with the largest residual in transition `t`.
    pub fn worst_axis(&self, t: usize) -> Option<usize> {
        let r = self.residual.get(t)?;
        (0..POSE_DIM).max_by(|&a, &b| r[a].total_cmp(&r[b]))
    }

    /// The per-pose residual (T rows), aligned like [`FeasibilityReport::pose_w`].
    pub fn pose_residual(&self) -> Vec<[f64; POSE_DIM]> {
        let mut out = self.residual.clone();
        if let Some(last) = self.residual.last() {
            out.push(*last);
        }
        out
    }
}

/// The IDM and FDM together, scoring pose sequences. Internal to the scoring stage: everything
/// outside this crate scores through [`crate::pipeline::Scorer`], which records the scoring.
#[derive(Debug, Clone)]
pub(crate) struct FeasibilityModel {
    idm: DynamicsModel,
    fdm: DynamicsModel,
    /// Settings in use.
    pub settings: FeasibilitySettings,
    span: [f64; POSE_DIM],
}

impl FeasibilityModel {
    /// Combine a trained IDM and FDM.
    pub(crate) fn new(
        idm: DynamicsModel,
        fdm: DynamicsModel,
        settings: FeasibilitySettings,
    ) -> LearningResult<Self> {
        settings.validate()?;
        if idm.kind() != DynamicsKind::Idm || fdm.kind() != DynamicsKind::Fdm {
            return Err(LearningError::InvalidSetting {
                field: "feasibility models".into(),
                reason: format!(
                    "need an IDM and an FDM, got {:?} and {:?}",
                    idm.kind(),
                    fdm.kind()
                ),
            });
        }
        let s = fdm.meta.normalization.pose.span();
        let span = std::array::from_fn(|k| s.get(k).copied().unwrap_or(1.0));
        Ok(Self {
            idm,
            fdm,
            settings,
            span,
        })
    }

    /// The IDM.
    pub(crate) fn idm(&self) -> &DynamicsModel {
        &self.idm
    }

    /// The FDM.
    pub(crate) fn fdm(&self) -> &DynamicsModel {
        &self.fdm
    }

    /// Score one transition `cur -> next` (with `prev` before it): one row through the IDM
    /// and one through the FDM. A live view calls this for the newest transition only, as
    /// each control step arrives; [`FeasibilityModel::score`] gives the same numbers for a
    /// whole sequence.
    pub(crate) fn score_transition(
        &self,
        prev: &Pose6,
        cur: &Pose6,
        next: &Pose6,
    ) -> LearningResult<TransitionScore> {
        if let Some(k) = [prev, cur, next]
            .iter()
            .position(|p| p.iter().any(|v| !v.is_finite()))
        {
            return Err(LearningError::InvalidSetting {
                field: format!("transition pose {k}"),
                reason: "is not finite".into(),
            });
        }
        let action = self
            .idm
            .actions(&[[*prev, *cur, *next]])?
            .pop()
            .ok_or_else(|| LearningError::NotEnoughData("the IDM returned nothing".into()))?;
        let pred = self
            .fdm
            .next_poses(&[(*cur, action)])?
            .pop()
            .ok_or_else(|| LearningError::NotEnoughData("the FDM returned nothing".into()))?;
        let residual: [f64; POSE_DIM] = std::array::from_fn(|k| (pred[k] - next[k]).abs() / self.span[k]);
        Ok(TransitionScore {
            w: self.settings.weight(self.settings.norm_of(&residual)),
            residual,
            idm_action: action,
        })
    }

    /// Score one sequence (`tracked`: per-pose tracking flags, `None` = all tracked).
    pub(crate) fn score(
        &self,
        poses: &[Pose6],
        tracked: Option<&[bool]>,
        scoring: &Scoring,
    ) -> LearningResult<FeasibilityReport> {
        let mut out = self.score_many(&[(poses, tracked)], scoring)?;
        out.pop()
            .ok_or_else(|| LearningError::NotEnoughData("nothing scored".into()))
    }

    /// Score many sequences in one batched pass of the IDM and one of the FDM.
    pub(crate) fn score_many(
        &self,
        seqs: &[(&[Pose6], Option<&[bool]>)],
        scoring: &Scoring,
    ) -> LearningResult<Vec<FeasibilityReport>> {
        let mut windows = Vec::new();
        for (i, (poses, tracked)) in seqs.iter().enumerate() {
            if poses.len() < 2 {
                return Err(LearningError::NotEnoughData(format!(
                    "sequence {i} has {} poses; feasibility needs at least 2",
                    poses.len()
                )));
            }
            if let Some(t) = tracked
                && t.len() != poses.len()
            {
                return Err(LearningError::Dimension {
                    what: format!("tracking flags of sequence {i}"),
                    expected: poses.len(),
                    got: t.len(),
                });
            }
            if let Some((k, _)) = poses
                .iter()
                .enumerate()
                .find(|(_, p)| p.iter().any(|v| !v.is_finite()))
            {
                return Err(LearningError::InvalidSetting {
                    field: format!("sequence {i} pose {k}"),
                    reason: "is not finite".into(),
                });
            }
            for t in 0..poses.len() - 1 {
                let prev = if t == 0 { poses[0] } else { poses[t - 1] };
                windows.push([prev, poses[t], poses[t + 1]]);
            }
        }
        let actions = self.idm.actions(&windows)?;
        let pairs: Vec<(Pose6, [f64; 6])> = windows.iter().zip(&actions).map(|(w, a)| (w[1], *a)).collect();
        let predicted = self.fdm.next_poses(&pairs)?;
        let mut out = Vec::with_capacity(seqs.len());
        let mut row = 0usize;
        for (poses, tracked) in seqs {
            let n = poses.len() - 1;
            let mut rep = FeasibilityReport {
                transition_w: Vec::with_capacity(n),
                residual: Vec::with_capacity(n),
                idm_actions: actions[row..row + n].to_vec(),
                valid: Vec::with_capacity(n),
                pose_w: Vec::with_capacity(n + 1),
                scoring: scoring.clone(),
            };
            for t in 0..n {
                let pred = &predicted[row + t];
                let truth = &poses[t + 1];
                let r: [f64; POSE_DIM] = std::array::from_fn(|k| (pred[k] - truth[k]).abs() / self.span[k]);
                let ok = tracked.is_none_or(|f| f[t] && f[t + 1] && (t == 0 || f[t - 1]));
                let w = if ok {
                    self.settings.weight(self.settings.norm_of(&r))
                } else {
                    0.0
                };
                rep.residual.push(r);
                rep.transition_w.push(w);
                rep.valid.push(ok);
            }
            rep.pose_w = rep.transition_w.clone();
            rep.pose_w.push(rep.transition_w[n - 1]);
            row += n;
            out.push(rep);
        }
        Ok(out)
    }

    /// Calibrate sigma_w on the robot's own held-out trajectories (see the module docs).
    pub(crate) fn calibrate_sigma_w(
        &self,
        robot: &[RobotTrajectory],
        quantile: f64,
        w_at_quantile: f64,
    ) -> LearningResult<SigmaCalibration> {
        if !(quantile > 0.0 && quantile < 1.0 && w_at_quantile > 0.0 && w_at_quantile < 1.0) {
            return Err(LearningError::InvalidSetting {
                field: "calibration".into(),
                reason: format!("quantile {quantile} and w {w_at_quantile} must be in (0, 1)"),
            });
        }
        let seqs: Vec<(&[Pose6], Option<&[bool]>)> =
            robot.iter().map(|t| (t.poses.as_slice(), None)).collect();
        let reports = self.score_many(&seqs, &Scoring::default())?;
        let mut norms: Vec<f64> = reports
            .iter()
            .flat_map(|r| r.residual.iter().map(|v| self.settings.norm_of(v)))
            .collect();
        if norms.is_empty() {
            return Err(LearningError::NotEnoughData(
                "no robot transitions to calibrate on".into(),
            ));
        }
        norms.sort_by(f64::total_cmp);
        let r_q = quantile_sorted(&norms, quantile);
        let sigma_w = (r_q / (2.0 * (1.0 / w_at_quantile).ln())).sqrt();
        let mean_w = |sigma: f64| {
            let s = FeasibilitySettings {
                sigma_w: sigma,
                norm: self.settings.norm,
            };
            norms.iter().map(|r| s.weight(*r)).sum::<f64>() / norms.len() as f64
        };
        Ok(SigmaCalibration {
            rule: format!(
                "the {:.0}th percentile of the residual norm of the robot's held-out motion maps to w = {w_at_quantile}",
                100.0 * quantile
            ),
            quantile,
            w_at_quantile,
            residual_at_quantile: r_q,
            median_residual: quantile_sorted(&norms, 0.5),
            transitions: norms.len(),
            sigma_w,
            mean_robot_w_at_calibrated: mean_w(sigma_w),
            sigma_w_in_use: self.settings.sigma_w,
            mean_robot_w_in_use: mean_w(self.settings.sigma_w),
        })
    }
}

/// Linear-interpolated quantile of sorted values.
pub fn quantile_sorted(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

/// sigma_w derived from data, next to the one in use.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SigmaCalibration {
    /// The rule, in words.
    pub rule: String,
    /// Quantile of the robot residuals.
    pub quantile: f64,
    /// w it maps to.
    pub w_at_quantile: f64,
    /// The residual norm at that quantile, normalised units.
    pub residual_at_quantile: f64,
    /// Median residual norm, for scale.
    pub median_residual: f64,
    /// Robot transitions used.
    pub transitions: usize,
    /// The calibrated sigma_w.
    pub sigma_w: f64,
    /// Mean w of the robot's held-out motion with the calibrated sigma_w.
    pub mean_robot_w_at_calibrated: f64,
    /// The sigma_w in use (paper: 0.15).
    pub sigma_w_in_use: f64,
    /// Mean w of the robot's held-out motion with the sigma_w in use.
    pub mean_robot_w_in_use: f64,
}
