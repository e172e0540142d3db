//! Benchmark: IDM training steps per second at batch 256 on the paper's architecture
//! (18-256-1024-2048-1024-256-6, ReLU, sigmoid, Adam, L1), on every available backend.
//! It times the production training loop (`train::fit`), one epoch of N steps after a
//! warm-up epoch (which absorbs wgpu autotuning).
//!
//! `cargo bench -p fabco-learning --bench idm_train_step`
//! Environment: `FABCO_BENCH_BACKENDS=cpu,wgpu` (default: cpu, plus wgpu when an adapter
//! exists), `FABCO_BENCH_STEPS` (default 20 on cpu, 10 on wgpu), `FABCO_BENCH_HIDDEN=256,1024,...`.
//! Compare with `scripts/bench_idm_torch.py` (the same step in PyTorch).

use fabco_learning::backend::{self, BackendChoice, BackendKind};
use fabco_learning::presets::PAPER_DYNAMICS_HIDDEN;
use fabco_learning::train::{TrainSettings, fit};
use fabco_learning::{MlpConfig, Samples};
use rand::{Rng, SeedableRng};

fn random_samples(rows: usize, input_dim: usize, target_dim: usize, seed: u64) -> Samples {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut s = Samples::new(input_dim, target_dim);
    s.inputs = (0..rows * input_dim).map(|_| rng.random::<f32>()).collect();
    s.targets = (0..rows * target_dim).map(|_| rng.random::<f32>()).collect();
    s
}

fn steps_per_sec(config: &MlpConfig, choice: BackendChoice, steps: usize, warmup: usize) -> (f64, String) {
    let selected = backend::select(choice).expect("backend");
    let batch = 256;
    let val = random_samples(batch, config.input_dim, config.output_dim, 9);
    let settings = TrainSettings {
        epochs: 1,
        batch_size: batch,
        learning_rate: 1e-3,
        seed: 0,
    };
    let warm = random_samples(batch * warmup, config.input_dim, config.output_dim, 1);
    fit(
        config,
        &warm,
        None,
        &val,
        &settings,
        &selected.device,
        &mut |_| {},
    )
    .expect("warm-up");
    let data = random_samples(batch * steps, config.input_dim, config.output_dim, 2);
    let (_, history) = fit(
        config,
        &data,
        None,
        &val,
        &settings,
        &selected.device,
        &mut |_| {},
    )
    .expect("train");
    (history.steps as f64 / history.wall_secs, selected.description)
}

fn main() {
    // `cargo bench` passes `--bench`; nothing else is parsed.
    let hidden: Vec<usize> = std::env::var("FABCO_BENCH_HIDDEN")
        .ok()
        .map(|s| s.split(',').filter_map(|v| v.trim().parse().ok()).collect())
        .unwrap_or_else(|| PAPER_DYNAMICS_HIDDEN.to_vec());
    let config = MlpConfig {
        input_dim: 18,
        hidden: hidden.clone(),
        output_dim: 6,
        sigmoid_output: true,
    };
    let backends: Vec<BackendChoice> = match std::env::var("FABCO_BENCH_BACKENDS") {
        Ok(list) => list
            .split(',')
            .map(|s| s.parse().expect("backend name"))
            .collect(),
        Err(_) => {
            let mut v = vec![BackendChoice::Cpu];
            if !backend::adapters().is_empty() {
                v.push(BackendChoice::Wgpu);
            }
            v
        }
    };
    println!(
        "IDM 18-{}-6 ({} parameters), batch 256, Adam, L1",
        hidden.iter().map(|h| h.to_string()).collect::<Vec<_>>().join("-"),
        config.num_params()
    );
    for choice in backends {
        let is_cpu = matches!(backend::select(choice).map(|s| s.kind), Ok(BackendKind::Cpu));
        let default_steps = if is_cpu { 20 } else { 10 };
        let steps = std::env::var("FABCO_BENCH_STEPS")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(default_steps);
        let (sps, desc) = steps_per_sec(&config, choice, steps, 3);
        println!("idm_train_step/{choice}: {sps:.2} steps/s over {steps} steps on {desc}");
    }
}
