//! The supervised training loop shared by every model: Adam, a (weighted) L1 or L2 loss,
//! mini-batches, seeded shuffling, validation after every epoch and the best-validation
//! checkpoint.

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor, TensorData};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

use crate::data::Samples;
use crate::error::{LearningError, LearningResult};
use crate::mlp::{Mlp, MlpConfig};

/// Optimisation settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainSettings {
    /// Full passes over the training rows.
    pub epochs: usize,
    /// Rows per step.
    pub batch_size: usize,
    /// Adam learning rate.
    pub learning_rate: f64,
    /// Seed of the initialisation and the shuffling.
    pub seed: u64,
    /// How the rate changes over the epochs (settings saved before this existed: constant).
    #[serde(default)]
    pub lr_schedule: LrSchedule,
    /// The per-row loss (the paper: L1; settings saved before this existed: L1).
    #[serde(default)]
    pub loss: Loss,
}

/// The per-row loss of a fit: the mean over the output dimensions of `|pred - y|` (L1) or of
/// `(pred - y)^2` (L2). A weighted L1 fit's optimum is a weighted median of the labels, where
/// down-weighting a local minority of rows changes nothing; a weighted L2 fit's is their
/// weighted mean, which every weight moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Loss {
    /// Mean absolute error (the paper's).
    #[default]
    L1,
    /// Mean squared error.
    L2,
}

impl Loss {
    /// Both, L1 first.
    pub const ALL: [Self; 2] = [Self::L1, Self::L2];

    /// "l1" or "l2".
    pub fn as_str(self) -> &'static str {
        match self {
            Self::L1 => "l1",
            Self::L2 => "l2",
        }
    }

    /// Parse "l1" or "l2".
    pub fn parse(text: &str) -> LearningResult<Self> {
        match text.trim() {
            "l1" | "L1" => Ok(Self::L1),
            "l2" | "L2" => Ok(Self::L2),
            other => Err(LearningError::InvalidSetting {
                field: "loss".into(),
                reason: format!("unknown loss `{other}` (use l1 or l2)"),
            }),
        }
    }

    /// The loss of one difference.
    pub fn of(self, d: f64) -> f64 {
        match self {
            Self::L1 => d.abs(),
            Self::L2 => d * d,
        }
    }
}

impl std::fmt::Display for Loss {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Default for TrainSettings {
    /// The paper's optimiser settings (Adam, learning rate 1e-3, batch 256, constant rate) for
    /// 100 epochs from seed 0; presets name their epochs and seed.
    fn default() -> Self {
        Self {
            epochs: 100,
            batch_size: 256,
            learning_rate: 1e-3,
            seed: 0,
            lr_schedule: LrSchedule::Constant,
            loss: Loss::L1,
        }
    }
}

/// The learning rate over the epochs.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum LrSchedule {
    /// `learning_rate` throughout (the paper gives no schedule).
    #[default]
    Constant,
    /// Half a cosine from `learning_rate` in the first epoch down to
    /// `final_fraction * learning_rate` in the last.
    Cosine {
        /// The last epoch's rate as a fraction of the first's, in (0, 1].
        final_fraction: f64,
    },
}

impl LrSchedule {
    /// The rate of 1-based `epoch` of `epochs`, starting from `base`.
    pub fn rate(self, base: f64, epoch: usize, epochs: usize) -> f64 {
        match self {
            Self::Constant => base,
            Self::Cosine { final_fraction } => {
                let progress = if epochs > 1 {
                    (epoch.saturating_sub(1)) as f64 / (epochs - 1) as f64
                } else {
                    0.0
                };
                let low = base * final_fraction;
                low + 0.5 * (base - low) * (1.0 + (std::f64::consts::PI * progress).cos())
            }
        }
    }
}

