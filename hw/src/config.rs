//! Bench parameters, loaded from TOML (`assets/sim_bench.toml` is the default) and validated.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{HwError, HwResult};

/// The default simulated bench shipped with the app.
pub const DEFAULT_BENCH_TOML: &str = include_str!("../../assets/sim_bench.toml");

/// Every parameter of the bench.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BenchConfig {
    /// The arm and its controller.
    pub arm: ArmConfig,
    /// Workspace box and rotation limits.
    pub workspace: WorkspaceConfig,
    /// The random-motion generator used to collect dynamics data.
    pub random_motion: RandomMotionConfig,
    /// The task scene (vial and pipette).
    pub scene: SceneConfig,
    /// The pipette-insertion task: start area, success criteria, episode length.
    pub task: TaskConfig,
    /// The motion-capture system and how demonstrations are resampled from it.
    pub mocap: MocapConfig,
    /// Which arm the bench drives: the built-in simulator (default) or a UR5e over RTDE.
    #[serde(default)]
    pub robot: RobotConfig,
    /// The robot's gripper (`[gripper]`; `enabled = false` on the simulated bench).
    #[serde(default)]
    pub gripper: crate::gripper::GripperConfig,
    /// The interface's finger encoder (`[encoder]`; `enabled = false` on the simulated bench).
    #[serde(default)]
    pub encoder: crate::encoder::EncoderConfig,
}

/// The motion-capture system that records demonstrations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TrackerKind {
    /// The built-in simulated motion capture.
    #[default]
    Simulated,
    /// OptiTrack Motive over NatNet.
    Natnet,
}

/// Which arm the bench drives (`[robot]` of the bench TOML).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// `simulated` or `ur5e`.
    #[serde(default)]
    pub kind: RobotKind,
    /// The UR5e's controller (used when `kind = "ur5e"`).
    #[serde(default)]
    pub ur5e: crate::ur::Ur5eConfig,
}

/// The arm of the bench.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RobotKind {
    /// The built-in simulated UR5e.
    #[default]
    Simulated,
    /// A UR5e (or its digital twin) over RTDE.
    Ur5e,
}

/// The pipette-insertion task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskConfig {
    /// Centre of the start area (TCP / interface position) in the workspace frame, metres.
    pub start_area_centre_m: [f64; 3],
    /// Start positions are drawn uniformly within ± this of the centre on each axis, metres.
    pub start_position_jitter_m: f64,
    /// Start orientations are drawn uniformly within ± this about each fixed axis, degrees.
    pub start_rotation_jitter_deg: f64,
    /// Demonstrations start from the start area widened by this factor (diverse starts).
    pub demonstration_start_spread: f64,
    /// Radius of the pipette tip, metres: the tip must pass the opening by this clearance.
    pub tip_radius_m: f64,
    /// Depth below the rim the tip must reach for a success, metres.
    pub insertion_depth_m: f64,
    /// Largest tilt of the pipette axis from vertical at the success depth, degrees.
    pub max_tilt_deg: f64,
    /// Control steps a policy rollout may take.
    pub episode_steps: usize,
    /// The grip position along the pipette varies per episode by ± this, metres.
    pub grasp_offset_along_axis_m: f64,
    /// The pipette sits in the gripper tilted by up to ± this about x and y, degrees.
    pub grasp_tilt_deg: f64,
}

/// The motion-capture system (OptiTrack on the real bench, simulated here) and the rules for
/// turning its frames into a demonstration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MocapConfig {
    /// Frame rate, Hz.
    pub rate_hz: f64,
    /// Standard deviation of the position noise per axis, metres.
    pub position_noise_m: f64,
    /// Standard deviation of the rotation noise per axis, degrees.
    pub rotation_noise_deg: f64,
    /// Probability per frame and rigid body that a dropout (occlusion) starts.
    pub dropout_start_probability: f64,
    /// Mean length of a dropout, frames (geometric distribution).
    pub dropout_mean_frames: f64,
    /// A control step is interpolated only between tracked frames at most this far apart, seconds.
    pub max_interpolation_gap_secs: f64,
    /// A demonstration with more untracked control steps than this fraction is rejected.
    pub max_invalid_step_fraction: f64,
    /// A demonstration with more lost frames than this fraction is rejected.
    pub max_lost_frame_fraction: f64,
    /// Standard deviation of the interface's finger-opening encoder, metres.
    pub gripper_noise_m: f64,
    /// Which tracker records demonstrations: `simulated` (default) or `natnet` (OptiTrack).
    #[serde(default)]
    pub tracker: TrackerKind,
    /// The OptiTrack NatNet stream of the real bench (`[mocap.natnet]`).
    #[serde(default)]
    pub natnet: crate::natnet::NatNetConfig,
}

