//! The FABCO method on the simulated bench: feasibility of robot motion vs motion faster than
//! the arm, the weighted loss, demonstrations through motion capture, policies through the
//! safety layer. The dynamics models are trained once (small, seconds) and shared.

use std::sync::OnceLock;

use fabco_hw::sim::{MotionSource, Participant, ParticipantConfig, SimTracker, capture_demonstration};
use fabco_hw::{BenchConfig, HwError, Outcome, Pose, PoseLimits, RobotTrajectory, TaskScene, TaskStart};
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::feasibility::FeasibilityReport;
use fabco_learning::keep_training;
use fabco_learning::label_quality;
use fabco_learning::pipeline::PoseSequence;
use fabco_learning::train::{WeightedFit, fit, fit_weighted, weighted_l1_of};
use fabco_learning::{
    FeasibilitySettings, LearningResult, Method, MlpConfig, Policy, PolicyData, PolicySettings, Samples,
    Scorer, TrainSettings, evaluate_policy, score_demonstration, score_demonstrations, trial_starts,
};
use fabco_tests::dynamics::small_dynamics;
use rand::SeedableRng;

struct Trained {
    scorer: Scorer,
    val: Vec<RobotTrajectory>,
}

fn trained() -> &'static Trained {
    static T: OnceLock<Trained> = OnceLock::new();
    T.get_or_init(|| {
        let d = small_dynamics(150, 11);
        Trained {
            scorer: Scorer::new(d.idm, d.fdm, FeasibilitySettings::default()).expect("scorer"),
            val: d.val,
        }
    })
}

/// A take by shipped participant `profile` (seeded), through the simulated motion capture
/// (repeated until tracking keeps it), scored.
fn scored_demonstration(
    scorer: &Scorer,
    bench: &BenchConfig,
    profile: usize,
    seed: u64,
) -> (fabco_hw::Demonstration, FeasibilityReport) {
    let scene = TaskScene::new(bench);
    let person = Participant::new(ParticipantConfig::shipped().remove(profile), bench);
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let start = scene.random_demonstration_start(&mut rng);
    let motion = person.demonstrate(&scene, &start, &mut rng);
    let demo = (0..10)
        .find_map(|s| capture_demonstration(&motion, bench, s).ok())
        .expect("a take");
    let report = score_demonstration(scorer, (&demo).into()).expect("score");
    (demo, report)
}

/// One pose sequence through the scoring stage.
fn score(scorer: &Scorer, poses: &[[f64; 6]], tracked: Option<&[bool]>) -> LearningResult<FeasibilityReport> {
    score_demonstration(scorer, PoseSequence { poses, tracked })
}

/// Many untracked-flag-free sequences through the scoring stage.
fn score_all(scorer: &Scorer, seqs: &[&[[f64; 6]]]) -> LearningResult<Vec<FeasibilityReport>> {
    let seqs: Vec<PoseSequence<'_>> = seqs
        .iter()
        .map(|poses| PoseSequence { poses, tracked: None })
        .collect();
    score_demonstrations(scorer, &seqs)
}

fn mean_w(reports: &[FeasibilityReport]) -> f64 {
    reports.iter().map(FeasibilityReport::mean_w).sum::<f64>() / reports.len() as f64
}

#[test]
fn robot_motion_is_feasible_and_motion_faster_than_the_arm_is_not() {
    let t = trained();
    let seqs: Vec<&[[f64; 6]]> = t.val.iter().map(|r| r.poses.as_slice()).collect();
    let own = mean_w(&score_all(&t.scorer, &seqs).expect("score"));
    // The same paths played 3x faster: every third pose, i.e. up to ~4x the speed limits.
    let fast: Vec<Vec<[f64; 6]>> = t
        .val
        .iter()
        .map(|r| r.poses.iter().step_by(3).copied().collect())
        .collect();
    let seqs: Vec<&[[f64; 6]]> = fast.iter().map(Vec::as_slice).collect();
    let faster = mean_w(&score_all(&t.scorer, &seqs).expect("score"));
    println!("mean w: robot's own held-out motion {own:.3}, played 3x faster {faster:.3}");
    assert!(own > ROBOT_MIN_MEAN_W, "robot motion mean w {own:.3}");
    assert!(faster < FAST_MAX_MEAN_W, "3x motion mean w {faster:.3}");
    assert!(own - faster > 0.3, "{own:.3} vs {faster:.3}");

    // The calibrated sigma_w puts the 95th percentile of robot residuals at w = 0.5.
    let c = t.scorer.calibrate_sigma_w(&t.val, 0.95, 0.5).expect("calibrate");
    println!(
        "calibrated sigma_w {:.4} (in use {:.2}); robot mean w {:.3} / {:.3}",
        c.sigma_w, c.sigma_w_in_use, c.mean_robot_w_at_calibrated, c.mean_robot_w_in_use
    );
    let s = FeasibilitySettings {
        sigma_w: c.sigma_w,
        ..FeasibilitySettings::default()
    };
    assert!((s.weight(c.residual_at_quantile) - 0.5).abs() < 1e-9);
    assert!(c.sigma_w.is_finite() && c.sigma_w > 0.0);
}

