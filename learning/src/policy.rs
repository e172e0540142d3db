//! Feasibility-weighted behaviour cloning from observation (the paper's eq. 4) and the four
//! methods it is compared with.
//!
//! State `s_t` = interface (robot) pose (6) + pipette pose (6); action = 6-D TCP twist. The
//! action label of step t is the IDM's action for the demonstrated transition (kept in the
//! [`FeasibilityReport`]), the loss is `sum_t w_t |label_t - pi(s_t)|` (mean over a batch), and
//! the checkpoint with the lowest (equally weighted) validation loss is kept. States are min-max
//! normalised on the training demonstrations; actions use the IDM's action normalisation and
//! the network ends in a sigmoid, so its output never leaves the range of the robot's own
//! commands (the paper writes ReLU for its output layer; with [0, 1] targets the sigmoid is the
//! bounded equivalent). Whatever it outputs still passes the safety layer on the arm.

use std::path::{Path, PathBuf};

use burn::tensor::Device;
use fabco_hw::Demonstration;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

use crate::backend::SelectedBackend;
use crate::data::{MinMax, Samples};
use crate::dynamics::NORMALIZATION_PADDING;
use crate::error::{LearningError, LearningResult};
use crate::feasibility::{FeasibilityReport, Scoring};
use crate::mlp::{Mlp, MlpConfig};
use crate::train::{
    Checkpoint, EpochControl, EpochReport, TrainHistory, TrainSettings, WeightedFit, fit_weighted, predict,
};
use crate::weighting::WeightingRule;

/// Width of the policy state: interface pose + pipette pose.
pub const STATE_DIM: usize = 12;

/// Hidden widths of the paper's policy.
pub const PAPER_POLICY_HIDDEN: [usize; 2] = [256, 128];

/// The methods of the paper's comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Demonstrations with feedback, feasibility-weighted loss.
    Fabco,
    /// Demonstrations with feedback, w = 1.
    FabcoNoWeighting,
    /// Demonstrations without feedback, feasibility-weighted loss.
    FabcoNoFeedback,
    /// Demonstrations without feedback, w = 1 (behavioural cloning from observation).
    Bco,
}

impl Method {
    /// All four, in the paper's column order.
    pub const ALL: [Self; 4] = [
        Self::Fabco,
        Self::FabcoNoWeighting,
        Self::FabcoNoFeedback,
        Self::Bco,
    ];

    /// The paper's name.
    pub fn label(self) -> &'static str {
        match self {
            Self::Fabco => "FABCO",
            Self::FabcoNoWeighting => "FABCO w/o weighting",
            Self::FabcoNoFeedback => "FABCO w/o FB",
            Self::Bco => "BCO",
        }
    }

    /// A file-name-safe name.
    pub fn slug(self) -> &'static str {
        match self {
            Self::Fabco => "fabco",
            Self::FabcoNoWeighting => "fabco_no_weighting",
            Self::FabcoNoFeedback => "fabco_no_feedback",
            Self::Bco => "bco",
        }
    }

    /// True when it learns from the demonstrations made with feedback.
    pub fn uses_feedback_demonstrations(self) -> bool {
        matches!(self, Self::Fabco | Self::FabcoNoWeighting)
    }

    /// True when the loss is weighted by feasibility.
    pub fn weighted(self) -> bool {
        matches!(self, Self::Fabco | Self::FabcoNoFeedback)
    }
}

/// Settings of policy learning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicySettings {
    /// Hidden widths (paper: 256, 128).
    pub hidden: Vec<usize>,
    /// Optimisation (paper: Adam, batch 256, 2000 epochs).
    pub train: TrainSettings,
    /// Fraction of demonstrations held out for validation.
    pub validation_fraction: f64,
}

impl Default for PolicySettings {
    /// The paper's policy (hidden 256, 128; Adam at 1e-3, batch 256, 2000 epochs from seed 7),
    /// a fifth of the demonstrations held out.
    fn default() -> Self {
        Self {
            hidden: PAPER_POLICY_HIDDEN.to_vec(),
            train: TrainSettings {
                epochs: 2000,
                seed: 7,
                ..TrainSettings::default()
            },
            validation_fraction: 0.2,
        }
    }
}

impl PolicySettings {
    /// The paper's policy trained for `epochs`.
    pub fn with_epochs(mut self, epochs: usize) -> Self {
        self.train.epochs = epochs;
        self
    }
}

