//! The robot's inverse and forward dynamics models (IDM, FDM), learned from random motion.
//!
//! * IDM: `(p_{t-1}, p_t, p_{t+1}) -> a_t`, 18 inputs, 6 outputs, in one of the
//!   representations of [`IdmInput`] (the paper's literal one, or a linear change of coordinates).
//! * FDM: `(p_t, a_t) -> p_{t+1}`, 12 inputs, 6 outputs.
//!
//! Inputs and targets are min-max normalised with statistics of the training trajectories;
//! outputs pass a sigmoid. The FDM can predict the next pose itself (the paper) or the pose
//! change normalised on its own range ([`FdmTarget::Delta`]); either way it returns next poses.

use std::path::{Path, PathBuf};

use burn::tensor::Device;
use fabco_hw::{POSE_DIM, Pose6, RobotTrajectory};
use serde::{Deserialize, Serialize};

use crate::backend::SelectedBackend;
use crate::data::{MinMax, Samples, pose_delta};
use crate::error::{LearningError, LearningResult};
pub use crate::idm_input::idm_samples;
use crate::idm_input::{FdResidualStats, IdmInput};
use crate::mlp::{Mlp, MlpConfig};
use crate::train::{EpochControl, EpochReport, TrainHistory, TrainSettings, fit, mean_l1, predict};

/// Version of the metadata written beside a model record.
pub const MODEL_FORMAT_VERSION: u32 = 1;

/// Which model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DynamicsKind {
    /// Inverse dynamics: poses -> action.
    Idm,
    /// Forward dynamics: pose and action -> next pose.
    Fdm,
}

impl DynamicsKind {
    /// File stem: `idm` or `fdm`.
    pub fn stem(self) -> &'static str {
        match self {
            Self::Idm => "idm",
            Self::Fdm => "fdm",
        }
    }

    /// Input width.
    pub fn input_dim(self) -> usize {
        match self {
            Self::Idm => 3 * POSE_DIM,
            Self::Fdm => 2 * POSE_DIM,
        }
    }
}

/// What the FDM's output means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FdmTarget {
    /// The next pose, normalised like every pose (as in the paper).
    NextPose,
    /// The pose change `p_{t+1} - p_t`, normalised on the range of pose changes.
    #[default]
    Delta,
}

/// Settings of one model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DynamicsSettings {
    /// Hidden widths (paper: 256, 1024, 2048, 1024, 256).
    pub hidden: Vec<usize>,
    /// Optimisation.
    pub train: TrainSettings,
    /// FDM output (ignored by the IDM).
    pub fdm_target: FdmTarget,
    /// IDM representation (ignored by the FDM). Metadata without it is the paper's literal one.
    #[serde(default)]
    pub idm_input: IdmInput,
    /// Control period of the robot data, seconds (the finite differences of
    /// [`IdmInput::FdResidual`] divide by it).
    #[serde(default = "default_control_period_secs")]
    pub control_period_secs: f64,
}

/// Hidden widths of the paper's IDM and FDM.
pub const PAPER_DYNAMICS_HIDDEN: [usize; 5] = [256, 1024, 2048, 1024, 256];

impl Default for DynamicsSettings {
    /// The paper's network (hidden widths 256-1024-2048-1024-256) and optimiser
    /// ([`TrainSettings::default`]), the FDM predicting the pose change, the IDM's default
    /// representation, at the paper's 10 Hz; the presets (`crate::presets`) name their own.
    fn default() -> Self {
        Self {
            hidden: PAPER_DYNAMICS_HIDDEN.to_vec(),
            train: TrainSettings::default(),
            fdm_target: FdmTarget::default(),
            idm_input: IdmInput::default(),
            control_period_secs: default_control_period_secs(),
        }
    }
}

/// The paper's control period (10 Hz), for metadata written before the setting existed.
pub fn default_control_period_secs() -> f64 {
    0.1
}

/// Min-max statistics of the training data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Normalization {
    /// Of the 6-D poses.
    pub pose: MinMax,
    /// Of the actions.
    pub action: MinMax,
    /// Of the one-step pose changes.
    pub pose_delta: MinMax,
    /// Of the corrections to the finite-difference twist (IDM with [`IdmInput::FdResidual`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fd_residual: Option<FdResidualStats>,
}

/// Widening of every fitted range on each side.
pub const NORMALIZATION_PADDING: f64 = 0.05;