impl TrainSettings {
    /// Check the settings.
    pub fn validate(&self) -> LearningResult<()> {
        let bad = |field: &str, reason: &str| {
            Err(LearningError::InvalidSetting {
                field: field.into(),
                reason: reason.into(),
            })
        };
        if self.epochs == 0 {
            return bad("epochs", "must be at least 1");
        }
        if self.batch_size == 0 {
            return bad("batch_size", "must be at least 1");
        }
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return bad("learning_rate", "must be a positive number");
        }
        if let LrSchedule::Cosine { final_fraction } = self.lr_schedule
            && !(final_fraction > 0.0 && final_fraction <= 1.0)
        {
            return bad("lr_schedule.final_fraction", "must be in (0, 1]");
        }
        Ok(())
    }
}

/// Held while a fit seeds the device and draws its initial weights.
static INIT_LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// One epoch's numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpochReport {
    /// 1-based epoch.
    pub epoch: usize,
    /// Of how many.
    pub epochs: usize,
    /// Mean training loss of the epoch.
    pub train_loss: f64,
    /// Mean validation L1 (normalised units).
    pub val_loss: f64,
    /// True when this epoch is the best so far (and so the kept checkpoint).
    pub is_best: bool,
}

/// What an epoch callback tells the training loop: go on, or stop after this epoch (the fit
/// then returns [`LearningError::Cancelled`] and no model).
pub type EpochControl = std::ops::ControlFlow<()>;

/// An epoch callback that watches nothing and never stops the training.
pub fn keep_training(_: &EpochReport) -> EpochControl {
    EpochControl::Continue(())
}

/// What training did.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrainHistory {
    /// Every epoch.
    pub epochs: Vec<EpochReport>,
    /// Epoch of the kept checkpoint.
    pub best_epoch: usize,
    /// Its validation loss.
    pub best_val_loss: f64,
    /// Training steps taken.
    pub steps: usize,
    /// Wall time, seconds.
    pub wall_secs: f64,
    /// The kept epoch's validation loss with every row at weight 1 (the `best_val_loss` of a
    /// weighted fit is weighted); set by policy fits, `None` elsewhere.
    #[serde(default)]
    pub kept_val_loss_unweighted: Option<f64>,
}

/// Train `config` on `train` with per-row weights (`None`: all 1), keeping the checkpoint with
/// the lowest validation L1 (unweighted). The loss is `mean_rows(w * mean_dims |pred - y|)`.
pub fn fit(
    config: &MlpConfig,
    train: &Samples,
    train_weights: Option<&[f32]>,
    val: &Samples,
    settings: &TrainSettings,
    device: &Device,
    on_epoch: &mut dyn FnMut(&EpochReport) -> EpochControl,
) -> LearningResult<(Mlp, TrainHistory)> {
    let job = WeightedFit {
        train_weights,
        ..WeightedFit::new(config, train, val, settings)
    };
    fit_weighted(&job, device, on_epoch)
}

fn check_weights(w: Option<&[f32]>, rows: usize, what: &str) -> LearningResult<()> {
    if let Some(w) = w {
        if w.len() != rows {
            return Err(LearningError::Dimension {
                what: format!("{what} weights"),
                expected: rows,
                got: w.len(),
            });
        }
        if w.iter().any(|v| !v.is_finite() || *v < 0.0) {
            return Err(LearningError::InvalidSetting {
                field: format!("{what} weights"),
                reason: "must be finite and non-negative".into(),
            });
        }
        if w.iter().all(|v| *v == 0.0) {
            return Err(LearningError::NotEnoughData(format!(
                "every {what} weight is zero"
            )));
        }
    }
    Ok(())
}

