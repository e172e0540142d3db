//! What the IDM sees and what it predicts: the paper's literal representation and two linear
//! changes of coordinates of it that give the network the step of motion directly.
//!
//! * [`IdmInput::Literal`] — the paper as written: `(p_{t-1}, p_t, p_{t+1})`, each min-max
//!   scaled over the whole workspace; the output is the action. A 1 mm step is about 0.002 of
//!   an input's range, so the network must cancel two nearly equal inputs to see a velocity.
//! * [`IdmInput::Differences`] — `p_t` on the pose range, `p_{t+1} - p_t` and `p_t - p_{t-1}`
//!   on the range of one-step pose changes (the same information, each block on its own range);
//!   the output is the action.
//! * [`IdmInput::FdResidual`] — the inputs of `Differences`; the output is the correction to the
//!   finite-difference twist `(p_{t+1} - p_t) / dt`, normalised on the range of corrections seen
//!   in the robot's own motion. Their sum is clamped to the robot's action range (per axis and
//!   in speed), so a motion faster than the robot can follow still yields an action the robot
//!   can send, and the FDM then says it does not get there.

use fabco_hw::twist::clamp_norm;
use fabco_hw::{POSE_DIM, Pose, Pose6, RobotTrajectory, Twist};
use serde::{Deserialize, Serialize};

use crate::data::{MinMax, Samples, pose_delta};
use crate::dynamics::{NORMALIZATION_PADDING, Normalization, to6};
use crate::error::{LearningError, LearningResult};

/// The IDM's representation (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum IdmInput {
    /// Three absolute poses in, the action out (the paper as written; models saved before
    /// this setting existed are read as this).
    #[default]
    Literal,
    /// The current pose and the two one-step differences, each block on its own range.
    Differences,
    /// As `Differences`, predicting a clamped correction to the finite-difference twist.
    FdResidual,
}

/// Names accepted by [`IdmInput::from_name`], in order.
pub const IDM_INPUT_NAMES: [&str; 3] = ["literal", "differences", "fd-residual"];

impl IdmInput {
    /// Every representation, in the order of [`IDM_INPUT_NAMES`].
    pub const ALL: [Self; 3] = [Self::Literal, Self::Differences, Self::FdResidual];

    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Literal => IDM_INPUT_NAMES[0],
            Self::Differences => IDM_INPUT_NAMES[1],
            Self::FdResidual => IDM_INPUT_NAMES[2],
        }
    }

    /// Look a representation up by its name.
    pub fn from_name(name: &str) -> LearningResult<Self> {
        Self::ALL
            .into_iter()
            .find(|r| r.name() == name)
            .ok_or_else(|| LearningError::InvalidSetting {
                field: "idm_input".into(),
                reason: format!("`{name}` (use {})", IDM_INPUT_NAMES.join(", ")),
            })
    }

    /// One line for reports.
    pub fn describe(self) -> &'static str {
        match self {
            Self::Literal => {
                "(p_{t-1}, p_t, p_{t+1}) min-max over the workspace -> action (the paper as written)"
            }
            Self::Differences => "p_t, p_{t+1}-p_t, p_t-p_{t-1}, each on its own range -> action",
            Self::FdResidual => {
                "p_t, p_{t+1}-p_t, p_t-p_{t-1} -> correction to (p_{t+1}-p_t)/dt, clamped to the action range"
            }
        }
    }
}

/// What [`IdmInput::FdResidual`] needs besides the pose statistics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FdResidualStats {
    /// The control period the finite differences divide by, seconds.
    pub control_period_secs: f64,
    /// Range of `action - finite-difference twist` on the training motion.
    pub correction: MinMax,
    /// Largest linear speed among the training actions, m/s (the clamp of the sum).
    pub max_linear_speed_mps: f64,
    /// Largest angular speed among the training actions, rad/s.
    pub max_angular_speed_radps: f64,
}

