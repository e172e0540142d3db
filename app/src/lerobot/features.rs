//! What a FABCO dataset holds per frame, as LeRobot features (`meta/info.json`), and the
//! `info.json` document itself.
//!
//! One frame is one control step of a demonstration. LeRobot's five index features come last,
//! after the project's own, as LeRobot appends them.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// The dataset layout version LeRobot 0.4+ reads.
pub const CODEBASE_VERSION: &str = "v3.0";
/// Where the frames live (LeRobot's template).
pub const DATA_PATH: &str = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet";
/// Files per chunk folder (LeRobot's default).
pub const CHUNKS_SIZE: u64 = 1000;
/// LeRobot's default size of a data file before a new one starts, MB.
pub const DATA_FILES_SIZE_MB: u64 = 100;
/// LeRobot's default size of a video file, MB (no videos here).
pub const VIDEO_FILES_SIZE_MB: u64 = 200;
/// The one task of the bench.
pub const TASK: &str = "insert the pipette into the vial";

/// The 12-D state: the interface pose, then the pipette-tip pose (robot base frame).
pub const STATE: &str = "observation.state";
/// What a policy should see of the task's environment: the vial opening's pose (in the frame of
/// `observation.state`; the vial stands upright, so its rotation vector is zero) and the
/// opening's diameter. LeRobot's policies take it as `OBS_ENV_STATE`.
pub const ENVIRONMENT_STATE: &str = "observation.environment_state";
/// The IDM's action label (TCP twist, robot base frame).
pub const ACTION: &str = "action";
// The project's per-frame annotations sit outside LeRobot's `observation.` and `action`
// namespaces: LeRobot feeds every feature there to a policy (and its normaliser), and neither
// w nor a flag exists when a policy runs on the robot.
/// Whether the frame has an action label of its own (every frame but the last of an episode,
/// which repeats the action before it, as LeRobot's recorders hold the last command).
pub const ACTION_VALID: &str = "fabco.action_valid";
/// w_t of the frame (the feasibility of the transition leaving it; the last frame repeats the
/// one entering it).
pub const FEASIBILITY: &str = "fabco.feasibility";
/// Per-axis residual |FDM(p_t, IDM(..)) - p_{t+1}| over the axis range (dimensionless).
pub const RESIDUAL: &str = "fabco.feasibility_residual";
/// False where w is 0 because the transition touches an untracked step.
pub const FEASIBILITY_VALID: &str = "fabco.feasibility_valid";
/// False where motion capture lost the interface (the pose is held, not measured).
pub const TRACKED: &str = "fabco.tracked";
/// The names the annotations had in datasets exported before they left the `observation.` and
/// `action` namespaces (new, old): still read on import.
pub const FORMER_NAMES: [(&str, &str); 5] = [
    (ACTION_VALID, "action.valid"),
    (FEASIBILITY, "observation.feasibility"),
    (RESIDUAL, "observation.feasibility_residual"),
    (FEASIBILITY_VALID, "observation.feasibility_valid"),
    (TRACKED, "observation.tracked"),
];
/// Finger opening of the hand-held interface, metres.
pub const GRIPPER: &str = "observation.gripper_opening";
/// The habit a synthetic demonstrator injected into the frame (`HabitKind::code`; 0: clean,
/// -1: not known, as for a human's demonstration).
pub const HABIT: &str = "fabco.habit";
/// The arm limit the transition leaving the frame breaks (`InfeasibilityKind::code`; 0:
/// feasible, -1: not judged).
pub const INFEASIBILITY: &str = "fabco.infeasibility";

/// Names of the 12 state dimensions (pose blocks in metres and radians, rotation vector).
pub const STATE_NAMES: [&str; 12] = [
    "interface.x_m",
    "interface.y_m",
    "interface.z_m",
    "interface.rx_rad",
    "interface.ry_rad",
    "interface.rz_rad",
    "pipette.x_m",
    "pipette.y_m",
    "pipette.z_m",
    "pipette.rx_rad",
    "pipette.ry_rad",
    "pipette.rz_rad",
];
/// Names of the environment-state dimensions.
pub const ENVIRONMENT_NAMES: [&str; 7] = [
    "vial_opening.x_m",
    "vial_opening.y_m",
    "vial_opening.z_m",
    "vial_opening.rx_rad",
    "vial_opening.ry_rad",
    "vial_opening.rz_rad",
    "vial_opening.diameter_m",
];
/// Names of the action dimensions.
pub const ACTION_NAMES: [&str; 6] = ["vx_mps", "vy_mps", "vz_mps", "wx_radps", "wy_radps", "wz_radps"];
/// Names of the residual dimensions.
pub const RESIDUAL_NAMES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

/// Storage type of a feature.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dtype {
    /// 32-bit float.
    Float32,
    /// 64-bit integer.
    Int64,
    /// Boolean.
    Bool,
}

impl Dtype {
    /// numpy's name, as LeRobot writes it.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Float32 => "float32",
            Self::Int64 => "int64",
            Self::Bool => "bool",
        }
    }
}

/// One feature of the data files.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FeatureSpec {
    /// Column name.
    pub key: &'static str,
    /// Storage type.
    pub dtype: Dtype,
    /// Values per frame (1: a plain column; more: a fixed-size list).
    pub width: usize,
    /// Names of the dimensions (none for scalars).
    pub names: Option<&'static [&'static str]>,
}