/// The pipette-insertion scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneConfig {
    /// Bottom centre of the vial in the workspace frame, metres.
    pub vial_base_m: [f64; 3],
    /// Diameter of the vial opening, metres (the paper: 20 mm).
    pub vial_opening_diameter_m: f64,
    /// Height of the vial, metres.
    pub vial_height_m: f64,
    /// Distance from the grip (TCP) to the pipette tip along the tool axis, metres (195 mm).
    pub pipette_length_m: f64,
}

/// The arm, its kinematics and its dynamic limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmConfig {
    /// Period of the policy loop, seconds.
    pub control_period_secs: f64,
    /// Internal servo period, seconds; must divide the control period.
    pub servo_period_secs: f64,
    /// Delay of a command, in servo steps.
    pub latency_servo_steps: usize,
    /// First-order lag time constant of the TCP twist, seconds.
    pub lag_time_constant_secs: f64,
    /// Limit of the linear TCP speed, m/s.
    pub tcp_speed_limit_mps: f64,
    /// Limit of the angular TCP speed, rad/s.
    pub tcp_angular_speed_limit_radps: f64,
    /// Limit of the linear TCP acceleration, m/s².
    pub tcp_accel_limit_mps2: f64,
    /// Limit of the angular TCP acceleration, rad/s².
    pub tcp_angular_accel_limit_radps2: f64,
    /// Joint speed limits, rad/s.
    pub joint_speed_limit_radps: [f64; 6],
    /// Joint acceleration limits, rad/s².
    pub joint_accel_limit_radps2: [f64; 6],
    /// Damped-least-squares damping (m / rad).
    pub dls_damping: f64,
    /// TCP position in the flange frame, metres.
    pub tcp_in_flange_m: [f64; 3],
    /// Denavit-Hartenberg parameters.
    pub dh: DhConfig,
}

/// Standard Denavit-Hartenberg parameters of a 6-joint arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DhConfig {
    /// Link offsets d, metres.
    pub d_m: [f64; 6],
    /// Link lengths a, metres.
    pub a_m: [f64; 6],
    /// Link twists alpha, radians.
    pub alpha_rad: [f64; 6],
    /// Start configuration for inverse kinematics, radians.
    pub ik_seed_rad: [f64; 6],
}

/// The workspace of the task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorkspaceConfig {
    /// Workspace centre in the robot base frame, metres.
    pub centre_in_base_m: [f64; 3],
    /// Box size along base x, y, z, metres.
    pub size_m: [f64; 3],
    /// Rotation limits about fixed x, y, z, degrees (symmetric).
    pub rotation_limit_deg: [f64; 3],
    /// Margin of the safety layer inside the box, metres.
    pub safety_margin_m: f64,
    /// Margin of the safety layer inside the rotation limits, degrees.
    pub safety_margin_deg: f64,
}

/// Random-motion data collection (the paper's pi_track over random waypoints).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomMotionConfig {
    /// Waypoints per trajectory.
    pub waypoints: usize,
    /// Pose samples (and actions) per trajectory.
    pub samples_per_trajectory: usize,
    /// Waypoints are drawn from the limits shrunk by this fraction.
    pub inset_fraction: f64,
    /// Proportional gain of pi_track.
    pub tracking_gain: f64,
    /// Exploration noise standard deviation as a fraction of the speed limits.
    pub exploration_noise_fraction: f64,
    /// Step-to-step correlation of the exploration noise, in [0, 1).
    pub exploration_noise_correlation: f64,
    /// Range of the random timing scale of a trajectory.
    pub speed_scale_range: [f64; 2],
    /// Share of trajectories that are slow and smooth (the regime of a demonstration near the
    /// vial): minimum-jerk timing on every segment, the timing scale drawn from
    /// `smooth_speed_scale_range`, the exploration noise scaled with it. 0 (the default for
    /// bench files without it) records only the constant-speed trajectories above.
    #[serde(default)]
    pub smooth_fraction: f64,
    /// Range of the timing scale of a smooth trajectory (1: the peak speed of a segment reaches
    /// the speed limits).
    #[serde(default = "default_smooth_speed_scale_range")]
    pub smooth_speed_scale_range: [f64; 2],
}

