//! End to end on the simulated bench: collect random motion, train the IDM and the FDM
//! (a small configuration, seconds on a CPU), and check their accuracy on held-out
//! trajectories against the scale of the motion itself.

use fabco_tests::dynamics::{SmallDynamics, small_dynamics};

#[test]
fn dynamics_models_learn_the_simulated_arm() {
    let SmallDynamics { idm, fdm, val } = small_dynamics(150, 5);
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