/// Thresholds from measurements (150 training trajectories, 128-128 nets, 25 epochs, sigma_w
/// 0.15, L1): the robot's own held-out motion scored 0.51, the 3x playback 0.07.
const ROBOT_MIN_MEAN_W: f64 = 0.4;
const FAST_MAX_MEAN_W: f64 = 0.2;

#[test]
fn feasibility_has_one_weight_per_pose_and_flags_untracked_steps() {
    let t = trained();
    let poses = &t.val[0].poses;
    let mut tracked = vec![true; poses.len()];
    tracked[10] = false;
    let r = score(&t.scorer, poses, Some(&tracked)).expect("score");
    assert_eq!(r.transition_w.len(), poses.len() - 1);
    assert_eq!(r.pose_w.len(), poses.len());
    assert!((r.pose_w[poses.len() - 1] - r.transition_w[poses.len() - 2]).abs() < 1e-15);
    // Transitions 9 (10 is its successor), 10 (its start) and 11 (10 is its predecessor).
    for k in [9, 10, 11] {
        assert!(!r.valid[k] && r.transition_w[k] == 0.0, "{k}");
    }
    assert!(r.valid[8] && r.valid[12]);
    assert!(r.worst_axis(3).is_some());
    let bad = vec![[f64::NAN; 6]; 5];
    assert!(score(&t.scorer, &bad, None).is_err());
    assert!(score(&t.scorer, &poses[..1], None).is_err());
}

#[test]
fn scoring_one_transition_gives_the_numbers_of_the_whole_sequence() {
    // The app's live trail scores the newest transition only; it must agree with scoring the
    // whole path afterwards (batched inference may differ in the last float bits).
    let t = trained();
    let poses = &t.val[1].poses;
    let whole = score(&t.scorer, poses, None).expect("score");
    for k in [0, 1, poses.len() / 2, poses.len() - 2] {
        let prev = if k == 0 { poses[0] } else { poses[k - 1] };
        let one = t
            .scorer
            .score_transition(&prev, &poses[k], &poses[k + 1])
            .expect("transition");
        assert!(
            (one.w - whole.transition_w[k]).abs() < 1e-5,
            "w at {k}: {} vs {}",
            one.w,
            whole.transition_w[k]
        );
        for a in 0..6 {
            assert!(
                (one.residual[a] - whole.residual[k][a]).abs() < 1e-5,
                "residual {a} at {k}"
            );
            assert!(
                (one.idm_action[a] - whole.idm_actions[k][a]).abs() < 1e-5,
                "action {a} at {k}"
            );
        }
    }
    let mut bad = poses[2];
    bad[3] = f64::NAN;
    assert!(t.scorer.score_transition(&poses[0], &poses[1], &bad).is_err());
}