/// The finite-difference twist `(p_{t+1} - p_t) / dt` (m/s, rad/s in the workspace frame).
pub fn finite_difference_twist(cur: &Pose6, next: &Pose6, dt_secs: f64) -> LearningResult<[f64; 6]> {
    let a = Pose::from_pose6(cur)?;
    let b = Pose::from_pose6(next)?;
    Ok(Twist::between(&a, &b, dt_secs).to_array())
}

impl FdResidualStats {
    /// Fit on training trajectories recorded at `control_period_secs`.
    pub fn fit(trajs: &[RobotTrajectory], control_period_secs: f64) -> LearningResult<Self> {
        if !(control_period_secs.is_finite() && control_period_secs > 0.0) {
            return Err(LearningError::InvalidSetting {
                field: "control_period_secs".into(),
                reason: format!("must be a positive number, got {control_period_secs}"),
            });
        }
        let mut corrections = Vec::new();
        let (mut lin, mut ang) = (0.0_f64, 0.0_f64);
        for t in trajs {
            for i in 1..t.poses.len().saturating_sub(1) {
                let fd = finite_difference_twist(&t.poses[i], &t.poses[i + 1], control_period_secs)?;
                let a = t.actions[i];
                corrections.push(std::array::from_fn::<f64, 6, _>(|k| a[k] - fd[k]));
                let t = Twist::from_array(a);
                lin = lin.max(t.linear_mps.length());
                ang = ang.max(t.angular_radps.length());
            }
        }
        let correction = MinMax::fit(corrections.iter().map(|c| c.as_slice()), 6, NORMALIZATION_PADDING)?;
        Ok(Self {
            control_period_secs,
            correction,
            max_linear_speed_mps: lin,
            max_angular_speed_radps: ang,
        })
    }
}

impl Normalization {
    fn residual_stats(&self) -> LearningResult<&FdResidualStats> {
        self.fd_residual
            .as_ref()
            .ok_or_else(|| LearningError::InvalidSetting {
                field: "idm_input".into(),
                reason: "fd-residual needs the correction statistics, and this model has none".into(),
            })
    }

    /// Normalised IDM input for one step.
    pub fn idm_input(&self, input: IdmInput, prev: &Pose6, cur: &Pose6, next: &Pose6, out: &mut Vec<f32>) {
        match input {
            IdmInput::Literal => {
                self.pose.normalize_into(prev, out);
                self.pose.normalize_into(cur, out);
                self.pose.normalize_into(next, out);
            }
            IdmInput::Differences | IdmInput::FdResidual => {
                self.pose.normalize_into(cur, out);
                self.pose_delta.normalize_into(&pose_delta(cur, next), out);
                self.pose_delta.normalize_into(&pose_delta(prev, cur), out);
            }
        }
    }

    /// Normalised IDM target for one step whose command was `action`.
    pub fn idm_target(
        &self,
        input: IdmInput,
        cur: &Pose6,
        next: &Pose6,
        action: &[f64; 6],
        out: &mut Vec<f32>,
    ) -> LearningResult<()> {
        match input {
            IdmInput::Literal | IdmInput::Differences => self.action.normalize_into(action, out),
            IdmInput::FdResidual => {
                let s = self.residual_stats()?;
                let fd = finite_difference_twist(cur, next, s.control_period_secs)?;
                let c: [f64; 6] = std::array::from_fn(|k| action[k] - fd[k]);
                s.correction.normalize_into(&c, out);
            }
        }
        Ok(())
    }

    /// The action (m/s, rad/s) of one network output row.
    pub fn idm_decode(
        &self,
        input: IdmInput,
        cur: &Pose6,
        next: &Pose6,
        y: &[f32],
    ) -> LearningResult<[f64; 6]> {
        match input {
            IdmInput::Literal | IdmInput::Differences => Ok(to6(&self.action.denormalize(y))),
            IdmInput::FdResidual => {
                let s = self.residual_stats()?;
                let fd = finite_difference_twist(cur, next, s.control_period_secs)?;
                let c = to6(&s.correction.denormalize(y));
                let a: [f64; 6] =
                    std::array::from_fn(|k| (fd[k] + c[k]).clamp(self.action.min[k], self.action.max[k]));
                let mut t = Twist::from_array(a);
                t.linear_mps = clamp_norm(t.linear_mps, s.max_linear_speed_mps);
                t.angular_radps = clamp_norm(t.angular_radps, s.max_angular_speed_radps);
                Ok(t.to_array())
            }
        }
    }
}

