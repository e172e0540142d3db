//! Training, storing and loading models; both backends.

use burn::tensor::Device;
use fabco_hw::{BenchConfig, RandomMotion, sim_bench};
use fabco_learning::backend::{self, BackendChoice, BackendKind};
use fabco_learning::dynamics::{DynamicsSettings, FdmTarget, model_paths};
use fabco_learning::keep_training;
use fabco_learning::train::{TrainSettings, fit};
use fabco_learning::{DynamicsKind, DynamicsModel, MlpConfig, RobotDataset, Samples};

fn small_data(n: usize) -> RobotDataset {
    let cfg = BenchConfig::default_sim();
    let mut arm = sim_bench(&cfg).expect("sim");
    fabco_learning::collect::collect_random_motion(&mut arm, &RandomMotion::new(&cfg), n, 11, &mut |_| {})
        .expect("collect")
}

fn tiny_settings(epochs: usize) -> DynamicsSettings {
    DynamicsSettings {
        hidden: vec![16, 16],
        train: TrainSettings {
            epochs,
            batch_size: 64,
            seed: 3,
            ..TrainSettings::default()
        },
        fdm_target: FdmTarget::Delta,
        idm_input: fabco_learning::IdmInput::FdResidual,
        control_period_secs: fabco_learning::dynamics::default_control_period_secs(),
    }
}

fn cpu() -> fabco_learning::SelectedBackend {
    backend::select(BackendChoice::Cpu).expect("cpu")
}

#[test]
fn save_and_load_give_the_same_predictions() {
    let data = small_data(6);
    let (tr, va) = data.split(0.34, 0).expect("split");
    let b = cpu();
    let dir = tempfile::tempdir().expect("tmp");
    for kind in [DynamicsKind::Idm, DynamicsKind::Fdm] {
        let m =
            DynamicsModel::train(kind, &tr, &va, &tiny_settings(2), &b, &mut keep_training).expect("train");
        m.save(dir.path()).expect("save");
        let back = DynamicsModel::load(dir.path(), kind, &b.device).expect("load");
        assert_eq!(back.meta, m.meta);
        let e1 = m.evaluate(&va).expect("eval");
        let e2 = back.evaluate(&va).expect("eval");
        assert_eq!(e1, e2);
    }
}

#[test]
fn loading_bad_models_is_a_clear_error() {
    let data = small_data(4);
    let (tr, va) = data.split(0.25, 0).expect("split");
    let b = cpu();
    let dir = tempfile::tempdir().expect("tmp");
    let m = DynamicsModel::train(
        DynamicsKind::Idm,
        &tr,
        &va,
        &tiny_settings(1),
        &b,
        &mut keep_training,
    )
    .expect("train");
    m.save(dir.path()).expect("save");
    let (record, meta) = model_paths(dir.path(), DynamicsKind::Idm);

    // Metadata claiming other widths than the record holds: a shape mismatch.
    let text = std::fs::read_to_string(&meta).expect("read");
    let mut json: serde_json::Value = serde_json::from_str(&text).expect("json");
    json["mlp"]["hidden"] = serde_json::json!([32, 16]);
    std::fs::write(&meta, json.to_string()).expect("write");
    let e = DynamicsModel::load(dir.path(), DynamicsKind::Idm, &b.device)
        .unwrap_err()
        .to_string();
    assert!(e.contains("idm.bpk"), "{e}");

    // A corrupt record.
    std::fs::write(&meta, &text).expect("restore");
    std::fs::write(&record, b"not a burnpack file at all").expect("corrupt");
    let e = DynamicsModel::load(dir.path(), DynamicsKind::Idm, &b.device)
        .unwrap_err()
        .to_string();
    assert!(e.contains("idm.bpk"), "{e}");

    // Corrupt metadata, and asking for the wrong kind.
    std::fs::write(&meta, "{ truncated").expect("corrupt");
    let e = DynamicsModel::load(dir.path(), DynamicsKind::Idm, &b.device)
        .unwrap_err()
        .to_string();
    assert!(e.contains("idm.json"), "{e}");
    assert!(DynamicsModel::load(dir.path(), DynamicsKind::Fdm, &b.device).is_err());
}

#[test]
fn wrong_dimensions_are_rejected() {
    let config = MlpConfig {
        input_dim: 4,
        hidden: vec![8],
        output_dim: 2,
        sigmoid_output: true,
    };
    let mut s = Samples::new(3, 2);
    s.inputs = vec![0.0; 6];
    s.targets = vec![0.0; 4];
    let settings = tiny_settings(1).train;
    let e = fit(
        &config,
        &s,
        None,
        &s,
        &settings,
        &Device::flex(),
        &mut keep_training,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("expected 4, got 3"), "{e}");
}

