//! Training speed, measured the way the workspace's `idm_train_step` bench and the GPU check
//! (`fabco gpu-check`) report it: the production training loop (`train::fit`) on random rows
//! in [0, 1], batch 256, Adam, L1, one warm-up epoch (which absorbs wgpu's autotuning), then one
//! timed epoch of a fixed number of steps.

use rand::{Rng, SeedableRng};

use crate::backend::SelectedBackend;
use crate::data::Samples;
use crate::error::LearningResult;
use crate::mlp::MlpConfig;
use crate::train::{TrainSettings, fit, keep_training};

/// Rows per step.
pub const BATCH_ROWS: usize = 256;

/// `rows` random rows of `input_dim` inputs and `target_dim` targets in [0, 1], from `seed`.
pub fn random_samples(rows: usize, input_dim: usize, target_dim: usize, seed: u64) -> Samples {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut s = Samples::new(input_dim, target_dim);
    s.inputs = (0..rows * input_dim).map(|_| rng.random::<f32>()).collect();
    s.targets = (0..rows * target_dim).map(|_| rng.random::<f32>()).collect();
    s
}

/// Training steps per second of `config` on `backend`: `warmup` steps, then `steps` timed.
pub fn train_steps_per_sec(
    config: &MlpConfig,
    backend: &SelectedBackend,
    steps: usize,
    warmup: usize,
) -> LearningResult<f64> {
    let val = random_samples(BATCH_ROWS, config.input_dim, config.output_dim, 9);
    let settings = TrainSettings {
        epochs: 1,
        batch_size: BATCH_ROWS,
        ..TrainSettings::default()
    };
    // One epoch over `steps` batches of fresh rows: the warm-up, then the timed one.
    let epoch = |steps: usize, seed: u64| {
        let rows = random_samples(
            BATCH_ROWS * steps.max(1),
            config.input_dim,
            config.output_dim,
            seed,
        );
        fit(
            config,
            &rows,
            None,
            &val,
            &settings,
            &backend.device,
            &mut keep_training,
        )
    };
    epoch(warmup, 1)?;
    let (_, history) = epoch(steps, 2)?;
    Ok(history.steps as f64 / history.wall_secs)
}
