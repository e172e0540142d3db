//! A small trained IDM and FDM on the simulated bench (seconds on a CPU), shared by the
//! end-to-end tests of the dynamics models and of the method.

use fabco_hw::{BenchConfig, RandomMotion, RobotTrajectory, sim_bench};
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::collect::collect_random_motion;
use fabco_learning::dynamics::{DynamicsSettings, FdmTarget};
use fabco_learning::keep_training;
use fabco_learning::{DynamicsKind, DynamicsModel, TrainSettings};

/// Models trained on the default simulated bench, with the held-out trajectories.
#[derive(Debug)]
pub struct SmallDynamics {
    /// The inverse dynamics model.
    pub idm: DynamicsModel,
    /// The forward dynamics model.
    pub fdm: DynamicsModel,
    /// Held-out robot trajectories (20 %).
    pub val: Vec<RobotTrajectory>,
}

/// Collect `trajectories` random-motion trajectories (seeded) and train 128-128 models for
/// 25 epochs on the CPU backend.
pub fn small_dynamics(trajectories: usize, seed: u64) -> SmallDynamics {
    let cfg = BenchConfig::default_sim();
    let mut arm = sim_bench(&cfg).expect("sim");
    let data = collect_random_motion(
        &mut arm,
        &RandomMotion::new(&cfg),
        trajectories,
        seed,
        &mut |_| {},
    )
    .expect("collect");
    let (train, val) = data.split(0.2, 0).expect("split");
    let b = backend::select(BackendChoice::Cpu).expect("cpu");
    let settings = |seed| DynamicsSettings {
        hidden: vec![128, 128],
        train: TrainSettings {
            epochs: 25,
            learning_rate: 2e-3,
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
        &b,
        &mut keep_training,
    )
    .expect("idm");
    let fdm = DynamicsModel::train(
        DynamicsKind::Fdm,
        &train,
        &val,
        &settings(2),
        &b,
        &mut keep_training,
    )
    .expect("fdm");
    SmallDynamics { idm, fdm, val }
}
