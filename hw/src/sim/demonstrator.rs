//! Synthetic demonstrators: a participant is a set of motion habits (traits) and a rule for
//! changing them after seeing the feasibility of a demonstration.
//!
//! **The model.** A person inserts the pipette as the paper describes: from the randomised
//! start pose they (optionally) snap the pipette upright (`start_snap_fraction` of the start
//! rotation in `style.snap_secs`), then move the grip along one smooth path: straight towards a
//! hover point above the vial, blended without stopping into the vertical descent through the
//! rim to the insertion depth. The speed along the path follows the hand's acceleration and is
//! capped at `haste` times the robot's TCP speed limit during the transport and at the
//! (haste-scaled) approach and insertion speeds near the vial. The rotation turns upright over
//! the transport (all but `style.rotation_lag_fraction`, which they servo away near the vial)
//! with a wrist excursion of `rotation_excursion_deg` on the way. The hover point
//! carries an aim error (`aim_error_m`), which they servo away on the way down with time
//! constant `correction_secs` (short = abrupt; `style.correction_overshoot` makes it overshoot). Physiological tremor (6–11 Hz) is added on top.
//! Every demonstration draws its actual traits around the current ones (`variability`).
//!
//! What the robot cannot follow, and so what the feasibility can flag: speeds above the TCP
//! limits (haste, abrupt corrections, the start snap: a person turns the wrist far faster
//! than 0.6 rad/s), and rotations beyond the bench's angle limits (excursions).
//!
//! **Adaptation** (only with feedback). After a demonstration the person is shown w_t along
//! the path. They attribute the low-feasibility steps to what they were doing then (the phase
//! of the motion) and, where the view says which axes failed, to translation or rotation.
//! Each trait moves towards the participant's `best` value by
//! `learning_rate * min(1, infeasibility / infeasibility_scale)` of the remaining distance,
//! where infeasibility = mean(1 - w) over the steps of its phase. **Without feedback** nothing
//! tells them what the robot cannot do: they drift back to their habits by
//! `habit_return_per_demo` of the distance per demonstration (this is what makes an order
//! with feedback first still show the effect, and is an assumption of this model).

use std::path::Path;

use glam::{DQuat, DVec3};
use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::config::{BenchConfig, parse_toml, read_config_file};
use crate::error::{HwError, HwResult};
use crate::pose::Pose;
use crate::sim::mocap::MotionSource;
use crate::task::{GraspOffset, TaskScene, TaskStart};

/// The participants shipped with the app (`assets/participants/*.toml`).
pub const SHIPPED_PARTICIPANTS: [(&str, &str); 4] = [
    (
        "assets/participants/p1_hasty.toml",
        include_str!("../../../assets/participants/p1_hasty.toml"),
    ),
    (
        "assets/participants/p2_careful.toml",
        include_str!("../../../assets/participants/p2_careful.toml"),
    ),
    (
        "assets/participants/p3_wrist.toml",
        include_str!("../../../assets/participants/p3_wrist.toml"),
    ),
    (
        "assets/participants/p4_shaky.toml",
        include_str!("../../../assets/participants/p4_shaky.toml"),
    ),
];

/// The habits that decide how feasible a demonstration is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Traits {
    /// Peak transport speed as a multiple of the robot's TCP speed limits.
    pub haste: f64,
    /// Tremor amplitude of the hand position, metres.
    pub tremor_m: f64,
    /// Tremor amplitude of the wrist rotation, degrees.
    pub tremor_deg: f64,
    /// Lateral aim error at the hover point (standard deviation per axis), metres.
    pub aim_error_m: f64,
    /// Time constant of the aim correction near the vial, seconds (short = abrupt).
    pub correction_secs: f64,
    /// Wrist overshoot during the transport, degrees about `style.excursion_axis`.
    pub rotation_excursion_deg: f64,
    /// Fraction of the start-orientation error removed abruptly (in `style.snap_secs`) before
    /// moving; 0 = the rotation is blended into the transport.
    pub start_snap_fraction: f64,
}

