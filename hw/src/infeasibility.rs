//! Which transitions of a pose sequence the arm cannot follow: the ground truth that feasibility
//! w claims to detect, from the bench's own limits alone (no model). A transition `p_t ->
//! p_{t+1}` over one control step is infeasible when
//! - `p_{t+1}` lies outside the workspace box ([`InfeasibilityKind::Workspace`]) or outside the
//!   rotation limits ([`InfeasibilityKind::RotationLimit`]);
//! - it needs more linear or angular TCP speed than the arm has ([`InfeasibilityKind::Speed`]);
//! - or it changes the TCP velocity of the step before it by more than the arm's acceleration
//!   allows within one step ([`InfeasibilityKind::Acceleration`]).
//!
//! Speeds and accelerations are the finite differences at the control period, judged against
//! the limits times [`LIMIT_TOLERANCE`] (so that motion at the limit, such as the robot's own,
//! and the capture's noise are not flagged). The first kind that applies, in the order above,
//! is the tag. A transition touching an untracked pose has no tag (it cannot be judged).
//!
//! Unlike a habit's tag, which covers every row a habit changed (its feasible ramps too), this
//! tag is set exactly on the rows the arm cannot follow.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::config::BenchConfig;
use crate::limits::{PoseLimits, SpeedLimits};
use crate::pose::{Pose, Pose6};

/// How far above a speed or acceleration limit a transition must be to be infeasible: 1.1, i.e.
/// 10 % (the resampled capture's noise moves a step's speed by a few mm/s).
pub const LIMIT_TOLERANCE: f64 = 1.1;

/// Why the arm cannot follow a transition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InfeasibilityKind {
    /// The next pose is outside the workspace box.
    Workspace,
    /// The next pose is outside the rotation limits.
    RotationLimit,
    /// Faster than the TCP speed limits.
    Speed,
    /// A velocity change above the TCP acceleration limits.
    Acceleration,
}

impl InfeasibilityKind {
    /// Every kind, in the order they are checked.
    pub const ALL: [Self; 4] = [
        Self::Workspace,
        Self::RotationLimit,
        Self::Speed,
        Self::Acceleration,
    ];

    /// The stable id (CSV, store, exports).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Workspace => "workspace",
            Self::RotationLimit => "rotation_limit",
            Self::Speed => "speed",
            Self::Acceleration => "acceleration",
        }
    }

    /// Parse an id.
    pub fn parse(id: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.as_str() == id)
    }

    /// A small positive code for numeric columns (0 is "feasible").
    pub fn code(self) -> i64 {
        match self {
            Self::Workspace => 1,
            Self::RotationLimit => 2,
            Self::Speed => 3,
            Self::Acceleration => 4,
        }
    }

    /// The kind of a code ([`InfeasibilityKind::code`]); 0 and unknown codes are `None`.
    pub fn from_code(code: i64) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.code() == code)
    }
}

/// The limits a transition is judged against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmLimits {
    /// Workspace box and rotation limits.
    pub pose: PoseLimits,
    /// TCP speed limits.
    pub speed: SpeedLimits,
    /// Linear TCP acceleration limit, m/s².
    pub accel_mps2: f64,
    /// Angular TCP acceleration limit, rad/s².
    pub angular_accel_radps2: f64,
    /// The control period the poses are sampled at, seconds.
    pub control_period_secs: f64,
}

impl ArmLimits {
    /// The limits of a bench.
    pub fn of_bench(bench: &BenchConfig) -> Self {
        Self {
            pose: PoseLimits::from_config(bench),
            speed: SpeedLimits::from_config(bench),
            accel_mps2: bench.arm.tcp_accel_limit_mps2,
            angular_accel_radps2: bench.arm.tcp_angular_accel_limit_radps2,
            control_period_secs: bench.arm.control_period_secs,
        }
    }