fn default_smooth_speed_scale_range() -> [f64; 2] {
    [0.1, 1.0]
}

impl BenchConfig {
    /// The default simulated bench (the TOML under `assets/`).
    pub fn default_sim() -> Self {
        Self::from_toml_str(DEFAULT_BENCH_TOML, "assets/sim_bench.toml")
            .expect("the shipped assets/sim_bench.toml is valid (checked by a test)")
    }

    /// Parse and validate TOML; `origin` names the source in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> HwResult<Self> {
        let cfg: Self = parse_toml(text, origin)?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Read, parse and validate a TOML file.
    pub fn load(path: &Path) -> HwResult<Self> {
        Self::from_toml_str(&read_config_file(path)?, &path.display().to_string())
    }

    /// Check every field; the error names the first bad one.
    pub fn validate(&self) -> HwResult<()> {
        self.robot.ur5e.validate()?;
        self.mocap.natnet.validate()?;
        self.gripper.validate()?;
        self.validate_arm()?;
        self.validate_workspace()?;
        self.validate_random_motion()?;
        self.validate_scene_and_task()?;
        self.validate_mocap()
    }

    fn validate_arm(&self) -> HwResult<()> {
        let a = &self.arm;
        positive("arm.control_period_secs", a.control_period_secs)?;
        positive("arm.servo_period_secs", a.servo_period_secs)?;
        let ratio = a.control_period_secs / a.servo_period_secs;
        if (ratio - ratio.round()).abs() > 1e-6 || ratio.round() < 1.0 {
            return Err(invalid(
                "arm.servo_period_secs",
                format!(
                    "must divide arm.control_period_secs ({}), got {}",
                    a.control_period_secs, a.servo_period_secs
                ),
            ));
        }
        if a.latency_servo_steps > 1000 {
            return Err(invalid("arm.latency_servo_steps", "must be at most 1000"));
        }
        non_negative("arm.lag_time_constant_secs", a.lag_time_constant_secs)?;
        positive("arm.tcp_speed_limit_mps", a.tcp_speed_limit_mps)?;
        positive(
            "arm.tcp_angular_speed_limit_radps",
            a.tcp_angular_speed_limit_radps,
        )?;
        positive("arm.tcp_accel_limit_mps2", a.tcp_accel_limit_mps2)?;
        positive(
            "arm.tcp_angular_accel_limit_radps2",
            a.tcp_angular_accel_limit_radps2,
        )?;
        for (i, v) in a.joint_speed_limit_radps.iter().enumerate() {
            positive(&format!("arm.joint_speed_limit_radps[{i}]"), *v)?;
        }
        for (i, v) in a.joint_accel_limit_radps2.iter().enumerate() {
            positive(&format!("arm.joint_accel_limit_radps2[{i}]"), *v)?;
        }
        non_negative("arm.dls_damping", a.dls_damping)?;
        for (i, v) in a.tcp_in_flange_m.iter().enumerate() {
            finite(&format!("arm.tcp_in_flange_m[{i}]"), *v)?;
        }
        for i in 0..6 {
            finite(&format!("arm.dh.d_m[{i}]"), a.dh.d_m[i])?;
            finite(&format!("arm.dh.a_m[{i}]"), a.dh.a_m[i])?;
            finite(&format!("arm.dh.alpha_rad[{i}]"), a.dh.alpha_rad[i])?;
            finite(&format!("arm.dh.ik_seed_rad[{i}]"), a.dh.ik_seed_rad[i])?;
        }
        Ok(())
    }

    fn validate_workspace(&self) -> HwResult<()> {
        let w = &self.workspace;
        for i in 0..3 {
            finite(&format!("workspace.centre_in_base_m[{i}]"), w.centre_in_base_m[i])?;
            positive(&format!("workspace.size_m[{i}]"), w.size_m[i])?;
            let r = w.rotation_limit_deg[i];
            if !(r.is_finite() && r > 0.0 && r < 90.0) {
                return Err(invalid(
                    &format!("workspace.rotation_limit_deg[{i}]"),
                    format!("must be in (0, 90) degrees, got {r}"),
                ));
            }
        }
        non_negative("workspace.safety_margin_m", w.safety_margin_m)?;
        non_negative("workspace.safety_margin_deg", w.safety_margin_deg)?;
        if w.size_m.iter().any(|s| 2.0 * w.safety_margin_m >= *s) {
            return Err(invalid(
                "workspace.safety_margin_m",
                "leaves no room inside the box",
            ));
        }
        if w.rotation_limit_deg.iter().any(|r| w.safety_margin_deg >= *r) {
            return Err(invalid(
                "workspace.safety_margin_deg",
                "leaves no room inside the rotation limits",
            ));
        }
        Ok(())
    }

