//! On the `starter` preset's IDM/FDM (the smoke preset's are too weak: every row there scores
//! w 0.2-0.5, AUROC 0.5-0.76, measured), w finds the hand leaving the workspace, the jump and
//! the flick (AUROC >= 0.8), gives the wrist past its limit a mean w below 0.5, and does not
//! flag the feasible pause. The wrist's AUROC is lower (0.71 measured): its tag covers the
//! slow turn up to the limit too, rows that are still feasible.

use fabco_hw::BenchConfig;
use fabco_hw::sim::{HabitKind, InjectionPhase, ParticipantConfig};
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::experiment::{DetectionSettings, habit_detection};
use fabco_learning::pipeline::{DynamicsBuild, Silent, build_dynamics_set};
use fabco_learning::{DynamicsPreset, FeasibilitySettings, Scorer};

/// IDM/FDM of `preset` trained by the pipeline, as a feasibility model.
fn scorer(bench: &BenchConfig, preset: DynamicsPreset) -> Scorer {
    let cpu = backend::select(BackendChoice::Cpu).expect("cpu");
    let build = DynamicsBuild {
        preset,
        collection_seed: 0,
        split_seed: 0,
    };
    let set = build_dynamics_set(bench, &build, &cpu, &mut Silent).expect("dynamics");
    Scorer::new(set.idm, set.fdm, FeasibilitySettings::default()).expect("scorer")
}

#[test]
fn spatial_habits_score_low_w_and_pauses_do_not() {
    let bench = BenchConfig::default_sim();
    let preset = DynamicsPreset::by_name("starter")
        .expect("preset")
        .with_control_period(bench.arm.control_period_secs);
    let scorer = scorer(&bench, preset);
    // Every habit in the approach, at the default sizes.
    let s = DetectionSettings {
        demonstrations: 3,
        seed: 1,
        ..DetectionSettings::default()
    };
    let participants = ParticipantConfig::shipped();
    let rows = habit_detection(&bench, &scorer, &participants[..2], &s).expect("detection");
    println!("{}", fabco_learning::experiment::detection::markdown(&rows));
    for r in &rows {
        assert!(r.injected_rows > 0 && r.clean_rows > 0, "{r:?}");
        let a = r.auroc.expect("both classes");
        match r.kind {
            HabitKind::LeaveWorkspace
            | HabitKind::Jump
            | HabitKind::Acceleration
            | HabitKind::GlitchTrain => {
                assert!(a >= 0.8, "{:?}: AUROC {a}", r.kind);
                assert!(r.mean_w_injected < r.mean_w_clean, "{r:?}");
            }
            HabitKind::WristBeyondLimit => {
                assert!(r.mean_w_injected < 0.5, "{r:?}");
                assert!(a > 0.5, "{r:?}");
            }
            HabitKind::Pause => assert!(a < 0.5, "a pause is flagged: AUROC {a}"),
        }
    }
}

#[test]
fn no_participant_is_a_clear_error() {
    let bench = BenchConfig::default_sim();
    let mut preset = DynamicsPreset::by_name("smoke").expect("preset");
    preset.trajectories = 4;
    for m in [&mut preset.idm, &mut preset.fdm] {
        m.train.epochs = 1;
    }
    let scorer = scorer(&bench, preset);
    let s = DetectionSettings {
        factors: vec![(HabitKind::Jump, InjectionPhase::Approach)],
        demonstrations: 1,
        ..DetectionSettings::default()
    };
    let e = habit_detection(&bench, &scorer, &[], &s)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(e.contains("participant"), "{e}");
}