/// One weighted fit: the network, the rows with their optional weights, the schedule and
/// the optimiser (see [`fit_weighted`]).
#[derive(Debug, Clone)]
pub struct WeightedFit<'a> {
    /// The network to train.
    pub config: &'a MlpConfig,
    /// Training rows.
    pub train: &'a Samples,
    /// Per-row training weights (`None`: all 1).
    pub train_weights: Option<&'a [f32]>,
    /// Validation rows.
    pub val: &'a Samples,
    /// Per-row validation weights (`None`: the unweighted L1 picks the checkpoint).
    pub val_weights: Option<&'a [f32]>,
    /// Epochs, batch size, learning rate, seed.
    pub settings: &'a TrainSettings,
    /// The optimiser (the paper: Adam with burn's defaults; the rate comes from `settings`).
    pub adam: AdamConfig,
    /// Which epoch's weights the fit returns.
    pub checkpoint: Checkpoint,
}

/// Which epoch's weights a fit returns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Checkpoint {
    /// The epoch with the lowest validation loss (weighted when validation weights are given).
    #[default]
    BestValidation,
    /// The last epoch, whatever the validation loss (a selection that sees neither weights nor
    /// validation rows: the weighting experiment's arms all use it).
    LastEpoch,
}

impl<'a> WeightedFit<'a> {
    /// An unweighted fit of `config` with Adam's defaults.
    pub fn new(
        config: &'a MlpConfig,
        train: &'a Samples,
        val: &'a Samples,
        settings: &'a TrainSettings,
    ) -> Self {
        Self {
            config,
            train,
            train_weights: None,
            val,
            val_weights: None,
            settings,
            adam: AdamConfig::new(),
            checkpoint: Checkpoint::BestValidation,
        }
    }
}

/// [`fit`] with validation weights as well: the kept checkpoint has the lowest weighted
/// validation L1, `sum(w * mean_dims |pred - y|) / sum(w)` (the weighted methods of the paper
/// select their checkpoint on the loss they optimise). `on_epoch` sees every epoch and may stop
/// the training (a cancel): then the result is [`LearningError::Cancelled`].
pub fn fit_weighted(
    job: &WeightedFit<'_>,
    device: &Device,
    on_epoch: &mut dyn FnMut(&EpochReport) -> EpochControl,
) -> LearningResult<(Mlp, TrainHistory)> {
    let WeightedFit {
        config,
        train,
        train_weights,
        val,
        val_weights,
        settings,
        ref adam,
        checkpoint,
    } = *job;
    settings.validate()?;
    check_weights(val_weights, val.len(), "validation")?;
    check_dims(config, train, "training")?;
    check_dims(config, val, "validation")?;
    if train.is_empty() || val.is_empty() {
        return Err(LearningError::NotEnoughData(format!(
            "{} training and {} validation rows",
            train.len(),
            val.len()
        )));
    }
    check_weights(train_weights, train.len(), "training")?;
    let start = std::time::Instant::now();
    let ad = device.clone().autodiff();
    let mut model = {
        // The device's random generator is shared by every thread of the process: seed and
        // draw the initial weights under one lock so that fits running side by side (the app's
        // training thread, parallel tests) each get the initialisation of their own seed.
        // burn draws a parameter's values when it is first used, so one forward pass here
        // makes every layer draw its values inside the lock.
        let _init = INIT_LOCK
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        device.seed(settings.seed);
        let model = config.init(&ad);
        let _ = model.forward(Tensor::<2>::zeros([1, config.input_dim], &ad));
        model
    };
    let mut optim = crate::fused_adam::adam_optimizer(adam, device);
    let ad = &ad;
    let num_params = config.num_params();
    let threads = crate::threads::TrainThreads::for_model(num_params);
    log::debug!(
        "training {num_params} parameters on {} CPU thread(s) of the backend",
        threads.threads()
    );
    let mut rng = rand::rngs::StdRng::seed_from_u64(settings.seed ^ 0x5EED);
    let mut order: Vec<usize> = (0..train.len()).collect();
    let mut history = TrainHistory {
        best_val_loss: f64::INFINITY,
        ..TrainHistory::default()
    };
    let mut best = model.valid();
    for epoch in 1..=settings.epochs {
        let learning_rate = settings
            .lr_schedule
            .rate(settings.learning_rate, epoch, settings.epochs);
        order.shuffle(&mut rng);
        let (order, optim) = (&order, &mut optim);
        let (trained, train_loss, steps) = threads.run(move || {
            train_epoch(
                model,
                optim,
                order,
                train,
                train_weights,
                (settings.batch_size, settings.loss),
                learning_rate,
                ad,
            )
        });
        model = trained;
        history.steps += steps;
        let snapshot = model.valid();
        let val_loss = threads.run(|| match (val_weights, settings.loss) {
            (Some(w), loss) => weighted_loss(&snapshot, val, w, loss, device),
            (None, Loss::L1) => {
                mean_l1(&snapshot, val, device).map(|l| l.iter().sum::<f64>() / val.target_dim as f64)
            }
            (None, loss) => mean_loss(&snapshot, val, loss, device),
        })?;
        let is_best = match checkpoint {
            Checkpoint::BestValidation => val_loss < history.best_val_loss,
            Checkpoint::LastEpoch => true,
        };
        if is_best {
            history.best_val_loss = val_loss;
            history.best_epoch = epoch;
            best = snapshot;
        }
        let report = EpochReport {
            epoch,
            epochs: settings.epochs,
            train_loss,
            val_loss,
            is_best,
        };
        let control = on_epoch(&report);
        history.epochs.push(report);
        if control.is_break() {
            return Err(LearningError::Cancelled {
                after_epoch: epoch,
                epochs: settings.epochs,
            });
        }
    }
    history.wall_secs = start.elapsed().as_secs_f64();
    Ok((best, history))
}

