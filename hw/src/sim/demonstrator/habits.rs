//! Habits that make part of a demonstration infeasible for the robot, in space as well as in
//! time, and feasible pauses as their control. A habit is injected into one phase of the
//! motion and changes the hand's pose over a window of time; every resampled row inside that
//! window carries the habit's kind as its ground-truth tag (clean rows carry none), so the
//! feasibility w can be scored against the truth.
//!
//! The kinds, with what the robot cannot do (the bench's limits are `[workspace]` and `[arm]`
//! of the bench TOML):
//! - `wrist_beyond_limit`: the wrist turns about the fixed x axis past the rotation limit by
//!   `sizes.wrist_beyond_limit_deg`, at the arm's angular speed limit, holds, and turns back.
//!   Infeasible in space: the arm stops at its limit.
//! - `leave_workspace`: the hand leaves the workspace box through its nearest face by
//!   `sizes.workspace_excursion_m`, at the arm's speed limit, holds, and comes back.
//! - `jump`: the hand is displaced sideways by `sizes.jump_m` from one instant to the next and
//!   back after `sizes.jump_hold_secs` (a slip of the hand): further than the arm
//!   moves in one control step at its speed limit.
//! - `acceleration`: a sideways flick whose peak acceleration is `sizes.acceleration_mps2`
//!   (above the arm's acceleration limit) while its peak speed stays at the speed limit.
//! - `glitch_train`: a run of one-step jumps, as when the motion capture swaps two markers of
//!   the interface: for `sizes.glitch_train_secs`, every `sizes.glitch_every_secs` the pose jumps
//!   sideways by `sizes.glitch_m` for `sizes.glitch_secs` and back. Each jump is further than the
//!   arm moves in one control step; between the jumps the motion is the clean one (and untagged).
//! - `pause` (the control): the hand holds still for `sizes.pause_secs`. A robot can follow
//!   it; a feasibility score that flags it is wrong.
//!
//! Participant files carry them as `[injected_habits]` (every share 0 by default: the shipped
//! participants have none): the share of demonstrations with each habit, the phase it is
//! injected in and the sizes. The weighting experiment injects them directly
//! ([`crate::sim::Participant::demonstrate_with`]).

use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

use crate::error::{HwError, HwResult};
use crate::limits::PoseLimits;
use crate::pose::Pose;

use super::phase::{MotionPhase, min_jerk};

/// A habit that changes a demonstration (its ground-truth tag).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HabitKind {
    /// The wrist past the rotation limit.
    WristBeyondLimit,
    /// The hand outside the workspace box.
    LeaveWorkspace,
    /// A displacement larger than one control step can follow.
    Jump,
    /// A flick above the acceleration limit.
    Acceleration,
    /// A run of one-step jumps (a marker swap of the motion capture).
    GlitchTrain,
    /// A feasible pause (the control).
    Pause,
}

impl HabitKind {
    /// Every kind, the infeasible ones first.
    pub const ALL: [Self; 6] = [
        Self::WristBeyondLimit,
        Self::LeaveWorkspace,
        Self::Jump,
        Self::Acceleration,
        Self::GlitchTrain,
        Self::Pause,
    ];

    /// The stable id (TOML, CSV, store).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::WristBeyondLimit => "wrist_beyond_limit",
            Self::LeaveWorkspace => "leave_workspace",
            Self::Jump => "jump",
            Self::Acceleration => "acceleration",
            Self::GlitchTrain => "glitch_train",
            Self::Pause => "pause",
        }
    }

    /// Parse an id.
    pub fn parse(id: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.as_str() == id)
    }

    /// False for the control (a pause the robot can follow).
    pub fn is_infeasible(self) -> bool {
        self != Self::Pause
    }

    /// A small positive code for numeric columns (its place in [`HabitKind::ALL`] + 1; 0 is
    /// "clean").
    pub fn code(self) -> i64 {
        Self::ALL
            .iter()
            .position(|k| *k == self)
            .map_or(0, |i| i as i64 + 1)
    }

    /// The kind of a code ([`HabitKind::code`]); 0 and unknown codes are `None`.
    pub fn from_code(code: i64) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.code() == code)
    }
}

/// Where in the motion a habit is injected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum InjectionPhase {
    /// Carrying the pipette to the vial.
    Transport,
    /// The descent from the hover point (60 mm above the opening by default) to the rim.
    #[default]
    Approach,
    /// Below the rim.
    Insertion,
}

