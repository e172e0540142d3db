//! End to end on the simulated bench: collect random motion, train the IDM and the FDM
//! (a small configuration, seconds on a CPU), and check their accuracy on held-out
//! trajectories against the scale of the motion itself.

use fabco_hw::{BenchConfig, RandomMotion, sim_bench};
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::collect::collect_random_motion;
use fabco_learning::dynamics::{DynamicsSettings, FdmTarget};
use fabco_learning::{DynamicsKind, DynamicsModel, TrainSettings};

#[test]
fn dynamics_models_learn_the_simulated_arm() {
    let cfg = BenchConfig::default_sim();
    let mut arm = sim_bench(&cfg).expect("sim");
    let data =
        collect_random_motion(&mut arm, &RandomMotion::new(&cfg), 150, 5, &mut |_| {}).expect("collect");
    let (train, val) = data.split(0.2, 0).expect("split");
    let b = backend::select(BackendChoice::Cpu).expect("cpu");
    let settings = |seed| DynamicsSettings {
        hidden: vec![128, 128],
        train: TrainSettings {
            epochs: 25,
            batch_size: 256,
            learning_rate: 2e-3,
            seed,
        },
        fdm_target: FdmTarget::Delta,
    };
    let idm =
        DynamicsModel::train(DynamicsKind::Idm, &train, &val, &settings(1), &b, &mut |_| {}).expect("idm");
    let fdm =
        DynamicsModel::train(DynamicsKind::Fdm, &train, &val, &settings(2), &b, &mut |_| {}).expect("fdm");
    let ei = idm.evaluate(&val).expect("eval idm");
    let ef = fdm.evaluate(&val).expect("eval fdm");
    println!(
        "IDM MAE (mm/s, deg/s) {:?}\n  mean |a| {:?}\n  range {:?}",
        ei.mae_mm_deg(),
        ei.reference_mm_deg(),
        ei.range_physical
    );
    println!(
        "FDM MAE (mm, deg) {:?}\n  mean |step| {:?}",
        ef.mae_mm_deg(),
        ef.reference_mm_deg()
    );
    for k in 0..6 {
        // FDM: next-pose error well below the typical motion of one step.
        let ratio = ef.mae_physical[k] / ef.mean_abs_reference[k];
        assert!(
            ratio < FDM_MAX_ERROR_PER_STEP_MOTION,
            "FDM dim {k}: error/step = {ratio:.3}"
        );
        // IDM: action error well below the range of the actions.
        let ratio = ei.mae_physical[k] / ei.range_physical[k];
        assert!(
            ratio < IDM_MAX_ERROR_PER_RANGE,
            "IDM dim {k}: error/range = {ratio:.3}"
        );
    }
}

/// Thresholds picked from measurements (see the closing note of the foundation issue).
const FDM_MAX_ERROR_PER_STEP_MOTION: f64 = 0.35;
const IDM_MAX_ERROR_PER_RANGE: f64 = 0.10;