#[test]
fn label_quality_is_measured_against_the_plant_inversion() {
    let t = trained();
    let bench = BenchConfig::default_sim();
    // The robot's own motion is reproduced by the inverted commands, to within millimetres.
    // They equal the commands sent wherever the arm was not at its acceleration limit; where
    // it was, other commands give the same pose and the inversion picks one of them, which
    // leaves the controller's delay line in another state, so a later step can miss slightly
    // (measured: 1.9 mm at worst on this trajectory).
    let r = &t.val[0];
    let inv = fabco_hw::sim::invert_plant(&bench, &r.poses).expect("invert");
    let worst_residual = inv.residual.iter().copied().fold(0.0_f64, f64::max);
    let matching = inv
        .commands
        .iter()
        .zip(&r.actions)
        .filter(|(a, b)| a.iter().zip(*b).all(|(x, y)| (x - y).abs() < 1e-5))
        .count();
    println!(
        "robot motion: largest residual {worst_residual:.2e}; {matching} of {} inverted commands equal the sent ones",
        inv.commands.len()
    );
    assert!(worst_residual < 5e-3, "{worst_residual}");
    assert!(matching > 0);
    // On demonstrations: every valid transition lands in one phase, for both labels.
    let (demo, report) = scored_demonstration(&t.scorer, &bench, 2, 31);
    let rows = label_quality::demonstration_label_quality(&bench, [(&demo, &report)]).expect("label quality");
    let valid = report.valid.iter().filter(|v| **v).count();
    for label in ["IDM", "finite difference"] {
        let n: usize = rows.iter().filter(|r| r.label == label).map(|r| r.n).sum();
        assert_eq!(n, valid, "{label}");
    }
    assert!(
        rows.iter().any(|r| r.group == "insertion" && r.n > 0),
        "the take reaches into the vial"
    );
    // The fd-residual IDM corrects the finite-difference velocity: even this tiny one stays
    // close to it in transport (measured: IDM 8.8, finite differences 10.2 mm/s), and a broken
    // decoding (a correction on the wrong scale, a missing clamp) would not.
    let mae = |label: &str| {
        let r = rows
            .iter()
            .find(|r| r.group == "transport" && r.label == label)
            .expect("row");
        r.axes[..3].iter().map(|a| a.mae).sum::<f64>() / 3.0
    };
    println!("{}", label_quality::markdown_table(&rows));
    assert!(
        mae("IDM") < 2.0 * mae("finite difference") && mae("finite difference") > 0.0,
        "IDM {} vs finite difference {}",
        mae("IDM"),
        mae("finite difference")
    );
    let robot = label_quality::robot_label_quality(t.scorer.idm(), &t.val).expect("robot rows");
    assert_eq!(robot.len(), label_quality::SPEED_BIN_EDGES_MPS.len());
    let total: usize = robot.iter().map(|r| r.n).sum();
    assert_eq!(total, t.val.iter().map(|r| r.poses.len() - 1).sum::<usize>());
}

#[test]
fn weighted_loss_with_unit_weights_equals_the_unweighted_loss() {
    let mut s = Samples::new(3, 2);
    for i in 0..300 {
        let x = i as f32 / 300.0;
        s.inputs.extend([x, 1.0 - x, x * x]);
        s.targets.extend([0.5 * x, 0.2 + 0.3 * x]);
    }
    let config = MlpConfig {
        input_dim: 3,
        hidden: vec![16],
        output_dim: 2,
        sigmoid_output: true,
    };
    let settings = TrainSettings {
        epochs: 4,
        batch_size: 64,
        learning_rate: 1e-2,
        seed: 3,
        ..TrainSettings::default()
    };
    let dev = burn::tensor::Device::flex();
    let ones = vec![1.0_f32; s.len()];
    let (_, a) = fit(&config, &s, None, &s, &settings, &dev, &mut keep_training).expect("fit");
    let unit = WeightedFit {
        train_weights: Some(&ones),
        val_weights: Some(&ones),
        ..WeightedFit::new(&config, &s, &s, &settings)
    };
    let (_, b) = fit_weighted(&unit, &dev, &mut keep_training).expect("fit");
    for (x, y) in a.epochs.iter().zip(&b.epochs) {
        assert!((x.train_loss - y.train_loss).abs() < 1e-6, "{x:?} vs {y:?}");
        assert!((x.val_loss - y.val_loss).abs() < 1e-6, "{x:?} vs {y:?}");
    }
    // The weighted L1 itself: unit weights give the plain mean; zero weight removes a row.
    let pred = [0.0_f32, 0.0, 1.0, 1.0];
    let target = [1.0_f32, 1.0, 1.0, 1.0];
    assert!((weighted_l1_of(&pred, &target, 2, &[1.0, 1.0]) - 0.5).abs() < 1e-12);
    assert!(weighted_l1_of(&pred, &target, 2, &[0.0, 1.0]).abs() < 1e-12);
    // Weights that do not fit are errors.
    assert!(
        fit_weighted(
            &WeightedFit {
                train_weights: Some(&ones[1..]),
                ..WeightedFit::new(&config, &s, &s, &settings)
            },
            &dev,
            &mut keep_training
        )
        .is_err()
    );
}