impl InjectionPhase {
    /// Every phase.
    pub const ALL: [Self; 3] = [Self::Transport, Self::Approach, Self::Insertion];

    /// The stable id.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Transport => "transport",
            Self::Approach => "approach",
            Self::Insertion => "insertion",
        }
    }

    /// Parse an id.
    pub fn parse(id: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.as_str() == id)
    }

    pub(super) fn motion_phase(self) -> MotionPhase {
        match self {
            Self::Transport => MotionPhase::Transport,
            Self::Approach => MotionPhase::Approach,
            Self::Insertion => MotionPhase::Insertion,
        }
    }
}

/// How large each habit is. The defaults are past the bench's limits by a margin, and were
/// set from the detection table alone (`fabco_learning::experiment::detection`: injected rows
/// at mean w below 0.5 on the `starter` models), never from policy success.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HabitSizes {
    /// How far past the rotation limit about x the wrist turns, degrees.
    pub wrist_beyond_limit_deg: f64,
    /// How far outside the workspace box the hand goes, metres.
    pub workspace_excursion_m: f64,
    /// The sideways jump, metres.
    pub jump_m: f64,
    /// Peak acceleration of the flick, m/s².
    pub acceleration_mps2: f64,
    /// Length of a pause, seconds.
    pub pause_secs: f64,
    /// How long an excursion (wrist, workspace) is held before the hand comes back, seconds.
    pub excursion_hold_secs: f64,
    /// How long a jump is held before the hand jumps back, seconds.
    pub jump_hold_secs: f64,
    /// The sideways jump of each glitch of a glitch train, metres.
    pub glitch_m: f64,
    /// How long each glitch lasts, seconds (one control step at the shipped bench).
    pub glitch_secs: f64,
    /// Time from one glitch to the next, seconds.
    pub glitch_every_secs: f64,
    /// How long the train of glitches lasts, seconds.
    pub glitch_train_secs: f64,
}

impl Default for HabitSizes {
    fn default() -> Self {
        Self {
            wrist_beyond_limit_deg: 25.0,
            workspace_excursion_m: 0.05,
            jump_m: 0.05,
            acceleration_mps2: 8.0,
            pause_secs: 1.0,
            excursion_hold_secs: 1.0,
            jump_hold_secs: 0.2,
            glitch_m: 0.03,
            glitch_secs: 0.1,
            glitch_every_secs: 0.3,
            glitch_train_secs: 1.2,
        }
    }
}

impl HabitSizes {
    /// Every size must be positive and finite; errors name the field.
    pub fn validate(&self, origin: &str, section: &str) -> HwResult<()> {
        for (name, v) in [
            ("wrist_beyond_limit_deg", self.wrist_beyond_limit_deg),
            ("workspace_excursion_m", self.workspace_excursion_m),
            ("jump_m", self.jump_m),
            ("acceleration_mps2", self.acceleration_mps2),
            ("pause_secs", self.pause_secs),
            ("excursion_hold_secs", self.excursion_hold_secs),
            ("jump_hold_secs", self.jump_hold_secs),
            ("glitch_m", self.glitch_m),
            ("glitch_secs", self.glitch_secs),
            ("glitch_every_secs", self.glitch_every_secs),
            ("glitch_train_secs", self.glitch_train_secs),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(HwError::InvalidConfig {
                    field: format!("{origin}: {section}.{name}"),
                    reason: format!("must be positive, got {v}"),
                });
            }
        }
        if self.glitch_secs >= self.glitch_every_secs {
            return Err(HwError::InvalidConfig {
                field: format!("{origin}: {section}.glitch_secs"),
                reason: format!(
                    "a glitch ({} s) must be shorter than the time between glitches ({} s)",
                    self.glitch_secs, self.glitch_every_secs
                ),
            });
        }
        Ok(())
    }
}

/// A participant's injected habits (`[injected_habits]` of a participant file).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InjectedHabits {
    /// The phase the habits occur in.
    pub phase: InjectionPhase,
    /// Share of demonstrations with the wrist past its limit.
    pub wrist_beyond_limit_share: f64,
    /// Share of demonstrations that leave the workspace.
    pub leave_workspace_share: f64,
    /// Share of demonstrations with a jump.
    pub jump_share: f64,
    /// Share of demonstrations with a flick above the acceleration limit.
    pub acceleration_share: f64,
    /// Share of demonstrations with a glitch train.
    pub glitch_train_share: f64,
    /// Share of demonstrations with a pause.
    pub pause_share: f64,
    /// Their sizes.
    pub sizes: HabitSizes,
}

