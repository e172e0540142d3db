//! One demonstration as a motion of the hand: the phases, the planned path and its timing,
//! the aim error's correction, sampled by the motion-capture simulator.

use glam::{DQuat, DVec3};

use crate::pose::Pose;
use crate::sim::mocap::MotionSource;
use crate::task::{GraspOffset, TaskScene, TaskStart};

use super::config::Traits;
use super::habits::{HabitKind, PlacedInjection};
pub use super::phase::MotionPhase;
pub(super) use super::phase::min_jerk;

/// One sample of the planned (tremor-free) grip motion.
#[derive(Debug, Clone, Copy)]
pub(super) struct Knot {
    pub(super) grip: Pose,
    pub(super) phase: MotionPhase,
}

/// Visual servoing of the aim error near the vial: from `t0` on, the lateral offset goes
/// from `e0` to `e_final` with time constant `tau` (a proportional correction, gain 1/tau),
/// oscillating when `omega` > 0 (overshooting corrections).
#[derive(Debug, Clone, Copy)]
pub(super) struct LateralCorrection {
    pub(super) t0: f64,
    pub(super) tau: f64,
    pub(super) omega: f64,
    pub(super) e0: DVec3,
    pub(super) e_final: DVec3,
}

impl LateralCorrection {
    /// Offset to add to the planned path (which carries `e0`).
    fn offset(&self, t: f64) -> DVec3 {
        if t <= self.t0 {
            return DVec3::ZERO;
        }
        let u = t - self.t0;
        let remaining = (-u / self.tau).exp() * (self.omega * u).cos();
        (self.e_final - self.e0) * (1.0 - remaining)
    }
}

/// Time step of the planned motion table, seconds.
pub(super) const KNOT_SECS: f64 = 0.002;

/// One demonstration's hand motion as a continuous function of time.
#[derive(Debug, Clone)]
pub struct HandMotion {
    pub(super) scene: TaskScene,
    pub(super) grasp: GraspOffset,
    pub(super) knots: Vec<Knot>,
    pub(super) correction: Option<LateralCorrection>,
    pub(super) tremor: Vec<(DVec3, DVec3, f64, f64)>,
    pub(super) opening_m: f64,
    /// The habit injected into it, placed in time (none for a clean demonstration).
    pub(super) injection: Option<PlacedInjection>,
    /// The traits this demonstration was made with.
    pub traits: Traits,
    /// Where it started.
    pub start: TaskStart,
}

impl HandMotion {
    fn knot_index(&self, t_secs: f64) -> (usize, f64) {
        let x = (t_secs / KNOT_SECS).max(0.0);
        let i = (x.floor() as usize).min(self.knots.len().saturating_sub(1));
        (i, (x - i as f64).clamp(0.0, 1.0))
    }

    /// The phase at time `t_secs`.
    pub fn phase_at(&self, t_secs: f64) -> MotionPhase {
        let (i, _) = self.knot_index(self.planned_time(t_secs));
        self.knots.get(i).map_or(MotionPhase::Hold, |k| k.phase)
    }

    /// The habit that changes the motion at time `t_secs` (its ground-truth tag), if any.
    pub fn habit_at(&self, t_secs: f64) -> Option<HabitKind> {
        self.injection.filter(|i| i.changes(t_secs)).map(|i| i.kind)
    }

    /// The tag of every row of a demonstration recorded from this motion (`times_secs`: the
    /// rows' times on the motion's clock, as `Demonstration::time_secs`).
    pub fn habit_tags(&self, times_secs: &[f64]) -> Vec<Option<HabitKind>> {
        times_secs.iter().map(|&t| self.habit_at(t)).collect()
    }

    /// The habit injected into this motion, if any.
    pub fn injected_habit(&self) -> Option<HabitKind> {
        self.injection.map(|i| i.kind)
    }

    fn planned_time(&self, t_secs: f64) -> f64 {
        self.injection.map_or(t_secs, |i| i.planned_time(t_secs))
    }

    /// The planned grip pose without tremor or habit at planned time `t`.
    pub(super) fn grip(&self, t: f64) -> Pose {
        let (i, s) = self.knot_index(t);
        let a = self.knots[i].grip;
        let mut pose = match self.knots.get(i + 1) {
            Some(b) => a.lerp(&b.grip, s),
            None => a,
        };
        if let Some(c) = &self.correction {
            pose.position_m += c.offset(t);
        }
        pose
    }
}

impl MotionSource for HandMotion {
    fn duration_secs(&self) -> f64 {
        let planned = self.knots.len().saturating_sub(1) as f64 * KNOT_SECS;
        match &self.injection {
            Some(i) => (planned + i.extra_secs()).max(i.end_secs() + KNOT_SECS),
            None => planned,
        }
    }

    fn sample(&self, t_secs: f64) -> (Pose, Pose, f64) {
        // A pause holds the planned motion and its tremor still (the hand rests), then the rest
        // follows later: the rows after it are the clean motion's, shifted by the pause.
        let planned_t = self.planned_time(t_secs);
        let mut grip = self.grip(planned_t);
        if let Some(i) = &self.injection {
            i.apply(t_secs, &mut grip);
        }
        for (amp_pos, amp_rot, freq, phase) in &self.tremor {
            let s = (std::f64::consts::TAU * freq * planned_t + phase).sin();
            grip.position_m += *amp_pos * s;
            grip.rotation = (DQuat::from_scaled_axis(*amp_rot * s) * grip.rotation).normalize();
        }
        let pipette = self.scene.pipette_pose(&grip, &self.grasp);
        (grip, pipette, self.opening_m)
    }
}