impl Traits {
    fn fields(&self) -> [f64; 7] {
        [
            self.haste,
            self.tremor_m,
            self.tremor_deg,
            self.aim_error_m,
            self.correction_secs,
            self.rotation_excursion_deg,
            self.start_snap_fraction,
        ]
    }

    fn from_fields(f: [f64; 7]) -> Self {
        Self {
            haste: f[0],
            tremor_m: f[1],
            tremor_deg: f[2],
            aim_error_m: f[3],
            correction_secs: f[4],
            rotation_excursion_deg: f[5],
            start_snap_fraction: f[6],
        }
    }

    const NAMES: [&'static str; 7] = [
        "haste",
        "tremor_m",
        "tremor_deg",
        "aim_error_m",
        "correction_secs",
        "rotation_excursion_deg",
        "start_snap_fraction",
    ];

    fn validate(&self, section: &str, origin: &str) -> HwResult<()> {
        for (name, v) in Self::NAMES.iter().zip(self.fields()) {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(
                    origin,
                    &format!("{section}.{name}"),
                    format!("must be zero or positive, got {v}"),
                ));
            }
        }
        if self.haste <= 0.0 {
            return Err(bad(
                origin,
                &format!("{section}.haste"),
                "must be positive".into(),
            ));
        }
        if self.correction_secs < 0.02 {
            return Err(bad(
                origin,
                &format!("{section}.correction_secs"),
                "must be at least 0.02 s".into(),
            ));
        }
        if self.start_snap_fraction > 1.0 {
            return Err(bad(
                origin,
                &format!("{section}.start_snap_fraction"),
                "must be in [0, 1]".into(),
            ));
        }
        Ok(())
    }
}

/// Parts of the motion that do not adapt.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Style {
    /// Rest before moving, seconds.
    pub reaction_secs: f64,
    /// Duration of the start snap, seconds.
    pub snap_secs: f64,
    /// Height of the hover point (tip above the rim), metres.
    pub hover_above_rim_m: f64,
    /// Descent speed from the hover point to the rim, m/s.
    pub approach_speed_mps: f64,
    /// Insertion speed below the rim, m/s.
    pub insertion_speed_mps: f64,
    /// How far past the required depth they insert, metres.
    pub extra_depth_m: f64,
    /// Rest at the end, seconds.
    pub hold_secs: f64,
    /// Acceleration of the hand along its path (scaled by haste), m/s².
    pub hand_accel_mps2: f64,
    /// Radius of the blend from the transport into the descent at the hover point, metres.
    pub blend_radius_m: f64,
    /// Fraction of the start rotation still to correct at the hover point; servoed away on the
    /// way down with the time constant of the aim correction.
    pub rotation_lag_fraction: f64,
    /// Oscillation of the aim correction, in half-turns per time constant (0: none).
    pub correction_overshoot: f64,
    /// Axis of the wrist excursion: "x", "y" or "z".
    pub excursion_axis: String,
    /// Fraction of the start yaw (rz) they keep when aligning the pipette.
    pub yaw_keep_fraction: f64,
    /// How much haste carries into the speeds near the vial: the approach and insertion speeds
    /// are scaled by `haste^coupling`. 1 (the default): a hasty demonstrator is hasty near the
    /// vial too, so feedback that calms them also slows the approach (and gives more rows
    /// there); 0: the speeds near the vial are the style's whatever the haste (the experiment
    /// that separates the two effects of feedback).
    #[serde(default = "full_coupling")]
    pub near_vial_haste_coupling: f64,
}

fn full_coupling() -> f64 {
    1.0
}

/// How the participant learns from feedback.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Adaptation {
    /// Largest fraction of the distance to `best` closed after one demonstration.
    pub learning_rate: f64,
    /// Infeasibility (mean 1 - w of a phase) at which the full learning rate applies.
    pub infeasibility_scale: f64,
    /// Without feedback: fraction of the distance back to the habits per demonstration.
    pub habit_return_per_demo: f64,
}

