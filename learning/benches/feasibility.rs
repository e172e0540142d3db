//! Benchmark: feasibility of a 50-step and a 500-step demonstration (one batched IDM pass and
//! one FDM pass) on the CPU backend, for the `quick` networks (256-256-256) and the paper's
//! (256-1024-2048-1024-256). Target: well under one 60 Hz frame (16.7 ms) for 50 steps.
//!
//! `cargo bench -p fabco-learning --bench feasibility` (criterion). The models are trained for
//! one epoch on a little random motion first: the timing does not depend on the weights.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use fabco_hw::{BenchConfig, RandomMotion, sim_bench};
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::collect::collect_random_motion;
use fabco_learning::dynamics::{DynamicsSettings, FdmTarget};
use fabco_learning::keep_training;
use fabco_learning::pipeline::PoseSequence;
use fabco_learning::presets::PAPER_DYNAMICS_HIDDEN;
use fabco_learning::{
    DynamicsKind, DynamicsModel, FeasibilitySettings, Scorer, TrainSettings, score_demonstration,
};

fn bench_feasibility(c: &mut Criterion) {
    let cfg = BenchConfig::default_sim();
    let mut arm = sim_bench(&cfg).expect("sim");
    let data =
        collect_random_motion(&mut arm, &RandomMotion::new(&cfg), 24, 1, &mut |_| {}).expect("collect");
    let (train, val) = data.split(0.2, 0).expect("split");
    let cpu = backend::select(BackendChoice::Cpu).expect("cpu");
    // A 500-step sequence: ten robot trajectories back to back.
    let long: Vec<[f64; 6]> = data
        .trajectories
        .iter()
        .take(10)
        .flat_map(|t| t.poses.clone())
        .collect();
    let short: Vec<[f64; 6]> = long[..50].to_vec();
    let mut group = c.benchmark_group("feasibility_cpu");
    group.sample_size(20);
    for (name, hidden) in [
        ("quick_256x3", vec![256, 256, 256]),
        ("paper", PAPER_DYNAMICS_HIDDEN.to_vec()),
    ] {
        let settings = |seed| DynamicsSettings {
            hidden: hidden.clone(),
            train: TrainSettings {
                epochs: 1,
                seed,
                ..TrainSettings::default()
            },
            fdm_target: FdmTarget::Delta,
            idm_input: fabco_learning::IdmInput::FdResidual,
            control_period_secs: fabco_learning::dynamics::default_control_period_secs(),
        };
        let idm = DynamicsModel::train(
            DynamicsKind::Idm,
            &train,
            &val,
            &settings(1),
            &cpu,
            &mut keep_training,
        )
        .expect("idm");
        let fdm = DynamicsModel::train(
            DynamicsKind::Fdm,
            &train,
            &val,
            &settings(2),
            &cpu,
            &mut keep_training,
        )
        .expect("fdm");
        let scorer = Scorer::new(idm, fdm, FeasibilitySettings::default()).expect("scorer");
        for (steps, seq) in [(50, &short), (500, &long)] {
            group.bench_with_input(BenchmarkId::new(name, steps), seq, |b, seq| {
                b.iter(|| {
                    score_demonstration(
                        &scorer,
                        PoseSequence {
                            poses: seq,
                            tracked: None,
                        },
                    )
                    .expect("score")
                });
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench_feasibility);
criterion_main!(benches);