/// IDM rows of trajectories in representation `input`: every step with a predecessor and a
/// successor.
pub fn idm_samples(
    trajs: &[RobotTrajectory],
    norm: &Normalization,
    input: IdmInput,
) -> LearningResult<Samples> {
    let mut s = Samples::new(3 * POSE_DIM, 6);
    for t in trajs {
        for i in 1..t.poses.len().saturating_sub(1) {
            norm.idm_input(
                input,
                &t.poses[i - 1],
                &t.poses[i],
                &t.poses[i + 1],
                &mut s.inputs,
            );
            norm.idm_target(input, &t.poses[i], &t.poses[i + 1], &t.actions[i], &mut s.targets)?;
        }
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(n: usize, step_m: f64) -> RobotTrajectory {
        let poses: Vec<Pose6> = (0..n)
            .map(|i| [i as f64 * step_m, 0.0, 0.0, 0.0, 0.0, 0.0])
            .collect();
        let actions = (0..n).map(|_| [step_m / 0.1, 0.0, 0.0, 0.0, 0.0, 0.0]).collect();
        RobotTrajectory { poses, actions }
    }

    #[test]
    fn names_round_trip_and_unknown_names_are_refused() {
        for r in IdmInput::ALL {
            assert_eq!(IdmInput::from_name(r.name()).expect("known"), r);
        }
        let err = IdmInput::from_name("absolute").unwrap_err().to_string();
        assert!(err.contains("literal, differences, fd-residual"), "{err}");
    }

    #[test]
    fn the_residual_of_a_perfect_finite_difference_is_zero_and_decodes_to_the_command() {
        let trajs = vec![line(10, 0.002), line(10, 0.004)];
        let mut norm = Normalization::fit(&trajs).expect("fit");
        norm.fd_residual = Some(FdResidualStats::fit(&trajs, 0.1).expect("residual"));
        let s = idm_samples(&trajs, &norm, IdmInput::FdResidual).expect("samples");
        let (cur, next) = (trajs[1].poses[3], trajs[1].poses[4]);
        for row in s.targets.chunks(6) {
            let a = norm
                .idm_decode(IdmInput::FdResidual, &cur, &next, row)
                .expect("decode");
            assert!((a[0] - 0.04).abs() < 1e-6, "{a:?}");
        }
    }

    #[test]
    fn a_motion_faster_than_the_robot_decodes_to_an_action_it_can_send() {
        let trajs = vec![line(10, 0.002), line(10, 0.02)];
        let mut norm = Normalization::fit(&trajs).expect("fit");
        norm.fd_residual = Some(FdResidualStats::fit(&trajs, 0.1).expect("residual"));
        let stats = norm.fd_residual.clone().expect("stats");
        // 10 cm in one 0.1 s step is 1 m/s; the robot's motion went up to 0.2 m/s.
        let a = norm
            .idm_decode(
                IdmInput::FdResidual,
                &[0.0; 6],
                &[0.1, 0.0, 0.0, 0.0, 0.0, 0.0],
                &[0.5; 6],
            )
            .expect("decode");
        assert!(a[0] <= stats.max_linear_speed_mps + 1e-12, "{a:?}");
        assert!(a[0] > 0.19, "{a:?}");
    }

    #[test]
    fn residual_without_its_statistics_is_an_error() {
        let trajs = vec![line(5, 0.002), line(5, 0.003)];
        let norm = Normalization::fit(&trajs).expect("fit");
        let err = idm_samples(&trajs, &norm, IdmInput::FdResidual)
            .unwrap_err()
            .to_string();
        assert!(err.contains("correction statistics"), "{err}");
    }
}
