//! A synthetic participant: their current traits, and one demonstration planned from them
//! (the path from the start to the vial, its speed caps, the tremor).

use glam::{DQuat, DVec3};
use rand::Rng;
use rand_distr::{Distribution, Normal};

use crate::config::BenchConfig;
use crate::error::HwResult;
use crate::pose::Pose;
use crate::task::{TaskScene, TaskStart};

use super::config::{ParticipantConfig, Traits};
use super::habits::{HabitKind, HabitLimits, Injection, PlacedInjection};
use super::motion::{HandMotion, KNOT_SECS, Knot, LateralCorrection, MotionPhase, min_jerk};

/// A synthetic participant with their current traits.
#[derive(Debug, Clone)]
pub struct Participant {
    /// Their configuration.
    pub config: ParticipantConfig,
    pub(super) current: Traits,
    linear_limit_mps: f64,
    habit_limits: HabitLimits,
}

impl Participant {
    /// A participant at the bench `bench` (they were told its speed limit).
    pub fn new(config: ParticipantConfig, bench: &BenchConfig) -> Self {
        Self {
            current: config.habits,
            config,
            linear_limit_mps: bench.arm.tcp_speed_limit_mps,
            habit_limits: HabitLimits::of_bench(bench),
        }
    }

    /// The traits they would demonstrate with now.
    pub fn current(&self) -> Traits {
        self.current
    }

    /// Continue from traits saved earlier (a resumed session); invalid traits are refused.
    pub fn restore(&mut self, traits: Traits) -> HwResult<()> {
        traits.validate("restored traits", &self.config.name)?;
        self.current = traits;
        Ok(())
    }

    /// Plan one demonstration from `start`.
    ///
    /// The grip follows one smooth path: from the start straight towards the hover point above
    /// the vial, blended (no stop) into the vertical descent through the rim to the bottom.
    /// Along it the speed rises and falls with the hand's acceleration, capped at `haste`
    /// times the robot's speed limit during the transport and at the (haste-scaled) approach
    /// and insertion speeds near the vial. The rotation turns from the start orientation to
    /// upright over the transport (after an optional snap), with the excursion as a bump.
    /// With `[injected_habits]` in their file, one habit is drawn by its share (after every
    /// other draw, so the same seed gives the same demonstration with and without it).
    pub fn demonstrate(&self, scene: &TaskScene, start: &TaskStart, rng: &mut impl Rng) -> HandMotion {
        let mut motion = self.plan(scene, start, rng);
        let habits = &self.config.injected_habits;
        if !habits.is_none() {
            let u: f64 = rng.random();
            let mut cumulative = 0.0;
            let drawn = HabitKind::ALL.into_iter().find(|&k| {
                cumulative += habits.share(k);
                u < cumulative
            });
            if let Some(kind) = drawn {
                let injection = Injection {
                    kind,
                    phase: habits.phase,
                    sizes: habits.sizes,
                };
                self.inject(&mut motion, &injection, rng);
            }
        }
        motion
    }

    /// Plan one demonstration from `start` with `injection` (or none) instead of the habits of
    /// their file: the weighting experiment's way of choosing which demonstrations carry a
    /// habit. The same seed gives the same demonstration apart from the habit.
    pub fn demonstrate_with(
        &self,
        scene: &TaskScene,
        start: &TaskStart,
        rng: &mut impl Rng,
        injection: Option<&Injection>,
    ) -> HandMotion {
        let mut motion = self.plan(scene, start, rng);
        if let Some(injection) = injection {
            self.inject(&mut motion, injection, rng);
        }
        motion
    }

    /// Place `injection` at the start of its phase (a motion without that phase stays clean).
    fn inject(&self, motion: &mut HandMotion, injection: &Injection, rng: &mut impl Rng) {
        let phase = injection.phase.motion_phase();
        let Some(k) = motion.knots.iter().position(|k| k.phase == phase) else {
            return;
        };
        let t0 = k as f64 * KNOT_SECS;
        let angle = rng.random_range(0.0..std::f64::consts::TAU);
        let side = DVec3::new(angle.cos(), angle.sin(), 0.0);
        motion.injection = Some(PlacedInjection::place(
            injection,
            t0,
            &motion.grip(t0),
            side,
            &self.habit_limits,
        ));
    }

    /// This demonstration's traits: the current ones, varied.
    fn varied_traits(&self, rng: &mut impl Rng) -> Traits {
        let vary = Normal::new(0.0, self.config.variability).expect("validated variability");
        let f = self
            .current
            .fields()
            .map(|v| (v * (1.0 + vary.sample(rng))).max(0.0));
        let mut tr = Traits::from_fields(f);
        tr.haste = tr.haste.max(0.05);
        tr.correction_secs = tr.correction_secs.max(0.02);
        tr.start_snap_fraction = tr.start_snap_fraction.min(1.0);
        tr
    }