/// A participant as stored in TOML.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticipantConfig {
    /// Short name ("P1").
    pub name: String,
    /// What kind of demonstrator this is.
    pub description: String,
    /// Relative standard deviation of each trait from one demonstration to the next.
    pub variability: f64,
    /// Habits without feedback.
    pub habits: Traits,
    /// The best they reach with feedback.
    pub best: Traits,
    /// Learning rule.
    pub adaptation: Adaptation,
    /// Motion style.
    pub style: Style,
}

fn bad(origin: &str, field: &str, reason: String) -> HwError {
    HwError::InvalidConfig {
        field: format!("{origin}: {field}"),
        reason,
    }
}

impl ParticipantConfig {
    /// Parse and validate; `origin` names the source in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> HwResult<Self> {
        let cfg: Self = parse_toml(text, origin)?;
        cfg.validate(origin)?;
        Ok(cfg)
    }

    /// Read a participant file.
    pub fn load(path: &Path) -> HwResult<Self> {
        Self::from_toml_str(&read_config_file(path)?, &path.display().to_string())
    }

    /// The four shipped participants.
    pub fn shipped() -> Vec<Self> {
        SHIPPED_PARTICIPANTS
            .iter()
            .map(|(origin, text)| {
                Self::from_toml_str(text, origin).expect("shipped participant files are valid (tested)")
            })
            .collect()
    }

    fn validate(&self, origin: &str) -> HwResult<()> {
        if self.name.trim().is_empty() {
            return Err(bad(origin, "name", "must not be empty".into()));
        }
        self.habits.validate("habits", origin)?;
        self.best.validate("best", origin)?;
        if !(self.variability.is_finite() && (0.0..1.0).contains(&self.variability)) {
            return Err(bad(origin, "variability", "must be in [0, 1)".into()));
        }
        let a = &self.adaptation;
        for (name, v) in [
            ("adaptation.learning_rate", a.learning_rate),
            ("adaptation.habit_return_per_demo", a.habit_return_per_demo),
        ] {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return Err(bad(origin, name, format!("must be in [0, 1], got {v}")));
            }
        }
        if !(a.infeasibility_scale.is_finite() && a.infeasibility_scale > 0.0) {
            return Err(bad(
                origin,
                "adaptation.infeasibility_scale",
                "must be positive".into(),
            ));
        }
        let s = &self.style;
        for (name, v) in [
            ("style.reaction_secs", s.reaction_secs),
            ("style.snap_secs", s.snap_secs),
            ("style.hover_above_rim_m", s.hover_above_rim_m),
            ("style.extra_depth_m", s.extra_depth_m),
            ("style.hold_secs", s.hold_secs),
            ("style.correction_overshoot", s.correction_overshoot),
            ("style.yaw_keep_fraction", s.yaw_keep_fraction),
            ("style.rotation_lag_fraction", s.rotation_lag_fraction),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(origin, name, format!("must be zero or positive, got {v}")));
            }
        }
        for (name, v) in [
            ("style.approach_speed_mps", s.approach_speed_mps),
            ("style.insertion_speed_mps", s.insertion_speed_mps),
            ("style.snap_secs", s.snap_secs),
            ("style.hand_accel_mps2", s.hand_accel_mps2),
            ("style.blend_radius_m", s.blend_radius_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(origin, name, format!("must be positive, got {v}")));
            }
        }
        if !(s.near_vial_haste_coupling.is_finite() && (0.0..=1.0).contains(&s.near_vial_haste_coupling)) {
            return Err(bad(
                origin,
                "style.near_vial_haste_coupling",
                format!("must be in [0, 1], got {}", s.near_vial_haste_coupling),
            ));
        }
        if !["x", "y", "z"].contains(&s.excursion_axis.as_str()) {
            return Err(bad(
                origin,
                "style.excursion_axis",
                format!("must be x, y or z, got `{}`", s.excursion_axis),
            ));
        }
        Ok(())
    }
}