/// `n` rows of a smooth 3 -> 2 map and a small network for it.
fn smooth_rows(n: usize) -> (MlpConfig, Samples) {
    let config = MlpConfig {
        input_dim: 3,
        hidden: vec![8],
        output_dim: 2,
        sigmoid_output: true,
    };
    let mut s = Samples::new(3, 2);
    for i in 0..n {
        let x = i as f32 / n as f32;
        s.inputs.extend([x, 1.0 - x, x * x]);
        s.targets.extend([0.5 * x + 0.2, 0.8 - 0.3 * x]);
    }
    (config, s)
}

#[test]
fn all_ones_weights_train_exactly_like_no_weights() {
    let (config, s) = smooth_rows(200);
    let settings = tiny_settings(3).train;
    let ones = vec![1.0_f32; s.len()];
    let (_, a) = fit(
        &config,
        &s,
        None,
        &s,
        &settings,
        &Device::flex(),
        &mut keep_training,
    )
    .expect("fit");
    let (_, b) = fit(
        &config,
        &s,
        Some(&ones),
        &s,
        &settings,
        &Device::flex(),
        &mut keep_training,
    )
    .expect("fit");
    for (x, y) in a.epochs.iter().zip(&b.epochs) {
        assert!((x.train_loss - y.train_loss).abs() < 1e-6, "{x:?} {y:?}");
        assert!((x.val_loss - y.val_loss).abs() < 1e-6, "{x:?} {y:?}");
    }
    // Training reduced the loss.
    assert!(a.best_val_loss < a.epochs[0].val_loss || a.best_epoch > 1);
}

/// The wgpu backend really runs (on lavapipe in CI, a GPU elsewhere): it trains a tiny model
/// and agrees with the CPU backend on the predictions of the same weights.
#[test]
fn wgpu_backend_trains_and_matches_cpu() {
    let adapters = backend::adapters();
    assert!(
        !adapters.is_empty(),
        "no wgpu adapter: install mesa-vulkan-drivers (scripts/test does) to run the wgpu path"
    );
    let gpu = backend::select(BackendChoice::Wgpu).expect("wgpu");
    assert_eq!(gpu.kind, BackendKind::Wgpu);
    let data = small_data(4);
    let (tr, va) = data.split(0.25, 0).expect("split");
    let mut settings = tiny_settings(1);
    settings.hidden = vec![8];
    settings.train.batch_size = 128;
    let m = DynamicsModel::train(DynamicsKind::Fdm, &tr, &va, &settings, &gpu, &mut keep_training)
        .expect("train on wgpu");
    assert!(m.meta.history.best_val_loss.is_finite());
    let dir = tempfile::tempdir().expect("tmp");
    m.save(dir.path()).expect("save");
    let on_cpu = DynamicsModel::load(dir.path(), DynamicsKind::Fdm, &Device::flex()).expect("load cpu");
    let on_gpu = DynamicsModel::load(dir.path(), DynamicsKind::Fdm, &gpu.device).expect("load wgpu");
    let a = on_cpu.evaluate(&va).expect("eval");
    let b = on_gpu.evaluate(&va).expect("eval");
    for k in 0..6 {
        assert!(
            (a.l1_normalized[k] - b.l1_normalized[k]).abs() < 1e-4,
            "{a:?} {b:?}"
        );
    }
}

/// Held-out mean absolute IDM error in mm/s over the three linear axes.
fn idm_linear_mae_mmps(input: fabco_learning::IdmInput, data: &RobotDataset) -> f64 {
    let (tr, va) = data.split(0.25, 0).expect("split");
    let mut settings = tiny_settings(8);
    settings.hidden = vec![64, 64];
    settings.idm_input = input;
    let m = DynamicsModel::train(DynamicsKind::Idm, &tr, &va, &settings, &cpu(), &mut keep_training)
        .expect("train");
    let mae = m.evaluate(&va).expect("eval").mae_mm_deg();
    (mae[0] + mae[1] + mae[2]) / 3.0
}

#[test]
fn the_reparametrised_idm_beats_the_literal_one_on_the_same_data() {
    use fabco_learning::IdmInput;
    let data = small_data(40);
    let literal = idm_linear_mae_mmps(IdmInput::Literal, &data);
    let differences = idm_linear_mae_mmps(IdmInput::Differences, &data);
    let residual = idm_linear_mae_mmps(IdmInput::FdResidual, &data);
    eprintln!(
        "held-out IDM MAE (mm/s): literal {literal:.1}, differences {differences:.1}, fd-residual {residual:.1}"
    );
    // Measured at these sizes (40 trajectories, 64-64, 8 epochs): literal 78.5, differences 37.0,
    // fd-residual 10.3 mm/s. The assertions keep wide slack (for other float orders).
    assert!(
        differences < 0.8 * literal,
        "differences {differences} vs literal {literal}"
    );
    assert!(
        residual < 0.5 * literal,
        "fd-residual {residual} vs literal {literal}"
    );
}