#[test]
fn demonstrations_with_long_dropouts_are_rejected_and_short_ones_kept() {
    let mut bench = BenchConfig::default_sim();
    let scene = TaskScene::new(&bench);
    let person = Participant::new(ParticipantConfig::shipped().remove(1), &bench);
    let mut rng = rand::rngs::StdRng::seed_from_u64(4);
    let start = scene.random_demonstration_start(&mut rng);
    let motion = person.demonstrate(&scene, &start, &mut rng);
    let demo = capture_demonstration(&motion, &bench, 1).expect("the default tracker keeps it");
    assert!(demo.tracked.iter().filter(|t| !**t).count() as f64 <= 0.1 * demo.len() as f64);
    assert!((demo.len() as f64 - motion.duration_secs() / 0.1).abs() <= 1.5);
    // Occlusions that start often and last long (0.4 s on average).
    bench.mocap.dropout_start_probability = 0.02;
    bench.mocap.dropout_mean_frames = 50.0;
    let mut tracker =
        SimTracker::new(&motion, &bench.mocap, rand::rngs::StdRng::seed_from_u64(2)).expect("tracker");
    let err = fabco_hw::record_demonstration(&mut tracker, 0.1, &bench.mocap).unwrap_err();
    assert!(matches!(err, HwError::DemonstrationRejected(_)), "{err}");
    println!("{err}");
}

#[test]
fn policies_learn_from_demonstrations_and_stay_inside_the_limits() {
    let t = trained();
    let bench = BenchConfig::default_sim();
    let scene = TaskScene::new(&bench);
    let mut person = Participant::new(ParticipantConfig::shipped().remove(0), &bench);
    let mut rng = rand::rngs::StdRng::seed_from_u64(9);
    let mut demos = Vec::new();
    for k in 0..8 {
        let start = scene.random_demonstration_start(&mut rng);
        let motion = person.demonstrate(&scene, &start, &mut rng);
        // Motion capture may reject a take for dropouts; the demonstrator then repeats it.
        let d = (0..10)
            .find_map(|attempt| capture_demonstration(&motion, &bench, 100 * k + attempt).ok())
            .expect("a take without long dropouts");
        person.no_feedback();
        demos.push(d);
    }
    let reports: Vec<_> = demos
        .iter()
        .map(|d| score(&t.scorer, &d.interface, Some(&d.tracked)).expect("score"))
        .collect();
    let data = PolicyData::from_demonstrations(&demos, &reports, true).expect("data");
    assert!(data.weights.iter().all(|w| (0.0..=1.0).contains(w)));
    let settings = PolicySettings {
        hidden: vec![64, 32],
        train: TrainSettings {
            epochs: 30,
            learning_rate: 3e-3,
            seed: 1,
            ..TrainSettings::default()
        },
        validation_fraction: 0.25,
    };
    let b = backend::select(BackendChoice::Cpu).expect("cpu");
    let norm = t.scorer.idm().meta.normalization.action.clone();
    let mut policy =
        Policy::train(&data, Method::Fabco, &settings, &norm, &b, &mut keep_training).expect("train");
    let h = &policy.meta.history;
    assert!(
        h.epochs.last().expect("epochs").train_loss < h.epochs[0].train_loss,
        "{h:?}"
    );
    let starts = trial_starts(&scene, 3, 5);
    let rollouts = evaluate_policy(&policy, &bench, &starts, 0).expect("rollouts");
    let limits = PoseLimits::from_config(&bench);
    for r in &rollouts {
        assert!(r.requested.iter().flatten().all(|v| v.is_finite()));
        for p in &r.tcp {
            let pose = Pose::from_pose6(p).expect("finite");
            assert!(limits.contains(&pose), "{}", limits.describe_violation(&pose));
        }
    }
    // The same starts give the same rollouts (paired comparisons are reproducible).
    let again = evaluate_policy(&policy, &bench, &starts, 0).expect("rollouts");
    assert_eq!(rollouts, again);
    // The same rollouts with progress: every control step told, trials ending along the way.
    let mut seen = Vec::new();
    let observed =
        fabco_learning::evaluate_policy_observed(&policy, &bench, &starts, 0, &mut |p| seen.push(p))
            .expect("rollouts");
    assert_eq!(observed, rollouts);
    assert_eq!((seen[0].step, seen[0].trials_done), (0, 0));
    assert!(seen.windows(2).all(|w| w[1].step == w[0].step + 1
        && w[1].trials_done >= w[0].trials_done
        && w[1].fraction() >= w[0].fraction()));
    let last = seen.last().expect("progress");
    assert!(
        last.trials_done == starts.len() || last.step + 1 == bench.task.episode_steps,
        "{last:?}"
    );
    assert!(seen.iter().all(|p| (0.0..=1.0).contains(&p.fraction())));
    rollouts_on_the_ur_twin_match_the_simulator(&policy, &bench, &starts);
    // A policy whose actions are not finite: the safety layer stops the arm at once, and the
    // trial fails with that reason (not as a timeout), the arm where it started.
    policy.meta.action_norm.min[0] = f64::NAN;
    let stopped = evaluate_policy(&policy, &bench, &starts, 0).expect("rollouts");
    for r in &stopped {
        assert_eq!(r.outcome, Outcome::SafetyStop { step: 0 }, "trial {}", r.trial);
        assert_eq!(r.outcome.label(), "safety_stop");
        assert!(r.sent.is_empty() && r.tcp.len() == 1);
    }
}