impl Normalization {
    /// Fit on training trajectories.
    pub fn fit(trajs: &[RobotTrajectory]) -> LearningResult<Self> {
        let pose = MinMax::fit(
            trajs.iter().flat_map(|t| t.poses.iter().map(|p| p.as_slice())),
            POSE_DIM,
            NORMALIZATION_PADDING,
        )?;
        let action = MinMax::fit(
            trajs.iter().flat_map(|t| t.actions.iter().map(|a| a.as_slice())),
            6,
            NORMALIZATION_PADDING,
        )?;
        let deltas: Vec<[f64; POSE_DIM]> = trajs
            .iter()
            .flat_map(|t| t.poses.windows(2).map(|w| pose_delta(&w[0], &w[1])))
            .collect();
        let pose_delta = MinMax::fit(
            deltas.iter().map(|d| d.as_slice()),
            POSE_DIM,
            NORMALIZATION_PADDING,
        )?;
        Ok(Self {
            pose,
            action,
            pose_delta,
            fd_residual: None,
        })
    }

    /// Normalised FDM input for one step.
    pub fn fdm_input(&self, pose: &Pose6, action: &[f64; 6], out: &mut Vec<f32>) {
        self.pose.normalize_into(pose, out);
        self.action.normalize_into(action, out);
    }
}

/// FDM rows of trajectories: every step with a successor.
pub fn fdm_samples(trajs: &[RobotTrajectory], norm: &Normalization, target: FdmTarget) -> Samples {
    let mut s = Samples::new(2 * POSE_DIM, POSE_DIM);
    for t in trajs {
        for i in 0..t.poses.len().saturating_sub(1) {
            norm.fdm_input(&t.poses[i], &t.actions[i], &mut s.inputs);
            match target {
                FdmTarget::NextPose => norm.pose.normalize_into(&t.poses[i + 1], &mut s.targets),
                FdmTarget::Delta => norm
                    .pose_delta
                    .normalize_into(&pose_delta(&t.poses[i], &t.poses[i + 1]), &mut s.targets),
            }
        }
    }
    s
}

/// Everything stored beside the record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DynamicsMeta {
    /// [`MODEL_FORMAT_VERSION`].
    pub format_version: u32,
    /// IDM or FDM.
    pub kind: DynamicsKind,
    /// Network shape.
    pub mlp: MlpConfig,
    /// Settings it was trained with.
    pub settings: DynamicsSettings,
    /// Normalisation statistics.
    pub normalization: Normalization,
    /// Training history.
    pub history: TrainHistory,
    /// Backend it was trained on.
    pub trained_on: String,
}

/// A trained IDM or FDM, ready to predict.
#[derive(Debug, Clone)]
pub struct DynamicsModel {
    /// Configuration, normalisation and history.
    pub meta: DynamicsMeta,
    net: Mlp,
    device: Device,
}

/// Paths of a stored model in `dir`: (record, metadata).
pub fn model_paths(dir: &Path, kind: DynamicsKind) -> (PathBuf, PathBuf) {
    (
        dir.join(format!("{}.bpk", kind.stem())),
        dir.join(format!("{}.json", kind.stem())),
    )
}

impl DynamicsModel {
    /// The network (for export).
    pub fn network(&self) -> &Mlp {
        &self.net
    }

    /// Train a model on the given split.
    pub fn train(
        kind: DynamicsKind,
        train: &[RobotTrajectory],
        val: &[RobotTrajectory],
        settings: &DynamicsSettings,
        backend: &SelectedBackend,
        on_epoch: &mut dyn FnMut(&EpochReport) -> EpochControl,
    ) -> LearningResult<Self> {
        let mut normalization = Normalization::fit(train)?;
        if kind == DynamicsKind::Idm && settings.idm_input == IdmInput::FdResidual {
            normalization.fd_residual = Some(FdResidualStats::fit(train, settings.control_period_secs)?);
        }
        let (tr, va) = match kind {
            DynamicsKind::Idm => (
                idm_samples(train, &normalization, settings.idm_input)?,
                idm_samples(val, &normalization, settings.idm_input)?,
            ),
            DynamicsKind::Fdm => (
                fdm_samples(train, &normalization, settings.fdm_target),
                fdm_samples(val, &normalization, settings.fdm_target),
            ),
        };
        let mlp = MlpConfig {
            input_dim: kind.input_dim(),
            hidden: settings.hidden.clone(),
            output_dim: POSE_DIM,
            sigmoid_output: true,
        };
        let (net, history) = fit(&mlp, &tr, None, &va, &settings.train, &backend.device, on_epoch)?;
        Ok(Self {
            meta: DynamicsMeta {
                format_version: MODEL_FORMAT_VERSION,
                kind,
                mlp,
                settings: settings.clone(),
                normalization,
                history,
                trained_on: backend.description.clone(),
            },
            net,
            device: backend.device.clone(),
        })
    }