impl InjectedHabits {
    /// The share of one kind.
    pub fn share(&self, kind: HabitKind) -> f64 {
        match kind {
            HabitKind::WristBeyondLimit => self.wrist_beyond_limit_share,
            HabitKind::LeaveWorkspace => self.leave_workspace_share,
            HabitKind::Jump => self.jump_share,
            HabitKind::Acceleration => self.acceleration_share,
            HabitKind::GlitchTrain => self.glitch_train_share,
            HabitKind::Pause => self.pause_share,
        }
    }

    /// True when no habit is ever injected.
    pub fn is_none(&self) -> bool {
        HabitKind::ALL.iter().all(|&k| self.share(k) == 0.0)
    }

    /// Shares in [0, 1] with a sum of at most 1 (one habit per demonstration at most), and
    /// valid sizes; errors name the field.
    pub fn validate(&self, origin: &str) -> HwResult<()> {
        let mut sum = 0.0;
        for kind in HabitKind::ALL {
            let v = self.share(kind);
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return Err(HwError::InvalidConfig {
                    field: format!("{origin}: injected_habits.{}_share", kind.as_str()),
                    reason: format!("must be in [0, 1], got {v}"),
                });
            }
            sum += v;
        }
        if sum > 1.0 + 1e-9 {
            return Err(HwError::InvalidConfig {
                field: format!("{origin}: injected_habits"),
                reason: format!("the shares add up to {sum}; at most one habit per demonstration (sum <= 1)"),
            });
        }
        self.sizes.validate(origin, "injected_habits.sizes")
    }
}

/// One habit to inject into a demonstration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Injection {
    /// Which habit.
    pub kind: HabitKind,
    /// In which phase.
    pub phase: InjectionPhase,
    /// Its sizes.
    pub sizes: HabitSizes,
}

/// An injection placed in time on one motion: the offset it adds to the hand's pose, and the
/// window of time it changes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct PlacedInjection {
    pub(super) kind: HabitKind,
    /// Motion time at which it begins, seconds.
    pub(super) t0_secs: f64,
    /// How long it changes the motion, seconds (the pause's own length for a pause).
    pub(super) window_secs: f64,
    /// Ramp of an excursion (to and from the held offset), seconds.
    ramp_secs: f64,
    /// Translation at full offset (excursion, jump, flick amplitude), metres.
    offset_m: DVec3,
    /// Rotation about fixed x at full offset, radians.
    rotation_x_rad: f64,
    /// A pulse train (the glitch train): each pulse's length and the time between pulses,
    /// seconds; the offset applies only inside a pulse.
    pulses: Option<(f64, f64)>,
}

/// The bench's limits as a demonstrator's habits need them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct HabitLimits {
    pub(super) pose: PoseLimits,
    pub(super) linear_speed_mps: f64,
    pub(super) angular_speed_radps: f64,
}

impl HabitLimits {
    /// The limits of `bench`.
    pub(super) fn of_bench(bench: &crate::config::BenchConfig) -> Self {
        Self {
            pose: PoseLimits::from_config(bench),
            linear_speed_mps: bench.arm.tcp_speed_limit_mps,
            angular_speed_radps: bench.arm.tcp_angular_speed_limit_radps,
        }
    }
}

/// min-jerk's peak speed over its average.
const MIN_JERK_PEAK: f64 = 1.875;
/// Length of the acceleration flick, seconds (two control steps at 0.1 s).
const FLICK_SECS: f64 = 0.2;