    fn plan(&self, scene: &TaskScene, start: &TaskStart, rng: &mut impl Rng) -> HandMotion {
        let st = &self.config.style;
        let tr = self.varied_traits(rng);

        let grasp = start.grasp;
        let r0 = start.pose.rotation;
        // The pipette upright, keeping part of the start yaw, with a small residual tilt.
        let tilt_sd = Normal::new(0.0, 0.5_f64.to_radians()).expect("constant");
        let yaw = start.pose.euler_xyz_rad().z * st.yaw_keep_fraction;
        let pipette_target = Pose::from_position_euler(
            DVec3::ZERO,
            DVec3::new(tilt_sd.sample(rng), tilt_sd.sample(rng), yaw),
        )
        .rotation;
        let r_target = (pipette_target * grasp.tilt.conjugate()).normalize();

        let mut knots: Vec<Knot> = Vec::new();
        let p0 = start.pose;
        let hold = |knots: &mut Vec<Knot>, secs: f64, grip: Pose, phase| {
            let n = (secs / KNOT_SECS).round().max(1.0) as usize;
            knots.extend(std::iter::repeat_n(Knot { grip, phase }, n));
        };
        hold(&mut knots, st.reaction_secs.max(KNOT_SECS), p0, MotionPhase::Rest);
        let mut r1 = r0;
        if tr.start_snap_fraction > 0.01 {
            r1 = r0.slerp(r_target, tr.start_snap_fraction).normalize();
            let n = (st.snap_secs / KNOT_SECS).round().max(1.0) as usize;
            for k in 1..=n {
                let s = min_jerk(k as f64 / n as f64);
                knots.push(Knot {
                    grip: Pose {
                        position_m: p0.position_m,
                        rotation: r0.slerp(r1, s).normalize(),
                    },
                    phase: MotionPhase::Snap,
                });
            }
        }
        // Via points of the grip (the aim error e0 shifts everything near the vial).
        let aim = Normal::new(0.0, tr.aim_error_m.max(1e-9)).expect("finite");
        let e0 = DVec3::new(aim.sample(rng), aim.sample(rng), 0.0);
        let centre = scene.opening_centre_m();
        let depth = scene.task.insertion_depth_m + st.extra_depth_m;
        let grip_at = |tip: DVec3| scene.grip_for_tip(tip, r_target, &grasp).position_m;
        let hover = grip_at(centre + DVec3::new(0.0, 0.0, st.hover_above_rim_m) + e0);
        let rim = grip_at(centre + DVec3::new(0.0, 0.0, 0.003) + e0);
        let bottom = grip_at(centre - DVec3::new(0.0, 0.0, depth) + e0);
        let v_transport = tr.haste * self.linear_limit_mps;
        let near_vial_scale = tr.haste.powf(st.near_vial_haste_coupling);
        let v_approach = st.approach_speed_mps * near_vial_scale;
        let v_insert = st.insertion_speed_mps * near_vial_scale;
        let accel = st.hand_accel_mps2 * tr.haste;
        // The geometric path, ~0.5 mm apart, with a blend of the corner at the hover point.
        let a_dir = (hover - p0.position_m).normalize_or_zero();
        let b_dir = (rim - hover).normalize_or_zero();
        let r = st
            .blend_radius_m
            .min(0.4 * p0.position_m.distance(hover))
            .min(0.4 * hover.distance(rim));
        let q0 = hover - a_dir * r;
        let q1 = hover + b_dir * r;
        let mut path: Vec<PathPoint> = Vec::new();
        add_point(&mut path, p0.position_m, v_transport, MotionPhase::Transport);
        add_line(&mut path, p0.position_m, q0, v_transport, MotionPhase::Transport);
        let transport_end_arc = path.last().map_or(0.0, |p| p.arc_m);
        let nb = ((2.0 * r / 0.0005).ceil() as usize).max(2);
        for k in 1..=nb {
            let u = k as f64 / nb as f64;
            let p = q0 * (1.0 - u) * (1.0 - u) + hover * 2.0 * u * (1.0 - u) + q1 * u * u;
            add_point(&mut path, p, v_approach, MotionPhase::Approach);
        }
        add_line(&mut path, q1, rim, v_approach, MotionPhase::Approach);
        add_line(&mut path, rim, bottom, v_insert, MotionPhase::Insertion);
        let n = path.len();
        let v = speed_profile(&path, accel);
        // Rotation over the transport: start (after the snap) to upright, plus the excursion.
        let excursion_rad = tr.rotation_excursion_deg.to_radians();
        let axis = match st.excursion_axis.as_str() {
            "x" => DVec3::X,
            "y" => DVec3::Y,
            _ => DVec3::Z,
        };
        let rotation_at = |arc: f64| {
            let f = (arc / transport_end_arc.max(1e-9)).clamp(0.0, 1.0);
            let base = r1
                .slerp(r_target, min_jerk(f) * (1.0 - st.rotation_lag_fraction))
                .normalize();
            (DQuat::from_axis_angle(axis, excursion_rad * (std::f64::consts::PI * f).sin()) * base)
                .normalize()
        };
        // Time along the path, then resample at the knot step.
        let times = path_times(&path, &v);
        let t_offset = knots.len() as f64 * KNOT_SECS;
        let total = times[n - 1];
        let mut j = 0usize;
        let steps = (total / KNOT_SECS).ceil() as usize;
        let mut approach_t = None;
        for k in 1..=steps {
            let t = (k as f64 * KNOT_SECS).min(total);
            while j + 2 < n && times[j + 1] < t {
                j += 1;
            }
            let u = ((t - times[j]) / (times[j + 1] - times[j]).max(1e-12)).clamp(0.0, 1.0);
            let pos = path[j].position_m.lerp(path[j + 1].position_m, u);
            let arc = path[j].arc_m + u * (path[j + 1].arc_m - path[j].arc_m);
            let phase = path[j + 1].phase;
            if phase == MotionPhase::Approach && approach_t.is_none() {
                approach_t = Some(t_offset + t);
            }
            // Near the vial the rest of the rotation is servoed away like the aim error.
            let rotation = match approach_t {
                Some(t_a) => {
                    let remaining =
                        st.rotation_lag_fraction * (-(t_offset + t - t_a) / tr.correction_secs).exp();
                    r1.slerp(r_target, 1.0 - remaining).normalize()
                }
                None => rotation_at(arc),
            };
            knots.push(Knot {
                grip: Pose {
                    position_m: pos,
                    rotation,
                },
                phase,
            });
        }
        let end = knots.last().map_or(p0, |k| k.grip);
        hold(&mut knots, st.hold_secs.max(KNOT_SECS), end, MotionPhase::Hold);
        // Visual servoing of the aim error from the hover point on.
        let correction = approach_t.map(|t0| LateralCorrection {
            t0,
            tau: tr.correction_secs,
            omega: st.correction_overshoot * std::f64::consts::PI / tr.correction_secs,
            e0,
            e_final: DVec3::new(aim.sample(rng), aim.sample(rng), 0.0) * 0.08,
        });
        let tremor = tremor(&tr, rng);
        HandMotion {
            scene: scene.clone(),
            grasp,
            knots,
            correction,
            tremor,
            opening_m: 0.008,
            injection: None,
            traits: tr,
            start: *start,
        }
    }
}