/// What a person was doing at a moment of a demonstration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionPhase {
    /// Waiting at the start.
    Rest,
    /// Snapping the pipette upright.
    Snap,
    /// Carrying it to the vial.
    Transport,
    /// Descending to the rim, correcting the aim.
    Approach,
    /// Inserting.
    Insertion,
    /// Holding still at the end.
    Hold,
}

/// One sample of the planned (tremor-free) grip motion.
#[derive(Debug, Clone, Copy)]
struct Knot {
    grip: Pose,
    phase: MotionPhase,
}

/// Visual servoing of the aim error near the vial: from `t0` on, the lateral offset goes
/// from `e0` to `e_final` with time constant `tau` (a proportional correction, gain 1/tau),
/// oscillating when `omega` > 0 (overshooting corrections).
#[derive(Debug, Clone, Copy)]
struct LateralCorrection {
    t0: f64,
    tau: f64,
    omega: f64,
    e0: DVec3,
    e_final: DVec3,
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
const KNOT_SECS: f64 = 0.002;

/// One demonstration's hand motion as a continuous function of time.
#[derive(Debug, Clone)]
pub struct HandMotion {
    scene: TaskScene,
    grasp: GraspOffset,
    knots: Vec<Knot>,
    correction: Option<LateralCorrection>,
    tremor: Vec<(DVec3, DVec3, f64, f64)>,
    opening_m: f64,
    /// The traits this demonstration was made with.
    pub traits: Traits,
    /// Where it started.
    pub start: TaskStart,
}

fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

impl HandMotion {
    fn knot_index(&self, t_secs: f64) -> (usize, f64) {
        let x = (t_secs / KNOT_SECS).max(0.0);
        let i = (x.floor() as usize).min(self.knots.len().saturating_sub(1));
        (i, (x - i as f64).clamp(0.0, 1.0))
    }

    /// The phase at time `t_secs`.
    pub fn phase_at(&self, t_secs: f64) -> MotionPhase {
        let (i, _) = self.knot_index(t_secs);
        self.knots.get(i).map_or(MotionPhase::Hold, |k| k.phase)
    }

    /// The grip pose without tremor.
    fn grip(&self, t: f64) -> Pose {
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
        self.knots.len().saturating_sub(1) as f64 * KNOT_SECS
    }