impl PlacedInjection {
    /// Place `inj` at `t0_secs`, where the hand is at `grip` (its sideways direction `side`,
    /// a unit vector in the horizontal plane).
    pub(super) fn place(
        inj: &Injection,
        t0_secs: f64,
        grip: &Pose,
        side: DVec3,
        limits: &HabitLimits,
    ) -> Self {
        let s = &inj.sizes;
        let hold = s.excursion_hold_secs;
        let mut p = Self {
            kind: inj.kind,
            t0_secs,
            window_secs: 0.0,
            ramp_secs: 0.0,
            offset_m: DVec3::ZERO,
            rotation_x_rad: 0.0,
            pulses: None,
        };
        match inj.kind {
            HabitKind::WristBeyondLimit => {
                let rx = grip.euler_xyz_rad().x;
                let sign = if rx < 0.0 { -1.0 } else { 1.0 };
                let target = limits.pose.rotation_limit_rad.x + s.wrist_beyond_limit_deg.to_radians();
                let turn = target - rx.abs();
                p.rotation_x_rad = sign * turn;
                p.ramp_secs = MIN_JERK_PEAK * turn / limits.angular_speed_radps;
                p.window_secs = 2.0 * p.ramp_secs + hold;
            }
            HabitKind::LeaveWorkspace => {
                // Out through the nearest face of the box.
                let pos = grip.position_m;
                let margin = limits.pose.half_size_m - pos.abs();
                let axis = if margin.x <= margin.y && margin.x <= margin.z {
                    0
                } else if margin.y <= margin.z {
                    1
                } else {
                    2
                };
                let mut dir = DVec3::ZERO;
                dir[axis] = if pos[axis] < 0.0 { -1.0 } else { 1.0 };
                let distance = margin[axis].max(0.0) + s.workspace_excursion_m;
                p.offset_m = dir * distance;
                p.ramp_secs = MIN_JERK_PEAK * distance / limits.linear_speed_mps;
                p.window_secs = 2.0 * p.ramp_secs + hold;
            }
            HabitKind::Jump => {
                p.offset_m = side * s.jump_m;
                p.window_secs = s.jump_hold_secs;
            }
            HabitKind::Acceleration => {
                // d(t) = A (1 - cos(2 pi t / T)) / 2: peak acceleration 2 pi^2 A / T^2.
                let amplitude =
                    s.acceleration_mps2 * FLICK_SECS * FLICK_SECS / (2.0 * std::f64::consts::PI.powi(2));
                p.offset_m = side * amplitude;
                p.window_secs = FLICK_SECS;
            }
            HabitKind::GlitchTrain => {
                p.offset_m = side * s.glitch_m;
                p.window_secs = s.glitch_train_secs;
                p.pulses = Some((s.glitch_secs, s.glitch_every_secs));
            }
            HabitKind::Pause => p.window_secs = s.pause_secs,
        }
        p
    }

    /// True when motion time `t_secs` lies inside the window it changes (its ends excluded:
    /// there the offset is zero).
    pub(super) fn changes(&self, t_secs: f64) -> bool {
        let inside = t_secs > self.t0_secs && t_secs < self.t0_secs + self.window_secs;
        match self.pulses {
            // Inside one of the pulses that start at t0, t0 + every, ... (their ends excluded).
            Some((length, every)) => {
                let u = (t_secs - self.t0_secs).rem_euclid(every);
                inside && u > 0.0 && u < length
            }
            None => inside,
        }
    }

    /// The time of the planned motion to sample at `t_secs` (a pause holds, then the rest of
    /// the motion follows later).
    pub(super) fn planned_time(&self, t_secs: f64) -> f64 {
        if self.kind != HabitKind::Pause || t_secs < self.t0_secs {
            t_secs
        } else if t_secs < self.t0_secs + self.window_secs {
            self.t0_secs
        } else {
            t_secs - self.window_secs
        }
    }

    /// How much longer it makes the motion, seconds.
    pub(super) fn extra_secs(&self) -> f64 {
        if self.kind == HabitKind::Pause {
            self.window_secs
        } else {
            0.0
        }
    }

    /// End of the window, seconds.
    pub(super) fn end_secs(&self) -> f64 {
        self.t0_secs + self.window_secs
    }

    /// Apply its offset at `t_secs` to `grip`.
    pub(super) fn apply(&self, t_secs: f64, grip: &mut Pose) {
        if !self.changes(t_secs) {
            return;
        }
        let u = t_secs - self.t0_secs;
        let level = match self.kind {
            HabitKind::WristBeyondLimit | HabitKind::LeaveWorkspace => {
                let up = min_jerk(u / self.ramp_secs);
                let down = min_jerk((self.window_secs - u) / self.ramp_secs);
                up.min(down)
            }
            HabitKind::Jump | HabitKind::GlitchTrain => 1.0,
            HabitKind::Acceleration => 0.5 * (1.0 - (std::f64::consts::TAU * u / self.window_secs).cos()),
            HabitKind::Pause => 0.0,
        };
        grip.position_m += self.offset_m * level;
        if self.rotation_x_rad != 0.0 {
            grip.rotation = (DQuat::from_rotation_x(self.rotation_x_rad * level) * grip.rotation).normalize();
        }
    }
}