    /// SHA-256 (hex) of what decides the model's outputs: its kind, network shape,
    /// normalisation, representation and every parameter. The same model read from its file or
    /// held in memory after training has the same digest; the training history is left out.
    pub fn sha256(&self) -> LearningResult<String> {
        use sha2::Digest;
        let m = &self.meta;
        let what = serde_json::json!({
            "kind": m.kind,
            "mlp": m.mlp,
            "normalization": m.normalization,
            "fdm_target": m.settings.fdm_target,
            "idm_input": m.settings.idm_input,
            "control_period_secs": m.settings.control_period_secs,
        });
        let mut hasher = sha2::Sha256::new();
        hasher.update(what.to_string().as_bytes());
        self.net.digest_parameters(&mut hasher)?;
        Ok(crate::digest::hex(&hasher.finalize()))
    }

    /// Which model.
    pub fn kind(&self) -> DynamicsKind {
        self.meta.kind
    }

    /// Save as `<dir>/<idm|fdm>.bpk` (burnpack record) and `.json` (metadata).
    pub fn save(&self, dir: &Path) -> LearningResult<()> {
        let (record, meta) = model_paths(dir, self.kind());
        crate::mlp::save_model(&self.net, &record, &meta, &self.meta)
    }

    /// Load a model saved by [`DynamicsModel::save`]. A missing, corrupt or mismatched file
    /// is an error naming the file.
    pub fn load(dir: &Path, kind: DynamicsKind, device: &Device) -> LearningResult<Self> {
        let (record, meta_path) = model_paths(dir, kind);
        let model_err = |path: &Path, reason: String| LearningError::Model {
            path: path.display().to_string(),
            reason,
        };
        let meta: DynamicsMeta = crate::mlp::read_model_meta(&meta_path)?;
        if meta.format_version != MODEL_FORMAT_VERSION {
            return Err(model_err(
                &meta_path,
                format!(
                    "format version {} (expected {MODEL_FORMAT_VERSION})",
                    meta.format_version
                ),
            ));
        }
        if meta.kind != kind {
            return Err(model_err(
                &meta_path,
                format!("holds a {:?}, expected a {kind:?}", meta.kind),
            ));
        }
        if meta.mlp.input_dim != kind.input_dim() || meta.mlp.output_dim != POSE_DIM {
            return Err(model_err(
                &meta_path,
                format!(
                    "network {}->{} does not fit a {kind:?}",
                    meta.mlp.input_dim, meta.mlp.output_dim
                ),
            ));
        }
        if kind == DynamicsKind::Idm
            && meta.settings.idm_input == IdmInput::FdResidual
            && meta.normalization.fd_residual.is_none()
        {
            return Err(model_err(
                &meta_path,
                "an fd-residual IDM without its correction statistics".into(),
            ));
        }
        let net = meta.mlp.load(&record, device)?;
        Ok(Self {
            meta,
            net,
            device: device.clone(),
        })
    }

    /// Raw network output for normalised inputs (row-major).
    pub fn predict_normalized(&self, inputs: &[f32]) -> LearningResult<Vec<f32>> {
        let d = self.meta.mlp.input_dim;
        if !inputs.len().is_multiple_of(d) {
            return Err(LearningError::Dimension {
                what: format!("{:?} input rows", self.kind()),
                expected: d,
                got: inputs.len() % d,
            });
        }
        predict(&self.net, inputs, d, &self.device)
    }

    /// IDM: the action that takes `cur` to `next` given `prev`, for each window.
    pub fn actions(&self, windows: &[[Pose6; 3]]) -> LearningResult<Vec<[f64; 6]>> {
        self.expect(DynamicsKind::Idm)?;
        let n = &self.meta.normalization;
        let input = self.meta.settings.idm_input;
        let mut x = Vec::with_capacity(windows.len() * 18);
        for w in windows {
            n.idm_input(input, &w[0], &w[1], &w[2], &mut x);
        }
        let y = self.predict_normalized(&x)?;
        y.chunks(6)
            .zip(windows)
            .map(|(r, w)| n.idm_decode(input, &w[1], &w[2], r))
            .collect()
    }

    /// FDM: the next pose after `action` at `pose`, for each pair.
    pub fn next_poses(&self, pairs: &[(Pose6, [f64; 6])]) -> LearningResult<Vec<Pose6>> {
        self.expect(DynamicsKind::Fdm)?;
        let n = &self.meta.normalization;
        let mut x = Vec::with_capacity(pairs.len() * 12);
        for (p, a) in pairs {
            n.fdm_input(p, a, &mut x);
        }
        let y = self.predict_normalized(&x)?;
        Ok(y.chunks(6)
            .zip(pairs)
            .map(|(r, (p, _))| match self.meta.settings.fdm_target {
                FdmTarget::NextPose => to6(&n.pose.denormalize(r)),
                FdmTarget::Delta => {
                    // The robot never ends up outside the range its own motion covered (the
                    // paper's next-pose FDM cannot say otherwise either: its sigmoid output
                    // spans exactly that range), so the predicted pose is clamped to it.
                    let d = n.pose_delta.denormalize(r);
                    std::array::from_fn(|k| (p[k] + d[k]).clamp(n.pose.min[k], n.pose.max[k]))
                }
            })
            .collect())
    }