/// Tremor: three sinusoids per demonstration, 6-11 Hz, random directions (translation,
/// rotation, frequency, phase).
fn tremor(tr: &Traits, rng: &mut impl Rng) -> Vec<(DVec3, DVec3, f64, f64)> {
    (0..3)
        .map(|_| {
            let dir = |rng: &mut dyn rand::RngCore| {
                DVec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                )
                .normalize_or_zero()
            };
            (
                dir(rng) * tr.tremor_m / 3f64.sqrt(),
                dir(rng) * tr.tremor_deg.to_radians() / 3f64.sqrt(),
                rng.random_range(6.0..11.0),
                rng.random_range(0.0..std::f64::consts::TAU),
            )
        })
        .collect()
}

/// Speed along the path: accelerate from rest at `accel`, respect each point's cap, and
/// brake to stop at the last point.
fn speed_profile(path: &[PathPoint], accel: f64) -> Vec<f64> {
    let n = path.len();
    let mut v = vec![0.0_f64; n];
    for i in 1..n {
        let ds = path[i].arc_m - path[i - 1].arc_m;
        v[i] = path[i]
            .cap_mps
            .min((v[i - 1] * v[i - 1] + 2.0 * accel * ds).sqrt());
    }
    v[n - 1] = 0.0;
    for i in (0..n - 1).rev() {
        let ds = path[i + 1].arc_m - path[i].arc_m;
        v[i] = v[i].min((v[i + 1] * v[i + 1] + 2.0 * accel * ds).sqrt());
    }
    v
}

/// The time at each path point for the speeds `v` (trapezoidal in arc length).
fn path_times(path: &[PathPoint], v: &[f64]) -> Vec<f64> {
    let mut times = vec![0.0_f64; path.len()];
    for i in 1..path.len() {
        let ds = path[i].arc_m - path[i - 1].arc_m;
        times[i] = times[i - 1] + 2.0 * ds / (v[i] + v[i - 1]).max(1e-6);
    }
    times
}

/// A point of the geometric path with its arc length and speed cap.
#[derive(Debug, Clone, Copy)]
struct PathPoint {
    position_m: DVec3,
    arc_m: f64,
    cap_mps: f64,
    phase: MotionPhase,
}

fn add_point(path: &mut Vec<PathPoint>, p: DVec3, cap_mps: f64, phase: MotionPhase) {
    let arc_m = path.last().map_or(0.0, |l| l.arc_m + l.position_m.distance(p));
    path.push(PathPoint {
        position_m: p,
        arc_m,
        cap_mps,
        phase,
    });
}

/// Points every ~0.5 mm from `a` (excluded) to `b`.
fn add_line(path: &mut Vec<PathPoint>, a: DVec3, b: DVec3, cap_mps: f64, phase: MotionPhase) {
    let n = ((a.distance(b) / 0.0005).ceil() as usize).max(1);
    for k in 1..=n {
        add_point(path, a.lerp(b, k as f64 / n as f64), cap_mps, phase);
    }
}
