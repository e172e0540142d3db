//! Benchmark: training steps per second at batch 256 (Adam, L1) of the paper's IDM
//! (18-256-1024-2048-1024-256-6, ReLU, sigmoid) and of the policy network (12-256-128-6), and
//! the time of one feasibility forward pass (the IDM and the FDM over a 500-step sequence), on
//! every available backend. It times the production training loop (`train::fit`), one epoch of
//! N steps after a warm-up epoch (which absorbs wgpu autotuning).
//!
//! `cargo bench -p fabco-learning --bench idm_train_step [--no-default-features]` (without rayon)
//! Environment: `FABCO_BENCH_BACKENDS=cpu,wgpu` (default: cpu, plus wgpu when an adapter
//! exists), `FABCO_BENCH_STEPS` (default 20 on cpu, 10 on wgpu), `FABCO_BENCH_HIDDEN=256,1024,...`
//! (the IDM's widths), `FABCO_BENCH_MODELS=idm,policy,feasibility` (default: all three),
//! `FABCO_BENCH_MALLOC=default` (glibc's own allocator thresholds instead of the app's, see
//! `fabco_learning::malloc`), `FABCO_BENCH_POOL=N` (with `rayon`: run inside a rayon pool of N).
//! Compare with `scripts/bench_idm_torch.py` (the same steps and pass in PyTorch).

use fabco_learning::MlpConfig;
use fabco_learning::backend::{self, BackendChoice, BackendKind};
use fabco_learning::policy::PAPER_POLICY_HIDDEN;
use fabco_learning::presets::PAPER_DYNAMICS_HIDDEN;
use fabco_learning::speed::{random_samples, train_steps_per_sec};

fn steps_per_sec(config: &MlpConfig, choice: BackendChoice, steps: usize, warmup: usize) -> (f64, String) {
    let selected = backend::select(choice).expect("backend");
    let sps = train_steps_per_sec(config, &selected, steps, warmup).expect("train");
    (sps, selected.description)
}

/// Milliseconds of one forward pass of the IDM and one of the FDM (paper widths) over `rows`
/// rows, the networks' part of scoring a `rows`-step demonstration; the median of 20.
fn feasibility_pass_ms(hidden: &[usize], choice: BackendChoice, rows: usize) -> f64 {
    let selected = backend::select(choice).expect("backend");
    let nets: Vec<(MlpConfig, Vec<f32>)> = [18, 12]
        .into_iter()
        .map(|input_dim| {
            let config = MlpConfig {
                input_dim,
                hidden: hidden.to_vec(),
                output_dim: 6,
                sigmoid_output: true,
            };
            let x = random_samples(rows, input_dim, 6, 4).inputs;
            (config, x)
        })
        .collect();
    let models: Vec<_> = nets.iter().map(|(c, _)| c.init(&selected.device)).collect();
    let mut times = Vec::new();
    for k in 0..23 {
        let start = std::time::Instant::now();
        for ((c, x), m) in nets.iter().zip(&models) {
            fabco_learning::train::predict(m, x, c.input_dim, &selected.device).expect("forward");
        }
        if k >= 3 {
            times.push(start.elapsed().as_secs_f64() * 1e3);
        }
    }
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

fn main() {
    // The allocator settings the `fabco` binary uses; `FABCO_BENCH_MALLOC=default` keeps glibc's
    // own, to measure what they give.
    let malloc = if std::env::var("FABCO_BENCH_MALLOC").is_ok_and(|v| v == "default") {
        "glibc defaults".to_owned()
    } else {
        format!("{:?}", fabco_learning::malloc::keep_freed_memory_for_reuse())
    };
    println!("allocator thresholds: {malloc}");
    #[cfg(feature = "rayon")]
    if let Some(threads) = std::env::var("FABCO_BENCH_POOL")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        println!("inside a rayon pool of {threads}");
        return pool.install(main_body);
    }
    main_body();
}

fn main_body() {
    // `cargo bench` passes `--bench`; nothing else is parsed.
    let hidden: Vec<usize> = std::env::var("FABCO_BENCH_HIDDEN")
        .ok()
        .map(|s| s.split(',').filter_map(|v| v.trim().parse().ok()).collect())
        .unwrap_or_else(|| PAPER_DYNAMICS_HIDDEN.to_vec());
    let models: Vec<String> = std::env::var("FABCO_BENCH_MODELS")
        .unwrap_or_else(|_| "idm,policy,feasibility".into())
        .split(',')
        .map(|s| s.trim().to_owned())
        .collect();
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
    #[cfg(target_arch = "x86_64")]
    let avx512 = std::arch::is_x86_feature_detected!("avx512f");
    #[cfg(not(target_arch = "x86_64"))]
    let avx512 = false;
    println!(
        "burn features: simd {}, rayon {}, x86-v4 {} (this CPU has AVX-512F: {avx512})",
        cfg!(feature = "simd"),
        cfg!(feature = "rayon"),
        cfg!(feature = "x86-v4"),
    );
    for model in &models {
        let (input_dim, widths) = match model.as_str() {
            "idm" => (18, hidden.clone()),
            "policy" => (fabco_learning::policy::STATE_DIM, PAPER_POLICY_HIDDEN.to_vec()),
            "feasibility" => {
                for choice in &backends {
                    for rows in [50, 500] {
                        let ms = feasibility_pass_ms(&hidden, *choice, rows);
                        println!(
                            "feasibility_pass/{choice}/{rows}: {ms:.2} ms (IDM + FDM forward, widths {hidden:?})"
                        );
                    }
                }
                continue;
            }
            other => panic!("unknown model `{other}` (use idm, policy, feasibility)"),
        };
        let config = MlpConfig {
            input_dim,
            hidden: widths.clone(),
            output_dim: 6,
            sigmoid_output: true,
        };
        println!(
            "{model} {input_dim}-{}-6 ({} parameters), batch 256, Adam, L1",
            widths.iter().map(|h| h.to_string()).collect::<Vec<_>>().join("-"),
            config.num_params()
        );
        for choice in &backends {
            let is_cpu = matches!(backend::select(*choice).map(|s| s.kind), Ok(BackendKind::Cpu));
            let default_steps = match (is_cpu, model.as_str()) {
                (true, "idm") => 20,
                (true, _) => 200,
                (false, _) => 10,
            };
            let steps = std::env::var("FABCO_BENCH_STEPS")
                .ok()
                .and_then(|s| s.parse().ok())
                .unwrap_or(default_steps);
            let (sps, desc) = steps_per_sec(&config, *choice, steps, 3);
            println!("{model}_train_step/{choice}: {sps:.2} steps/s over {steps} steps on {desc}");
        }
    }
}