    /// The tag of each transition `t -> t+1` of `poses` (T-1 values; `None`: feasible, or not
    /// judged because it touches an untracked pose). `tracked`: per-pose flags, `None` = all
    /// tracked. A non-finite pose is never judged.
    pub fn tag_transitions(
        &self,
        poses: &[Pose6],
        tracked: Option<&[bool]>,
    ) -> Vec<Option<InfeasibilityKind>> {
        let n = poses.len().saturating_sub(1);
        let ok = |t: usize| tracked.is_none_or(|f| f.get(t).copied().unwrap_or(false));
        let parsed: Vec<Option<Pose>> = poses.iter().map(|p| Pose::from_pose6(p).ok()).collect();
        let dt = self.control_period_secs;
        // Linear and angular velocity of transition t, when both ends are known.
        let velocity = |t: usize| -> Option<(DVec3, DVec3)> {
            match (parsed.get(t)?, parsed.get(t + 1)?) {
                (Some(a), Some(b)) if ok(t) && ok(t + 1) => {
                    Some(((b.position_m - a.position_m) / dt, a.rotation_to(b) / dt))
                }
                _ => None,
            }
        };
        (0..n)
            .map(|t| {
                let (linear, angular) = velocity(t)?;
                let next = parsed[t + 1]?;
                if self.pose.position_violation_m(&next) > 0.0 {
                    return Some(InfeasibilityKind::Workspace);
                }
                if self.pose.rotation_violation_rad(&next) > 0.0 {
                    return Some(InfeasibilityKind::RotationLimit);
                }
                if linear.length() > self.speed.linear_mps * LIMIT_TOLERANCE
                    || angular.length() > self.speed.angular_radps * LIMIT_TOLERANCE
                {
                    return Some(InfeasibilityKind::Speed);
                }
                let before = if t == 0 { None } else { velocity(t - 1) };
                if let Some((lin0, ang0)) = before
                    && ((linear - lin0).length() / dt > self.accel_mps2 * LIMIT_TOLERANCE
                        || (angular - ang0).length() / dt > self.angular_accel_radps2 * LIMIT_TOLERANCE)
                {
                    return Some(InfeasibilityKind::Acceleration);
                }
                None
            })
            .collect()
    }