    fn validate_random_motion(&self) -> HwResult<()> {
        let r = &self.random_motion;
        if r.waypoints < 2 {
            return Err(invalid(
                "random_motion.waypoints",
                format!("must be at least 2, got {}", r.waypoints),
            ));
        }
        if r.samples_per_trajectory < 3 {
            return Err(invalid(
                "random_motion.samples_per_trajectory",
                format!("must be at least 3, got {}", r.samples_per_trajectory),
            ));
        }
        if !(r.inset_fraction.is_finite() && (0.0..0.5).contains(&r.inset_fraction)) {
            return Err(invalid("random_motion.inset_fraction", "must be in [0, 0.5)"));
        }
        positive("random_motion.tracking_gain", r.tracking_gain)?;
        non_negative(
            "random_motion.exploration_noise_fraction",
            r.exploration_noise_fraction,
        )?;
        if !(r.exploration_noise_correlation.is_finite()
            && (0.0..1.0).contains(&r.exploration_noise_correlation))
        {
            return Err(invalid(
                "random_motion.exploration_noise_correlation",
                "must be in [0, 1)",
            ));
        }
        let [lo, hi] = r.speed_scale_range;
        positive("random_motion.speed_scale_range[0]", lo)?;
        if !(hi.is_finite() && hi >= lo) {
            return Err(invalid("random_motion.speed_scale_range", "needs lo <= hi"));
        }
        if !(r.smooth_fraction.is_finite() && (0.0..=1.0).contains(&r.smooth_fraction)) {
            return Err(invalid("random_motion.smooth_fraction", "must be in [0, 1]"));
        }
        let [lo, hi] = r.smooth_speed_scale_range;
        positive("random_motion.smooth_speed_scale_range[0]", lo)?;
        if !(hi.is_finite() && hi >= lo) {
            return Err(invalid(
                "random_motion.smooth_speed_scale_range",
                "needs lo <= hi",
            ));
        }
        Ok(())
    }

    /// The scene and the task together (the tip must fit the vial's opening).
    fn validate_scene_and_task(&self) -> HwResult<()> {
        let sc = &self.scene;
        for i in 0..3 {
            finite(&format!("scene.vial_base_m[{i}]"), sc.vial_base_m[i])?;
        }
        positive("scene.vial_opening_diameter_m", sc.vial_opening_diameter_m)?;
        positive("scene.vial_height_m", sc.vial_height_m)?;
        positive("scene.pipette_length_m", sc.pipette_length_m)?;
        let t = &self.task;
        for i in 0..3 {
            finite(
                &format!("task.start_area_centre_m[{i}]"),
                t.start_area_centre_m[i],
            )?;
        }
        non_negative("task.start_position_jitter_m", t.start_position_jitter_m)?;
        non_negative("task.start_rotation_jitter_deg", t.start_rotation_jitter_deg)?;
        if !(t.demonstration_start_spread.is_finite() && t.demonstration_start_spread >= 1.0) {
            return Err(invalid("task.demonstration_start_spread", "must be at least 1"));
        }
        if t.start_rotation_jitter_deg * t.demonstration_start_spread
            >= self
                .workspace
                .rotation_limit_deg
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min)
        {
            return Err(invalid(
                "task.demonstration_start_spread",
                "puts demonstration starts outside the rotation limits",
            ));
        }
        positive("task.tip_radius_m", t.tip_radius_m)?;
        if 2.0 * t.tip_radius_m >= sc.vial_opening_diameter_m {
            return Err(invalid(
                "task.tip_radius_m",
                "the tip does not fit through scene.vial_opening_diameter_m",
            ));
        }
        positive("task.insertion_depth_m", t.insertion_depth_m)?;
        if t.insertion_depth_m >= sc.vial_height_m {
            return Err(invalid(
                "task.insertion_depth_m",
                "must be less than scene.vial_height_m",
            ));
        }
        positive("task.max_tilt_deg", t.max_tilt_deg)?;
        if t.episode_steps < 2 {
            return Err(invalid("task.episode_steps", "must be at least 2"));
        }
        non_negative("task.grasp_offset_along_axis_m", t.grasp_offset_along_axis_m)?;
        non_negative("task.grasp_tilt_deg", t.grasp_tilt_deg)?;
        Ok(())
    }

    fn validate_mocap(&self) -> HwResult<()> {
        let m = &self.mocap;
        positive("mocap.rate_hz", m.rate_hz)?;
        non_negative("mocap.position_noise_m", m.position_noise_m)?;
        non_negative("mocap.rotation_noise_deg", m.rotation_noise_deg)?;
        if !(m.dropout_start_probability.is_finite() && (0.0..1.0).contains(&m.dropout_start_probability)) {
            return Err(invalid("mocap.dropout_start_probability", "must be in [0, 1)"));
        }
        if !(m.dropout_mean_frames.is_finite() && m.dropout_mean_frames >= 1.0) {
            return Err(invalid("mocap.dropout_mean_frames", "must be at least 1"));
        }
        positive("mocap.max_interpolation_gap_secs", m.max_interpolation_gap_secs)?;
        for (field, v) in [
            ("mocap.max_invalid_step_fraction", m.max_invalid_step_fraction),
            ("mocap.max_lost_frame_fraction", m.max_lost_frame_fraction),
        ] {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return Err(invalid(field, format!("must be in [0, 1], got {v}")));
            }
        }
        non_negative("mocap.gripper_noise_m", m.gripper_noise_m)?;
        Ok(())
    }

    /// Servo steps in one control period.
    pub fn servo_steps_per_control(&self) -> usize {
        (self.arm.control_period_secs / self.arm.servo_period_secs).round() as usize
    }
}