/// One pass over the training rows in `order`, a step per batch: the model after it, the mean
/// (weighted) L1 loss over the pass's rows and the number of steps.
#[allow(clippy::too_many_arguments)]
fn train_epoch(
    mut model: Mlp,
    optim: &mut ModuleOptimizer,
    order: &[usize],
    train: &Samples,
    train_weights: Option<&[f32]>,
    (batch_size, loss_kind): (usize, Loss),
    learning_rate: f64,
    ad: &Device,
) -> (Mlp, f64, usize) {
    let mut loss_sum: Option<Tensor<1>> = None;
    let mut rows = 0usize;
    let mut steps = 0usize;
    for chunk in order.chunks(batch_size) {
        let (x, y) = train.gather(chunk);
        let b = chunk.len();
        let x = Tensor::<2>::from_data(TensorData::new(x, [b, train.input_dim]), ad);
        let y = Tensor::<2>::from_data(TensorData::new(y, [b, train.target_dim]), ad);
        let diff = model.forward(x) - y;
        let per_row = match loss_kind {
            Loss::L1 => diff.abs(),
            Loss::L2 => diff.clone() * diff,
        }
        .mean_dim(1); // [b, 1]
        let loss = match train_weights {
            Some(w) => {
                let w: Vec<f32> = chunk.iter().map(|&i| w[i]).collect();
                let w = Tensor::<2>::from_data(TensorData::new(w, [b, 1]), ad);
                (per_row * w).mean()
            }
            None => per_row.mean(),
        };
        let detached = loss.clone().detach().mul_scalar(b as f32);
        loss_sum = Some(match loss_sum {
            Some(s) => s + detached,
            None => detached,
        });
        rows += b;
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        model = optim.step(learning_rate, model, grads);
        steps += 1;
    }
    let train_loss = loss_sum.map_or(0.0, |s| f64::from(s.into_scalar::<f32>())) / rows.max(1) as f64;
    (model, train_loss, steps)
}

fn check_dims(config: &MlpConfig, s: &Samples, what: &str) -> LearningResult<()> {
    if s.input_dim != config.input_dim {
        return Err(LearningError::Dimension {
            what: format!("{what} inputs"),
            expected: config.input_dim,
            got: s.input_dim,
        });
    }
    if s.target_dim != config.output_dim {
        return Err(LearningError::Dimension {
            what: format!("{what} targets"),
            expected: config.output_dim,
            got: s.target_dim,
        });
    }
    Ok(())
}