const fn spec(
    key: &'static str,
    dtype: Dtype,
    width: usize,
    names: Option<&'static [&'static str]>,
) -> FeatureSpec {
    FeatureSpec {
        key,
        dtype,
        width,
        names,
    }
}

/// Every feature in column order: the project's, then LeRobot's index features.
pub const FEATURES: [FeatureSpec; 16] = [
    spec(STATE, Dtype::Float32, 12, Some(&STATE_NAMES)),
    spec(ENVIRONMENT_STATE, Dtype::Float32, 7, Some(&ENVIRONMENT_NAMES)),
    spec(ACTION, Dtype::Float32, 6, Some(&ACTION_NAMES)),
    spec(ACTION_VALID, Dtype::Bool, 1, None),
    spec(FEASIBILITY, Dtype::Float32, 1, None),
    spec(RESIDUAL, Dtype::Float32, 6, Some(&RESIDUAL_NAMES)),
    spec(FEASIBILITY_VALID, Dtype::Bool, 1, None),
    spec(TRACKED, Dtype::Bool, 1, None),
    spec(GRIPPER, Dtype::Float32, 1, Some(&["opening_m"])),
    spec(HABIT, Dtype::Int64, 1, None),
    spec(INFEASIBILITY, Dtype::Int64, 1, None),
    spec("timestamp", Dtype::Float32, 1, None),
    spec("frame_index", Dtype::Int64, 1, None),
    spec("episode_index", Dtype::Int64, 1, None),
    spec("index", Dtype::Int64, 1, None),
    spec("task_index", Dtype::Int64, 1, None),
];

/// A feature as `info.json` has it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FeatureInfo {
    /// numpy dtype name (or "image", "video", "string").
    pub dtype: String,
    /// Shape of one frame's value.
    pub shape: Vec<usize>,
    /// Names of the dimensions.
    #[serde(default)]
    pub names: Option<serde_json::Value>,
}

/// `meta/info.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Info {
    /// "v3.0".
    pub codebase_version: String,
    /// The robot.
    #[serde(default)]
    pub robot_type: Option<String>,
    /// Episodes.
    #[serde(default)]
    pub total_episodes: u64,
    /// Frames over all episodes.
    #[serde(default)]
    pub total_frames: u64,
    /// Tasks.
    #[serde(default)]
    pub total_tasks: u64,
    /// Files per chunk folder.
    #[serde(default = "default_chunks")]
    pub chunks_size: u64,
    /// MB per data file before a new one.
    #[serde(default = "default_data_mb")]
    pub data_files_size_in_mb: u64,
    /// MB per video file before a new one.
    #[serde(default = "default_video_mb")]
    pub video_files_size_in_mb: u64,
    /// Frames per second (the control rate).
    pub fps: u32,
    /// "train": "0:N".
    #[serde(default)]
    pub splits: BTreeMap<String, String>,
    /// Template of the data files.
    #[serde(default = "default_data_path")]
    pub data_path: String,
    /// Template of the video files (none here).
    #[serde(default)]
    pub video_path: Option<String>,
    /// The features.
    pub features: BTreeMap<String, FeatureInfo>,
}

fn default_chunks() -> u64 {
    CHUNKS_SIZE
}
fn default_data_mb() -> u64 {
    DATA_FILES_SIZE_MB
}
fn default_video_mb() -> u64 {
    VIDEO_FILES_SIZE_MB
}
fn default_data_path() -> String {
    DATA_PATH.into()
}

impl Info {
    /// The info of a dataset of this project's features.
    pub fn new(fps: u32, episodes: u64, frames: u64) -> Self {
        let features = FEATURES
            .iter()
            .map(|f| {
                (
                    f.key.to_owned(),
                    FeatureInfo {
                        dtype: f.dtype.as_str().into(),
                        shape: vec![f.width],
                        names: f.names.map(|n| serde_json::json!(n)),
                    },
                )
            })
            .collect();
        Self {
            codebase_version: CODEBASE_VERSION.into(),
            robot_type: Some("ur5e".into()),
            total_episodes: episodes,
            total_frames: frames,
            total_tasks: 1,
            chunks_size: CHUNKS_SIZE,
            data_files_size_in_mb: DATA_FILES_SIZE_MB,
            video_files_size_in_mb: VIDEO_FILES_SIZE_MB,
            fps,
            splits: BTreeMap::from([("train".to_owned(), format!("0:{episodes}"))]),
            data_path: DATA_PATH.into(),
            video_path: None,
            features,
        }
    }

    /// The relative path of data file `file` in chunk `chunk`.
    pub fn data_file(&self, chunk: i64, file: i64) -> String {
        self.data_path
            .replace("{chunk_index:03d}", &format!("{chunk:03}"))
            .replace("{file_index:03d}", &format!("{file:03}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn data_paths_follow_lerobots_template() {
        let info = Info::new(10, 3, 30);
        assert_eq!(info.data_file(0, 0), "data/chunk-000/file-000.parquet");
        assert_eq!(info.data_file(2, 13), "data/chunk-002/file-013.parquet");
        assert_eq!(info.features["observation.state"].shape, vec![12]);
        assert_eq!(info.splits["train"], "0:3");
    }
}