    /// Per pose (T values), aligned with the rows of a demonstration: pose `t` carries the tag of
    /// the transition leaving it; the last pose, which leaves none, carries none.
    pub fn tag_poses(&self, poses: &[Pose6], tracked: Option<&[bool]>) -> Vec<Option<InfeasibilityKind>> {
        let mut tags = self.tag_transitions(poses, tracked);
        if !poses.is_empty() {
            tags.push(None);
        }
        tags
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> ArmLimits {
        ArmLimits::of_bench(&BenchConfig::default_sim())
    }

    /// A straight line along x at `speed_mps`, `n` poses.
    fn line(speed_mps: f64, n: usize) -> Vec<Pose6> {
        let dt = limits().control_period_secs;
        (0..n)
            .map(|t| [-0.2 + speed_mps * dt * t as f64, 0.0, 0.0, 0.0, 0.0, 0.0])
            .collect()
    }

    #[test]
    fn motion_within_the_limits_is_feasible_and_each_limit_is_its_own_kind() {
        let l = limits();
        assert!(
            l.tag_transitions(&line(0.2, 10), None)
                .iter()
                .all(Option::is_none)
        );
        // 0.25 m/s is the limit itself: still feasible (the tolerance).
        assert!(
            l.tag_transitions(&line(0.25, 10), None)
                .iter()
                .all(Option::is_none)
        );
        let fast = l.tag_transitions(&line(0.4, 10), None);
        assert!(
            fast.iter().all(|t| *t == Some(InfeasibilityKind::Speed)),
            "{fast:?}"
        );
        // Out of the box along x (half size 0.25 m) from the pose that crosses it.
        let mut out = line(0.1, 5);
        out.push([0.26, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let tags = l.tag_transitions(&out, None);
        assert_eq!(tags[4], Some(InfeasibilityKind::Workspace));
        assert!(tags[..4].iter().all(Option::is_none));
        // Past the 30 deg limit about x, slowly.
        let tilt: Vec<Pose6> = (0..40)
            .map(|t| [0.0, 0.0, 0.0, (t as f64 * 0.8).to_radians(), 0.0, 0.0])
            .collect();
        let tags = l.tag_transitions(&tilt, None);
        for (t, tag) in tags.iter().enumerate() {
            let beyond = ((t + 1) as f64 * 0.8) > 30.0;
            assert_eq!(tag.is_some(), beyond, "transition {t}");
            if beyond {
                assert_eq!(*tag, Some(InfeasibilityKind::RotationLimit));
            }
        }
        // From rest to 0.24 m/s in one step: 2.4 m/s², under 2.5 x 1.1; to 0.25 m/s and back
        // within speed, a reversal of 0.5 m/s in one step: 5 m/s².
        let dt = l.control_period_secs;
        let mut turn = vec![[0.0; 6], [0.0; 6], [0.24 * dt, 0.0, 0.0, 0.0, 0.0, 0.0]];
        turn.push([0.0; 6]);
        let tags = l.tag_transitions(&turn, None);
        assert_eq!(tags, vec![None, None, Some(InfeasibilityKind::Acceleration)]);
    }

    #[test]
    fn untracked_poses_are_not_judged_and_poses_carry_the_transition_leaving_them() {
        let l = limits();
        let p = line(0.4, 6);
        let mut tracked = vec![true; 6];
        tracked[2] = false;
        let tags = l.tag_transitions(&p, Some(&tracked));
        assert_eq!(tags[1], None, "into an untracked pose");
        assert_eq!(tags[2], None, "out of an untracked pose");
        assert_eq!(tags[3], Some(InfeasibilityKind::Speed));
        let per_pose = l.tag_poses(&p, None);
        assert_eq!(per_pose.len(), 6);
        assert_eq!(per_pose[5], None);
        assert_eq!(
            InfeasibilityKind::from_code(InfeasibilityKind::Speed.code()),
            Some(InfeasibilityKind::Speed)
        );
        assert_eq!(
            InfeasibilityKind::parse("rotation_limit"),
            Some(InfeasibilityKind::RotationLimit)
        );
    }

    #[test]
    fn a_wrist_excursion_is_tagged_by_habit_on_all_its_rows_and_by_infeasibility_only_past_the_limit() {
        use crate::sim::{
            HabitKind, HabitSizes, Injection, InjectionPhase, Participant, ParticipantConfig, capture_take,
        };
        use crate::task::TaskScene;
        use rand::SeedableRng;
        let bench = BenchConfig::default_sim();
        let scene = TaskScene::new(&bench);
        let pc = ParticipantConfig::shipped().remove(1);
        let best = pc.best;
        let mut person = Participant::new(pc, &bench);
        person.restore(best).expect("best traits");
        let inj = Injection {
            kind: HabitKind::WristBeyondLimit,
            phase: InjectionPhase::Approach,
            sizes: HabitSizes::default(),
        };
        let mut rng = rand::rngs::StdRng::seed_from_u64(11);
        let start = scene.random_demonstration_start(&mut rng);
        let motion = person.demonstrate_with(&scene, &start, &mut rng, Some(&inj));
        let (_, demo) = capture_take(&motion, &bench, 11).expect("capture");
        let demo = demo.expect("tracked");
        let habit = motion.habit_tags(&demo.time_secs);
        let tags = limits().tag_poses(&demo.interface, Some(&demo.tracked));
        let in_habit = |t: &usize| habit[*t].is_some();
        let rotation: Vec<usize> = (0..demo.len())
            .filter(|t| tags[*t] == Some(InfeasibilityKind::RotationLimit))
            .collect();
        assert!(!rotation.is_empty(), "the excursion passes the rotation limit");
        assert!(
            rotation.iter().all(|t| in_habit(t) || in_habit(&(t + 1))),
            "only the excursion breaks the rotation limit"
        );
        let feasible_in_habit = (0..demo.len())
            .filter(|t| in_habit(t) && tags[*t].is_none())
            .count();
        assert!(
            feasible_in_habit > 0,
            "the turn up to the limit is the habit's, yet feasible"
        );
    }
}
