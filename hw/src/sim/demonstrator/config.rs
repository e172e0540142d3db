//! A participant's configuration: their habits (traits), their style, how they adapt; the
//! participants shipped with the app.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::config::{parse_toml, read_config_file};
use crate::error::{HwError, HwResult};

use super::habits::InjectedHabits;

/// The participants shipped with the app (`assets/participants/*.toml`).
pub const SHIPPED_PARTICIPANTS: [(&str, &str); 4] = [
    (
        "assets/participants/p1_hasty.toml",
        include_str!("../../../../assets/participants/p1_hasty.toml"),
    ),
    (
        "assets/participants/p2_careful.toml",
        include_str!("../../../../assets/participants/p2_careful.toml"),
    ),
    (
        "assets/participants/p3_wrist.toml",
        include_str!("../../../../assets/participants/p3_wrist.toml"),
    ),
    (
        "assets/participants/p4_shaky.toml",
        include_str!("../../../../assets/participants/p4_shaky.toml"),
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
    pub(super) fn fields(&self) -> [f64; 7] {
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

    pub(super) fn from_fields(f: [f64; 7]) -> Self {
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

    pub(super) fn validate(&self, section: &str, origin: &str) -> HwResult<()> {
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
    /// Habits that make part of some demonstrations infeasible in space or time, or pauses
    /// (`[injected_habits]`; none when absent). See `habits.rs`.
    #[serde(default, skip_serializing_if = "InjectedHabits::is_none")]
    pub injected_habits: InjectedHabits,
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

    /// The TOML text of shipped participant `i` (tests build variations of it).
    pub fn shipped_text(i: usize) -> &'static str {
        SHIPPED_PARTICIPANTS[i].1
    }

    /// The participants in `paths`, or the shipped ones when there are none.
    pub fn load_or_shipped(paths: &[std::path::PathBuf]) -> HwResult<Vec<Self>> {
        if paths.is_empty() {
            Ok(Self::shipped())
        } else {
            paths.iter().map(|p| Self::load(p)).collect()
        }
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
        self.injected_habits.validate(origin)?;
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