    fn expect(&self, kind: DynamicsKind) -> LearningResult<()> {
        if self.kind() == kind {
            Ok(())
        } else {
            Err(LearningError::InvalidSetting {
                field: "model".into(),
                reason: format!("this is a {:?}, not a {kind:?}", self.kind()),
            })
        }
    }

    /// Errors on held-out trajectories.
    pub fn evaluate(&self, trajs: &[RobotTrajectory]) -> LearningResult<DynamicsEval> {
        let n = &self.meta.normalization;
        let samples = match self.kind() {
            DynamicsKind::Idm => idm_samples(trajs, n, self.meta.settings.idm_input)?,
            DynamicsKind::Fdm => fdm_samples(trajs, n, self.meta.settings.fdm_target),
        };
        if samples.is_empty() {
            return Err(LearningError::NotEnoughData("no evaluation rows".into()));
        }
        let l1_normalized = mean_l1(&self.net, &samples, &self.device)?;
        let mut abs_err = [0.0_f64; 6];
        let mut step_motion = [0.0_f64; 6];
        let mut count = 0usize;
        match self.kind() {
            DynamicsKind::Idm => {
                let mut windows = Vec::new();
                let mut truth = Vec::new();
                for t in trajs {
                    for i in 1..t.poses.len().saturating_sub(1) {
                        windows.push([t.poses[i - 1], t.poses[i], t.poses[i + 1]]);
                        truth.push(t.actions[i]);
                    }
                }
                for (p, a) in self.actions(&windows)?.iter().zip(&truth) {
                    for k in 0..6 {
                        abs_err[k] += (p[k] - a[k]).abs();
                        step_motion[k] += a[k].abs();
                    }
                    count += 1;
                }
            }
            DynamicsKind::Fdm => {
                let mut pairs = Vec::new();
                let mut truth = Vec::new();
                for t in trajs {
                    for i in 0..t.poses.len().saturating_sub(1) {
                        pairs.push((t.poses[i], t.actions[i]));
                        truth.push((t.poses[i], t.poses[i + 1]));
                    }
                }
                for (p, (cur, next)) in self.next_poses(&pairs)?.iter().zip(&truth) {
                    for k in 0..6 {
                        abs_err[k] += (p[k] - next[k]).abs();
                        step_motion[k] += (next[k] - cur[k]).abs();
                    }
                    count += 1;
                }
            }
        }
        let c = count.max(1) as f64;
        Ok(DynamicsEval {
            kind: self.kind(),
            rows: count,
            l1_normalized: to6(&l1_normalized),
            mae_physical: abs_err.map(|v| v / c),
            mean_abs_reference: step_motion.map(|v| v / c),
            range_physical: to6(&match self.kind() {
                DynamicsKind::Idm => n.action.span(),
                DynamicsKind::Fdm => n.pose.span(),
            }),
        })
    }
}

/// The first six values (NaN for missing ones).
pub(crate) fn to6(v: &[f64]) -> [f64; 6] {
    std::array::from_fn(|k| v.get(k).copied().unwrap_or(f64::NAN))
}

/// Held-out errors of a dynamics model, per dimension.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DynamicsEval {
    /// Which model.
    pub kind: DynamicsKind,
    /// Rows evaluated.
    pub rows: usize,
    /// Mean L1 of the network output (normalised units of its target).
    pub l1_normalized: [f64; 6],
    /// Mean absolute error in physical units: m and rad (FDM poses), m/s and rad/s (IDM).
    pub mae_physical: [f64; 6],
    /// For scale: mean |p_{t+1} - p_t| (FDM) or mean |a_t| (IDM), physical units.
    pub mean_abs_reference: [f64; 6],
    /// Width of the normalisation range, physical units.
    pub range_physical: [f64; 6],
}

impl DynamicsEval {
    /// Mean absolute error: translation part scaled by 1000 (mm or mm/s), rotation part in
    /// degrees (deg or deg/s).
    pub fn mae_mm_deg(&self) -> [f64; 6] {
        mm_deg(&self.mae_physical)
    }

    /// The reference scale in the same units as [`DynamicsEval::mae_mm_deg`].
    pub fn reference_mm_deg(&self) -> [f64; 6] {
        mm_deg(&self.mean_abs_reference)
    }
}

/// Translation components (m) to mm, rotation components (rad) to degrees.
fn mm_deg(v: &[f64; 6]) -> [f64; 6] {
    std::array::from_fn(|k| if k < 3 { v[k] * 1000.0 } else { v[k].to_degrees() })
}