/// Where the action labels of policy learning come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum LabelSource {
    /// The IDM's action for each demonstrated transition (the method of the paper).
    #[default]
    Idm,
    /// The demonstrated velocity itself, `(p_{t+1} - p_t) / dt` (a diagnostic only: it shows
    /// what the policies could reach with perfect action labels; a real bench has no such labels
    /// for a human hand, which is why the method needs the IDM).
    FiniteDifference,
}

impl std::str::FromStr for LabelSource {
    type Err = LearningError;
    fn from_str(s: &str) -> LearningResult<Self> {
        match s {
            "idm" => Ok(Self::Idm),
            "finite-difference" => Ok(Self::FiniteDifference),
            other => Err(LearningError::InvalidSetting {
                field: "labels".into(),
                reason: format!("`{other}` (use idm or finite-difference)"),
            }),
        }
    }
}

/// Rows for policy learning: (state, IDM action, weight), from valid transitions only.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PolicyData {
    /// 12-D states.
    pub states: Vec<[f64; STATE_DIM]>,
    /// Action labels, m/s and rad/s.
    pub actions: Vec<[f64; 6]>,
    /// Loss weights.
    pub weights: Vec<f64>,
    /// Which demonstration each row came from.
    pub demonstration: Vec<usize>,
    /// The scoring of each demonstration (by its number in `demonstration`): where its labels
    /// and w came from. Rows put together by hand may leave it empty.
    pub scorings: Vec<Scoring>,
}

impl PolicyData {
    /// Build from demonstrations and their feasibility; `weighted = false` sets every w to 1.
    pub fn from_demonstrations(
        demos: &[Demonstration],
        reports: &[FeasibilityReport],
        weighted: bool,
    ) -> LearningResult<Self> {
        Self::from_demonstrations_with(demos, reports, weighted, LabelSource::Idm)
    }

    /// [`PolicyData::from_demonstrations`] with the labels from `labels`.
    pub fn from_demonstrations_with(
        demos: &[Demonstration],
        reports: &[FeasibilityReport],
        weighted: bool,
        labels: LabelSource,
    ) -> LearningResult<Self> {
        if demos.len() != reports.len() {
            return Err(LearningError::Dimension {
                what: "feasibility reports".into(),
                expected: demos.len(),
                got: reports.len(),
            });
        }
        Self::from_pairs(demos.iter().zip(reports), weighted, labels)
    }

    /// Build from (demonstration, its feasibility) pairs, numbered in order; `weighted`: the
    /// paper's weights (w), else 1.
    pub fn from_pairs<'a>(
        pairs: impl IntoIterator<Item = (&'a Demonstration, &'a FeasibilityReport)>,
        weighted: bool,
        labels: LabelSource,
    ) -> LearningResult<Self> {
        let rule = if weighted {
            WeightingRule::W
        } else {
            WeightingRule::Unweighted
        };
        Self::from_pairs_weighted(pairs, &rule, labels)
    }

    /// Build from (demonstration, its feasibility) pairs with the weights of `rule` (for
    /// [`WeightingRule::WCalibrated`] the reports must be scored at the calibrated sigma_w).
    pub fn from_pairs_weighted<'a>(
        pairs: impl IntoIterator<Item = (&'a Demonstration, &'a FeasibilityReport)>,
        rule: &WeightingRule,
        labels: LabelSource,
    ) -> LearningResult<Self> {
        rule.validate()?;
        let mut out = Self::default();
        for (i, (d, r)) in pairs.into_iter().enumerate() {
            out.scorings.push(r.scoring.clone());
            if r.transition_w.len() + 1 != d.len() {
                return Err(LearningError::Dimension {
                    what: format!("feasibility of demonstration {i}"),
                    expected: d.len().saturating_sub(1),
                    got: r.transition_w.len(),
                });
            }
            let weights = rule.transition_weights(r);
            for t in 0..d.len() - 1 {
                if !r.valid[t] {
                    continue;
                }
                out.states.push(d.state(t));
                out.actions.push(match labels {
                    LabelSource::Idm => r.idm_actions[t],
                    LabelSource::FiniteDifference => crate::idm_input::finite_difference_twist(
                        &d.interface[t],
                        &d.interface[t + 1],
                        d.control_period_secs,
                    )?,
                });
                out.weights.push(weights[t]);
                out.demonstration.push(i);
            }
        }
        Ok(out)
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// The scorings the rows came from, each with the number of demonstrations (with at least
    /// one row) it scored, in order of first use.
    pub fn scorings_used(&self) -> Vec<ScoringUse> {
        let mut demos: Vec<usize> = self.demonstration.clone();
        demos.dedup();
        demos.sort_unstable();
        demos.dedup();
        let mut out: Vec<ScoringUse> = Vec::new();
        for d in demos {
            let Some(s) = self.scorings.get(d) else { continue };
            match out.iter_mut().find(|u| u.scoring == *s) {
                Some(u) => u.demonstrations += 1,
                None => out.push(ScoringUse {
                    scoring: s.clone(),
                    demonstrations: 1,
                }),
            }
        }
        out
    }
}