/// Deserialize TOML; a syntax error or an unknown field names `origin`.
pub(crate) fn parse_toml<T: serde::de::DeserializeOwned>(text: &str, origin: &str) -> HwResult<T> {
    toml::from_str(text).map_err(|e| HwError::ConfigFile {
        path: origin.to_owned(),
        reason: e.to_string(),
    })
}

/// Read a configuration file; the error names it.
pub(crate) fn read_config_file(path: &Path) -> HwResult<String> {
    std::fs::read_to_string(path).map_err(|e| HwError::ConfigFile {
        path: path.display().to_string(),
        reason: e.to_string(),
    })
}

fn invalid(field: &str, reason: impl Into<String>) -> HwError {
    HwError::InvalidConfig {
        field: field.to_owned(),
        reason: reason.into(),
    }
}

fn finite(field: &str, v: f64) -> HwResult<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(invalid(field, format!("must be finite, got {v}")))
    }
}

fn positive(field: &str, v: f64) -> HwResult<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, format!("must be a positive number, got {v}")))
    }
}

fn non_negative(field: &str, v: f64) -> HwResult<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(invalid(field, format!("must be zero or positive, got {v}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_config_is_valid() {
        let cfg = BenchConfig::from_toml_str(DEFAULT_BENCH_TOML, "default").expect("valid");
        assert_eq!(cfg.random_motion.samples_per_trajectory, 50);
        assert_eq!(cfg.servo_steps_per_control(), 10);
    }

    #[test]
    fn bad_value_names_its_field() {
        let text = DEFAULT_BENCH_TOML.replace("tcp_speed_limit_mps = 0.25", "tcp_speed_limit_mps = -1.0");
        let err = BenchConfig::from_toml_str(&text, "t").unwrap_err().to_string();
        assert!(err.contains("arm.tcp_speed_limit_mps"), "{err}");
        let text = DEFAULT_BENCH_TOML.replace(
            "rotation_limit_deg = [30.0, 30.0, 45.0]",
            "rotation_limit_deg = [30.0, 95.0, 45.0]",
        );
        let err = BenchConfig::from_toml_str(&text, "t").unwrap_err().to_string();
        assert!(err.contains("workspace.rotation_limit_deg[1]"), "{err}");
    }

    #[test]
    fn unknown_or_missing_fields_are_errors() {
        let text = DEFAULT_BENCH_TOML.replace("dls_damping", "dls_dampign");
        let err = BenchConfig::from_toml_str(&text, "bench.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("bench.toml") && err.contains("dls_dampign"), "{err}");
    }
}