    fn sample(&self, t_secs: f64) -> (Pose, Pose, f64) {
        let mut grip = self.grip(t_secs);
        for (amp_pos, amp_rot, freq, phase) in &self.tremor {
            let s = (std::f64::consts::TAU * freq * t_secs + phase).sin();
            grip.position_m += *amp_pos * s;
            grip.rotation = (DQuat::from_scaled_axis(*amp_rot * s) * grip.rotation).normalize();
        }
        let pipette = self.scene.pipette_pose(&grip, &self.grasp);
        (grip, pipette, self.opening_m)
    }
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

/// A synthetic participant with their current traits.
#[derive(Debug, Clone)]
pub struct Participant {
    /// Their configuration.
    pub config: ParticipantConfig,
    current: Traits,
    linear_limit_mps: f64,
}

impl Participant {
    /// A participant at the bench `bench` (they were told its speed limit).
    pub fn new(config: ParticipantConfig, bench: &BenchConfig) -> Self {
        Self {
            current: config.habits,
            config,
            linear_limit_mps: bench.arm.tcp_speed_limit_mps,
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
    pub fn demonstrate(&self, scene: &TaskScene, start: &TaskStart, rng: &mut impl Rng) -> HandMotion {
        let cfg = &self.config;
        let st = &cfg.style;
        // This demonstration's traits: the current ones, varied.
        let vary = Normal::new(0.0, cfg.variability).expect("validated variability");
        let f = self
            .current
            .fields()
            .map(|v| (v * (1.0 + vary.sample(rng))).max(0.0));
        let mut tr = Traits::from_fields(f);
        tr.haste = tr.haste.max(0.05);
        tr.correction_secs = tr.correction_secs.max(0.02);
        tr.start_snap_fraction = tr.start_snap_fraction.min(1.0);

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
        // Speed along the path: accelerate from rest, respect the caps, stop at the bottom.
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
        let mut times = vec![0.0_f64; n];
        for i in 1..n {
            let ds = path[i].arc_m - path[i - 1].arc_m;
            times[i] = times[i - 1] + 2.0 * ds / (v[i] + v[i - 1]).max(1e-6);
        }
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
        // Tremor: three sinusoids per demonstration, 6-11 Hz, random directions.
        let tremor = (0..3)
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
            .collect();
        HandMotion {
            scene: scene.clone(),
            grasp,
            knots,
            correction,
            tremor,
            opening_m: 0.008,
            traits: tr,
            start: *start,
        }
    }

    /// Learn from the feasibility shown after a demonstration: `step_times_secs[k]` is the
    /// time of step k, `w[k]` its feasibility and `residual[k]` the per-axis residual
    /// (translation 0..3, rotation 3..6) the view shows.
    pub fn see_feedback(
        &mut self,
        motion: &HandMotion,
        step_times_secs: &[f64],
        w: &[f64],
        residual: &[[f64; 6]],
    ) {
        let mut sum = [0.0_f64; 6];
        let mut count = [0usize; 6];
        let mut rot_share = [0.0_f64; 6];
        let index = |p: MotionPhase| match p {
            MotionPhase::Rest => 0,
            MotionPhase::Snap => 1,
            MotionPhase::Transport => 2,
            MotionPhase::Approach => 3,
            MotionPhase::Insertion => 4,
            MotionPhase::Hold => 5,
        };
        for (k, (&t, &wk)) in step_times_secs.iter().zip(w).enumerate() {
            if !wk.is_finite() {
                continue;
            }
            let i = index(motion.phase_at(t));
            sum[i] += 1.0 - wk;
            count[i] += 1;
            if let Some(r) = residual.get(k) {
                let lin: f64 = r[..3].iter().sum();
                let rot: f64 = r[3..].iter().sum();
                if lin + rot > 0.0 {
                    rot_share[i] += (1.0 - wk) * rot / (lin + rot);
                }
            }
        }
        let a = self.config.adaptation;
        let infeasibility = |i: usize| {
            if count[i] > 0 {
                sum[i] / count[i] as f64
            } else {
                0.0
            }
        };
        let rate = |u: f64| a.learning_rate * (u / a.infeasibility_scale).min(1.0);
        let share = |i: usize| if sum[i] > 0.0 { rot_share[i] / sum[i] } else { 0.5 };
        let overall =
            (0..6).map(|i| sum[i]).sum::<f64>() / (0..6).map(|i| count[i]).sum::<usize>().max(1) as f64;
        let cur = self.current.fields();
        let best = self.config.best.fields();
        // Per trait: how much of the learning rate applies.
        let transport = infeasibility(2);
        let rot = share(2);
        let near_vial = infeasibility(3).max(infeasibility(4));
        let step = [
            rate(transport) * (1.0 - 0.5 * rot),
            rate(overall) * 0.5,
            rate(overall) * 0.5,
            rate(near_vial),
            rate(near_vial),
            rate(transport) * rot,
            rate(infeasibility(1).max(infeasibility(0))),
        ];
        let next: [f64; 7] =
            std::array::from_fn(|k| best[k] + (cur[k] - best[k]) * (1.0 - step[k].clamp(0.0, 1.0)));
        self.current = Traits::from_fields(next);
    }

    /// A demonstration without feedback: drift back towards the habits.
    pub fn no_feedback(&mut self) {
        let r = self.config.adaptation.habit_return_per_demo;
        let cur = self.current.fields();
        let habits = self.config.habits.fields();
        self.current = Traits::from_fields(std::array::from_fn(|k| cur[k] + (habits[k] - cur[k]) * r));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn shipped_participants_parse_and_differ() {
        let ps = ParticipantConfig::shipped();
        assert_eq!(ps.len(), 4);
        for (i, a) in ps.iter().enumerate() {
            for b in &ps[i + 1..] {
                assert_ne!(a.habits, b.habits, "{} and {}", a.name, b.name);
            }
        }
    }

    #[test]
    fn fresh_participants_parse_and_differ_from_the_shipped_ones() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/participants/fresh");
        let mut fresh = Vec::new();
        for entry in std::fs::read_dir(&dir).expect("assets/participants/fresh") {
            let path = entry.expect("entry").path();
            if path.extension().is_some_and(|e| e == "toml") {
                fresh.push(ParticipantConfig::load(&path).expect("valid"));
            }
        }
        assert!(fresh.len() >= 3, "{}", fresh.len());
        for f in &fresh {
            for s in ParticipantConfig::shipped() {
                assert_ne!(f.habits, s.habits, "{} copies {}", f.name, s.name);
            }
        }
    }

    #[test]
    fn near_vial_speed_follows_haste_only_as_far_as_coupled() {
        let bench = BenchConfig::default_sim();
        let scene = TaskScene::new(&bench);
        // Time spent in the approach at full haste and at half of it.
        let approach_secs = |coupling: f64, haste: f64| {
            let mut cfg = ParticipantConfig::shipped().remove(1);
            cfg.style.near_vial_haste_coupling = coupling;
            cfg.variability = 0.0;
            let mut p = Participant::new(cfg, &bench);
            let mut traits = p.current();
            traits.haste = haste;
            p.restore(traits).expect("traits");
            let mut rng = rand::rngs::StdRng::seed_from_u64(5);
            let start = scene.random_demonstration_start(&mut rng);
            let m = p.demonstrate(&scene, &start, &mut rng);
            let n = (m.duration_secs() / 0.005) as usize;
            (0..n)
                .filter(|&k| m.phase_at(k as f64 * 0.005) == MotionPhase::Approach)
                .count() as f64
                * 0.005
        };
        let coupled = approach_secs(1.0, 0.5) / approach_secs(1.0, 1.0);
        let decoupled = approach_secs(0.0, 0.5) / approach_secs(0.0, 1.0);
        assert!(coupled > 1.6, "half the haste, {coupled} times the approach time");
        assert!((decoupled - 1.0).abs() < 0.15, "decoupled: {decoupled}");
    }

    #[test]
    fn bad_participant_file_names_the_field() {
        let text = SHIPPED_PARTICIPANTS[0].1.replacen("haste = ", "haste = -", 1);
        let err = ParticipantConfig::from_toml_str(&text, "p.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("p.toml") && err.contains("habits.haste"), "{err}");
    }

    #[test]
    fn demonstration_reaches_into_the_vial_and_adaptation_needs_feedback() {
        let bench = BenchConfig::default_sim();
        let scene = TaskScene::new(&bench);
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        for cfg in ParticipantConfig::shipped() {
            let mut p = Participant::new(cfg, &bench);
            let start = scene.random_demonstration_start(&mut rng);
            let m = p.demonstrate(&scene, &start, &mut rng);
            let (_, tip, _) = m.sample(m.duration_secs());
            let c = scene.opening_centre_m();
            assert!(
                tip.position_m.z < c.z - scene.task.insertion_depth_m,
                "{}: {tip:?}",
                p.config.name
            );
            let before = p.current();
            p.no_feedback();
            assert_eq!(p.current(), before, "no feedback, no change from the habits");
            let times: Vec<f64> = (0..40).map(|k| k as f64 * 0.1).collect();
            let low = vec![0.1; 40];
            let res = vec![[0.01; 6]; 40];
            p.see_feedback(&m, &times, &low, &res);
            assert!(p.current().haste <= before.haste, "{}", p.config.name);
            let high = vec![1.0; 40];
            let after = p.current();
            p.see_feedback(&m, &times, &high, &res);
            assert_eq!(p.current(), after, "feasible feedback leaves the traits");
        }
    }
}