#[test]
fn finite_difference_labels_are_the_demonstrated_velocity() {
    let t = trained();
    let bench = BenchConfig::default_sim();
    let (demo, report) = scored_demonstration(&t.scorer, &bench, 1, 21);
    let idm =
        PolicyData::from_demonstrations(std::slice::from_ref(&demo), std::slice::from_ref(&report), false)
            .expect("data");
    let fd = PolicyData::from_demonstrations_with(
        std::slice::from_ref(&demo),
        std::slice::from_ref(&report),
        false,
        fabco_learning::LabelSource::FiniteDifference,
    )
    .expect("data");
    assert_eq!(idm.states, fd.states);
    assert_eq!(
        idm.actions,
        report
            .idm_actions
            .iter()
            .zip(&report.valid)
            .filter(|(_, v)| **v)
            .map(|(a, _)| *a)
            .collect::<Vec<_>>()
    );
    // Row 0 is transition 0 when it is valid: the x velocity is the x step over the period.
    if report.valid[0] {
        let v = (demo.interface[1][0] - demo.interface[0][0]) / demo.control_period_secs;
        assert!((fd.actions[0][0] - v).abs() < 1e-12);
    }
    assert!("bogus".parse::<fabco_learning::LabelSource>().is_err());
}

/// The same policy rolled out trial by trial through the UR driver on its twin and on the
/// simulator directly: the same motion; the operator's gate ends an evaluation and stops a
/// trial; a UR5e bench without a gate is refused.
fn rollouts_on_the_ur_twin_match_the_simulator(policy: &Policy, bench: &BenchConfig, starts: &[TaskStart]) {
    use fabco_hw::ur::{TwinOptions, UrTwin};
    use fabco_learning::{TrialGate, Unattended, evaluate_policy_on_arm, evaluate_policy_on_bench};

    let twin = UrTwin::start(bench, &TwinOptions::default()).expect("twin");
    let ur_bench = twin.bench_config(bench);
    let on_twin = evaluate_policy_on_bench(policy, &ur_bench, starts, 0, Some(&mut Unattended), &mut |_| {})
        .expect("twin rollouts");
    let mut sim = fabco_hw::sim_bench(bench).expect("sim");
    let on_sim = evaluate_policy_on_arm(policy, bench, &mut sim, starts, 0, &mut Unattended, &mut |_| {})
        .expect("sim rollouts");
    assert_eq!(on_twin.len(), starts.len());
    for (a, b) in on_twin.iter().zip(&on_sim) {
        assert_eq!(a.outcome.label(), b.outcome.label(), "trial {}", a.trial);
        assert_eq!(a.tcp.len(), b.tcp.len());
        let worst = a
            .tcp
            .iter()
            .zip(&b.tcp)
            .flat_map(|(p, q)| p.iter().zip(q).map(|(x, y)| (x - y).abs()))
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-9,
            "trial {}: the twin's rollout differs by {worst:e}",
            a.trial
        );
    }
    assert!(matches!(
        evaluate_policy_on_bench(policy, &ur_bench, starts, 0, None, &mut |_| {}),
        Err(fabco_learning::LearningError::InvalidSetting { .. })
    ));

    /// Runs the first trial, stops it after two steps, ends the evaluation.
    struct StopEarly {
        polls: usize,
    }
    impl TrialGate for StopEarly {
        fn confirm(&mut self, trial: usize, _total: usize, _start: &TaskStart) -> bool {
            trial == 0
        }
        fn stop_requested(&mut self) -> bool {
            self.polls += 1;
            self.polls > 2
        }
    }
    let stopped = evaluate_policy_on_bench(
        policy,
        &ur_bench,
        starts,
        0,
        Some(&mut StopEarly { polls: 0 }),
        &mut |_| {},
    )
    .expect("gated");
    assert_eq!(
        stopped.len(),
        1,
        "the operator ended the evaluation after one trial"
    );
    assert_eq!(stopped[0].outcome, Outcome::SafetyStop { step: 2 });
    assert_eq!(stopped[0].sent.len(), 2);
}