/// A scoring a policy's training rows came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScoringUse {
    /// The scoring (model set, sigma_w, norm).
    pub scoring: Scoring,
    /// Demonstrations of the training and validation rows it scored.
    pub demonstrations: usize,
}

/// How a policy fit uses its rows' weights and which checkpoint it keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PolicyFit {
    /// Weight the loss (and a best-validation selection) by `PolicyData::weights`. Weights that
    /// are all 1 train exactly as unweighted.
    pub weighted: bool,
    /// Which epoch's weights are kept.
    pub checkpoint: Checkpoint,
    /// Leave the rows of weight 0 out (and train the others unweighted) after the split and the
    /// state normalisation were made on every row: the same split and normalisation as the fit
    /// of all rows, so that only the rows differ.
    pub drop_zero_weight_rows: bool,
}

impl PolicyFit {
    /// The fit of one of the paper's methods: weighted when the method is, the best-validation
    /// checkpoint.
    pub fn of(method: Method) -> Self {
        Self {
            weighted: method.weighted(),
            checkpoint: Checkpoint::BestValidation,
            drop_zero_weight_rows: false,
        }
    }
}

/// What is stored about a trained policy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyMeta {
    /// The method.
    pub method: Method,
    /// Network shape.
    pub mlp: MlpConfig,
    /// Settings.
    pub settings: PolicySettings,
    /// State normalisation (fitted on the training demonstrations).
    pub state_norm: MinMax,
    /// Action normalisation (the IDM's).
    pub action_norm: MinMax,
    /// Training history.
    pub history: TrainHistory,
    /// Demonstrations used for training / validation.
    pub demonstrations: [usize; 2],
    /// The scorings of those demonstrations: the models behind the action labels and w (policies
    /// saved before it was recorded: empty).
    #[serde(default)]
    pub trained_on: Vec<ScoringUse>,
}

/// The record and metadata files of a policy saved in `dir`.
pub fn policy_paths(dir: &Path) -> (PathBuf, PathBuf) {
    (dir.join("policy.bpk"), dir.join("policy.json"))
}

/// A trained policy.
#[derive(Debug, Clone)]
pub struct Policy {
    /// Metadata.
    pub meta: PolicyMeta,
    net: Mlp,
    device: Device,
}

impl Policy {
    /// The network (for export).
    pub fn network(&self) -> &Mlp {
        &self.net
    }

    /// Train on `data` (split by demonstration). `action_norm` is the IDM's action range. The
    /// weighted methods use `data.weights` and select their checkpoint on the weighted
    /// validation loss, the others ignore the weights ([`PolicyFit::of`]).
    pub fn train(
        data: &PolicyData,
        method: Method,
        settings: &PolicySettings,
        action_norm: &MinMax,
        backend: &SelectedBackend,
        on_epoch: &mut dyn FnMut(&EpochReport) -> EpochControl,
    ) -> LearningResult<Self> {
        Self::train_with(
            data,
            method,
            PolicyFit::of(method),
            settings,
            action_norm,
            backend,
            on_epoch,
        )
    }