#[test]
fn the_fused_adam_follows_burns_adam_step_for_step() {
    use burn::optim::{AdamConfig, decay::WeightDecayConfig};
    use fabco_learning::fused_adam::FusedAdam;
    use fabco_learning::train::{WeightedFit, fit_weighted};
    let data = small_data(6);
    let (tr, va) = data.split(0.34, 0).expect("split");
    let mut norm = fabco_learning::dynamics::Normalization::fit(&tr).expect("norm");
    norm.fd_residual = None;
    let s_tr =
        fabco_learning::dynamics::idm_samples(&tr, &norm, fabco_learning::IdmInput::Literal).expect("rows");
    let s_va =
        fabco_learning::dynamics::idm_samples(&va, &norm, fabco_learning::IdmInput::Literal).expect("rows");
    let config = MlpConfig {
        input_dim: 18,
        hidden: vec![32, 16],
        output_dim: 6,
        sigmoid_output: true,
    };
    let mut settings = tiny_settings(3).train;
    settings.batch_size = 32;
    let b = cpu();
    assert!(
        b.device == Device::flex(),
        "the CPU backend, where training fuses Adam"
    );
    let fused = AdamConfig::new();
    assert!(
        FusedAdam::from_config(&fused).is_some(),
        "defaults take the fused path"
    );
    // A zero weight decay is the same update but sends training through burn's Adam.
    let reference = AdamConfig::new().with_weight_decay(Some(WeightDecayConfig::new(0.0)));
    assert!(FusedAdam::from_config(&reference).is_none());
    let run = |adam: AdamConfig| {
        let job = WeightedFit {
            adam,
            ..WeightedFit::new(&config, &s_tr, &s_va, &settings)
        };
        let (_, h) = fit_weighted(&job, &b.device, &mut keep_training).expect("fit");
        h.epochs.iter().map(|e| e.val_loss).collect::<Vec<_>>()
    };
    let a = run(fused);
    let r = run(reference);
    for (x, y) in a.iter().zip(&r) {
        assert!(
            (x - y).abs() < 1e-4 * y.abs().max(1e-3),
            "fused {a:?} vs burn {r:?}"
        );
    }
    // And it learns: the validation loss falls.
    assert!(a[a.len() - 1] < a[0], "{a:?}");
}

#[test]
fn an_epoch_callback_that_stops_ends_the_fit_after_that_epoch_with_no_model() {
    let (config, s) = smooth_rows(64);
    let settings = tiny_settings(10).train;
    let mut seen = Vec::new();
    let e = fit(&config, &s, None, &s, &settings, &Device::flex(), &mut |r| {
        seen.push(r.epoch);
        if r.epoch == 3 {
            fabco_learning::EpochControl::Break(())
        } else {
            fabco_learning::EpochControl::Continue(())
        }
    })
    .unwrap_err();
    assert_eq!(seen, vec![1, 2, 3]);
    assert!(
        matches!(
            e,
            fabco_learning::LearningError::Cancelled {
                after_epoch: 3,
                epochs: 10
            }
        ),
        "{e}"
    );
}

#[test]
fn the_fused_adam_flushes_decaying_moments_to_zero_instead_of_subnormals() {
    use burn::optim::{AdamConfig, Optimizer};
    use burn::tensor::{Tensor, TensorData};
    use fabco_learning::fused_adam::FusedAdam;
    let adam = FusedAdam::from_config(&AdamConfig::new()).expect("plain Adam");
    let device = Device::flex();
    let t = |v: Vec<f32>| Tensor::<1>::from_data(TensorData::new(v, [2]), &device);
    let read = |x: Tensor<1>| x.into_data().try_into_vec::<f32>().expect("f32");
    // Parameter 0 has a zero gradient (a dead unit) after one real step; parameter 1 a steady one.
    let (mut p, mut state) = adam.step(1e-3, t(vec![0.5, 0.5]), t(vec![1e-3, 0.2]), None);
    let mut reached_zero = false;
    for _ in 0..2000 {
        let (q, s) = adam.step(1e-3, p, t(vec![0.0, 0.2]), state);
        let s = s.expect("state");
        let (m, v) = (read(s.moment_1.clone()), read(s.moment_2.clone()));
        for x in m.iter().chain(&v) {
            assert!(*x == 0.0 || x.is_normal(), "a moment went subnormal: {x:e}");
        }
        reached_zero |= m[0] == 0.0;
        assert!(m[1].is_normal() && v[1].is_normal());
        p = q;
        state = Some(s);
    }
    assert!(
        reached_zero,
        "the dead unit's first moment decays to exactly zero"
    );
    assert!(read(p).iter().all(|x| x.is_finite()));
}