/// Rows per forward pass when evaluating.
const EVAL_CHUNK: usize = 4096;

/// Run a (validation-mode) network on row-major inputs; returns row-major outputs.
pub fn predict(model: &Mlp, inputs: &[f32], input_dim: usize, device: &Device) -> LearningResult<Vec<f32>> {
    let n = inputs.len() / input_dim.max(1);
    let mut out = Vec::new();
    for start in (0..n).step_by(EVAL_CHUNK) {
        let end = (start + EVAL_CHUNK).min(n);
        let x = Tensor::<2>::from_data(
            TensorData::new(
                inputs[start * input_dim..end * input_dim].to_vec(),
                [end - start, input_dim],
            ),
            device,
        );
        let y = model.forward(x).into_data();
        let rows = y.try_into_vec::<f32>().map_err(|e| {
            LearningError::Backend(format!("reading the network's output back failed: {e:?}"))
        })?;
        out.extend(rows);
    }
    Ok(out)
}

/// Mean absolute error per output dimension (normalised units).
pub fn mean_l1(model: &Mlp, s: &Samples, device: &Device) -> LearningResult<Vec<f64>> {
    let pred = predict(model, &s.inputs, s.input_dim, device)?;
    let d = s.target_dim;
    let mut sum = vec![0.0_f64; d];
    for (i, (p, t)) in pred.iter().zip(&s.targets).enumerate() {
        sum[i % d] += f64::from((p - t).abs());
    }
    let n = s.len().max(1) as f64;
    Ok(sum.iter().map(|v| v / n).collect())
}

/// Weighted mean L1: `sum_rows(w * mean_dims |pred - y|) / sum(w)` (normalised units).
pub fn weighted_l1(model: &Mlp, s: &Samples, weights: &[f32], device: &Device) -> LearningResult<f64> {
    weighted_loss(model, s, weights, Loss::L1, device)
}

/// Weighted mean loss: `sum_rows(w * mean_dims loss(pred - y)) / sum(w)` (normalised units).
pub fn weighted_loss(
    model: &Mlp,
    s: &Samples,
    weights: &[f32],
    loss: Loss,
    device: &Device,
) -> LearningResult<f64> {
    let pred = predict(model, &s.inputs, s.input_dim, device)?;
    Ok(weighted_loss_of(&pred, &s.targets, s.target_dim, weights, loss))
}

/// The unweighted mean loss over every row (normalised units).
pub fn mean_loss(model: &Mlp, s: &Samples, loss: Loss, device: &Device) -> LearningResult<f64> {
    weighted_loss(model, s, &vec![1.0; s.len()], loss, device)
}

/// The weighted L1 of predictions against targets (row-major, `dim` values per row).
pub fn weighted_l1_of(pred: &[f32], targets: &[f32], dim: usize, weights: &[f32]) -> f64 {
    weighted_loss_of(pred, targets, dim, weights, Loss::L1)
}

/// The weighted mean `loss` of predictions against targets (row-major, `dim` values per row).
pub fn weighted_loss_of(pred: &[f32], targets: &[f32], dim: usize, weights: &[f32], loss: Loss) -> f64 {
    let mut num = 0.0_f64;
    let mut den = 0.0_f64;
    for ((p, t), w) in pred.chunks(dim).zip(targets.chunks(dim)).zip(weights) {
        let row: f64 = p
            .iter()
            .zip(t)
            .map(|(a, b)| loss.of(f64::from(a - b)))
            .sum::<f64>()
            / dim as f64;
        num += f64::from(*w) * row;
        den += f64::from(*w);
    }
    if den > 0.0 { num / den } else { f64::NAN }
}