    /// [`Policy::train`] with the use of the weights and the checkpoint given (`method` is only
    /// recorded).
    pub fn train_with(
        data: &PolicyData,
        method: Method,
        fit: PolicyFit,
        settings: &PolicySettings,
        action_norm: &MinMax,
        backend: &SelectedBackend,
        on_epoch: &mut dyn FnMut(&EpochReport) -> EpochControl,
    ) -> LearningResult<Self> {
        let mut ids = data.demonstration.clone();
        ids.sort_unstable();
        ids.dedup();
        let n_demos = ids.last().map_or(0, |m| m + 1);
        if ids.len() < 2 {
            return Err(LearningError::NotEnoughData(format!(
                "{} usable demonstrations; a policy needs at least 2 (one for validation)",
                ids.len()
            )));
        }
        ids.shuffle(&mut rand::rngs::StdRng::seed_from_u64(
            settings.train.seed ^ 0xDE40,
        ));
        let n_val =
            ((ids.len() as f64 * settings.validation_fraction).round() as usize).clamp(1, ids.len() - 1);
        let val_ids = &ids[ids.len() - n_val..];
        let is_val: Vec<bool> = (0..n_demos).map(|i| val_ids.contains(&i)).collect();
        let state_norm = MinMax::fit(
            data.states
                .iter()
                .zip(&data.demonstration)
                .filter(|(_, d)| !is_val[**d])
                .map(|(s, _)| s.as_slice()),
            STATE_DIM,
            NORMALIZATION_PADDING,
        )?;
        let mut train = Samples::new(STATE_DIM, 6);
        let mut val = Samples::new(STATE_DIM, 6);
        let mut train_w = Vec::new();
        let mut val_w = Vec::new();
        for i in 0..data.len() {
            if fit.drop_zero_weight_rows && data.weights[i] == 0.0 {
                continue;
            }
            let (s, w) = if is_val[data.demonstration[i]] {
                (&mut val, &mut val_w)
            } else {
                (&mut train, &mut train_w)
            };
            state_norm.normalize_into(&data.states[i], &mut s.inputs);
            action_norm.normalize_into(&data.actions[i], &mut s.targets);
            w.push(data.weights[i] as f32);
        }
        let mlp = MlpConfig {
            input_dim: STATE_DIM,
            hidden: settings.hidden.clone(),
            output_dim: 6,
            sigmoid_output: true,
        };
        // Weights that are all 1 (an arm with nothing to weight down) train as unweighted, exactly.
        let all_ones = train_w
            .iter()
            .chain(&val_w)
            .all(|w| w.to_bits() == 1.0_f32.to_bits());
        let weighted = fit.weighted && !fit.drop_zero_weight_rows && !all_ones;
        if train.is_empty() || val.is_empty() {
            return Err(LearningError::NotEnoughData(format!(
                "{} training and {} validation rows left",
                train.len(),
                val.len()
            )));
        }
        let job = WeightedFit {
            train_weights: weighted.then_some(train_w.as_slice()),
            val_weights: weighted.then_some(val_w.as_slice()),
            checkpoint: fit.checkpoint,
            ..WeightedFit::new(&mlp, &train, &val, &settings.train)
        };
        let (net, mut history) = fit_weighted(&job, &backend.device, on_epoch)?;
        history.kept_val_loss_unweighted = Some(if weighted {
            crate::train::mean_loss(&net, &val, settings.train.loss, &backend.device)?
        } else {
            history.best_val_loss
        });
        Ok(Self {
            meta: PolicyMeta {
                method,
                mlp,
                settings: settings.clone(),
                state_norm,
                action_norm: action_norm.clone(),
                history,
                demonstrations: [ids.len() - n_val, n_val],
                trained_on: data.scorings_used(),
            },
            net,
            device: backend.device.clone(),
        })
    }

    /// Save as `<dir>/policy.bpk` (burnpack record) and `<dir>/policy.json` (metadata).
    pub fn save(&self, dir: &Path) -> LearningResult<()> {
        let (record, meta) = policy_paths(dir);
        crate::mlp::save_model(&self.net, &record, &meta, &self.meta)
    }

    /// Load a policy saved by [`Policy::save`]; a missing, corrupt or mismatched file is an
    /// error naming it.
    pub fn load(dir: &Path, device: &Device) -> LearningResult<Self> {
        let (record, meta_path) = policy_paths(dir);
        let meta: PolicyMeta = crate::mlp::read_model_meta(&meta_path)?;
        if meta.mlp.input_dim != STATE_DIM || meta.mlp.output_dim != 6 {
            return Err(LearningError::Model {
                path: meta_path.display().to_string(),
                reason: format!(
                    "network {}->{} is not a policy (12->6)",
                    meta.mlp.input_dim, meta.mlp.output_dim
                ),
            });
        }
        let net = meta.mlp.load(&record, device)?;
        Ok(Self {
            meta,
            net,
            device: device.clone(),
        })
    }

    /// Actions for a batch of states (one forward pass).
    pub fn act(&self, states: &[[f64; STATE_DIM]]) -> LearningResult<Vec<[f64; 6]>> {
        let mut x = Vec::with_capacity(states.len() * STATE_DIM);
        for s in states {
            self.meta.state_norm.normalize_into(s, &mut x);
        }
        let y = predict(&self.net, &x, STATE_DIM, &self.device)?;
        Ok(y.chunks(6)
            .map(|r| {
                let a = self.meta.action_norm.denormalize(r);
                std::array::from_fn(|k| a.get(k).copied().unwrap_or(f64::NAN))
            })
            .collect())
    }
}
