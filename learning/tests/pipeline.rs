//! The pipeline's stages end to end on the simulated bench with tiny sizes: a dynamics set
//! built, saved into a model-set folder and found again by its cache key only; a cancel stops
//! a build; the paired trials of one seed are the same for every caller. (The policy set runs
//! in every smoke study test.)

use fabco_hw::BenchConfig;
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::pipeline::{
    DynamicsBuild, ModelSetDir, PairedTrials, PipelineProgress, Silent, build_dynamics_set,
};
use fabco_learning::{DynamicsPreset, EpochControl, EpochReport, LearningError};

fn tiny_build() -> DynamicsBuild {
    let mut preset = DynamicsPreset::by_name("smoke").expect("preset");
    preset.trajectories = 6;
    for s in [&mut preset.idm, &mut preset.fdm] {
        s.hidden = vec![16, 16];
        s.train.epochs = 2;
    }
    DynamicsBuild {
        preset,
        collection_seed: 4,
        split_seed: 4,
    }
}

/// Counts what it is told; asks to stop after `stop_after_epochs` epochs.
#[derive(Default)]
struct Recorder {
    stages: Vec<String>,
    collected: usize,
    epochs: Vec<(String, usize)>,
    fractions: Vec<f32>,
    stop_after_epochs: Option<usize>,
}

impl PipelineProgress for Recorder {
    fn stage(&mut self, text: &str, fraction_done: f32) {
        self.stages.push(text.to_owned());
        self.fractions.push(fraction_done);
    }

    fn collected(&mut self, done: usize, _total: usize, fraction_done: f32) {
        self.collected = done;
        self.fractions.push(fraction_done);
    }

    fn epoch(&mut self, model: &str, report: &EpochReport, fraction_done: f32) -> EpochControl {
        self.epochs.push((model.to_owned(), report.epoch));
        self.fractions.push(fraction_done);
        if self.stop_after_epochs.is_some_and(|n| self.epochs.len() >= n) {
            EpochControl::Break(())
        } else {
            EpochControl::Continue(())
        }
    }
}

#[test]
fn a_dynamics_set_is_saved_and_found_again_by_its_key_only() {
    let bench = BenchConfig::default_sim();
    let cpu = backend::select(BackendChoice::Cpu).expect("cpu");
    let build = tiny_build();
    let mut rec = Recorder::default();
    let set = build_dynamics_set(&bench, &build, &cpu, &mut rec).expect("build");
    assert_eq!(rec.collected, 6);
    assert_eq!(
        rec.epochs,
        vec![
            ("IDM".into(), 1),
            ("IDM".into(), 2),
            ("FDM".into(), 1),
            ("FDM".into(), 2)
        ]
    );
    assert!(
        rec.stages.iter().any(|s| s == "training the FDM"),
        "{:?}",
        rec.stages
    );
    assert!(
        rec.fractions.windows(2).all(|w| w[0] <= w[1]),
        "progress only grows: {:?}",
        rec.fractions
    );
    assert!((rec.fractions.last().copied().unwrap_or(0.0) - 1.0).abs() < 1e-6);
    assert_eq!(
        set.split.train_trajectories + set.split.validation_trajectories,
        6
    );

    let dir = tempfile::tempdir().expect("tmp");
    let folder = ModelSetDir::new(dir.path().join("set"));
    let key = DynamicsBuild::cache_key(&bench, &build.preset, 4);
    set.save(&folder, "the pipeline test", Some(key.clone()))
        .expect("save");
    assert!(folder.has_models());
    let (manifest, _) = folder.read_manifest().expect("manifest");
    assert_eq!(manifest.made_by.as_deref(), Some("the pipeline test"));
    assert_eq!(manifest.split.as_ref(), Some(&set.split));

    let (idm, _fdm, data) = folder
        .cached(&key, &cpu.device)
        .expect("a cache hit for the same key");
    assert_eq!(idm.meta, set.idm.meta);
    assert_eq!(data.trajectories.len(), 6);
    let other = DynamicsBuild::cache_key(&bench, &build.preset, 5);
    assert!(
        folder.cached(&other, &cpu.device).is_none(),
        "another seed is another key"
    );
}

#[test]
fn a_progress_that_breaks_cancels_the_build() {
    let bench = BenchConfig::default_sim();
    let cpu = backend::select(BackendChoice::Cpu).expect("cpu");
    let mut rec = Recorder {
        stop_after_epochs: Some(1),
        ..Recorder::default()
    };
    let r = build_dynamics_set(&bench, &tiny_build(), &cpu, &mut rec);
    assert!(matches!(r, Err(LearningError::Cancelled { .. })), "{r:?}");
    assert_eq!(rec.epochs.len(), 1, "no epoch after the break");
}

#[test]
fn random_motion_on_a_real_arm_waits_for_the_operators_go_and_stops_between_trajectories() {
    // A UR5e bench at an address nothing answers on: a refused go must not even connect.
    let mut bench = BenchConfig::default_sim();
    bench.robot.kind = fabco_hw::RobotKind::Ur5e;
    bench.robot.ur5e.host = "192.0.2.7".into();
    let err =
        fabco_learning::pipeline::collect_robot_motion(&bench, 3, 0, 1.0, &mut Silent).expect_err("no go");
    let text = err.to_string();
    assert!(
        matches!(err, LearningError::NoOperatorGo { .. })
            && text.starts_with("random motion on the UR5e at 192.0.2.7 was not started")
            && text.contains("fabco --bench B.toml collect"),
        "{text}"
    );
    let words = fabco_learning::pipeline::robot_motion_words(&bench, 300);
    assert!(
        words.contains("300 random-motion trajectories (about 25 min of motion")
            && words.contains("500 x 300 x 450 mm")
            && words.contains("0.25 m/s"),
        "{words}"
    );

    /// Lets the motion start and stops it after the second trajectory.
    #[derive(Default)]
    struct StopAfterTwo(usize, bool);
    impl PipelineProgress for StopAfterTwo {
        fn collected(&mut self, done: usize, _total: usize, _fraction_done: f32) {
            self.0 = done;
        }
        fn cancelled(&self) -> bool {
            self.0 >= 2
        }
        fn robot_motion_go(&mut self, _what: &str) -> Result<(), String> {
            self.1 = true;
            Ok(())
        }
    }
    let sim = BenchConfig::default_sim();
    let mut stop = StopAfterTwo::default();
    let err =
        fabco_learning::pipeline::collect_robot_motion(&sim, 5, 0, 1.0, &mut stop).expect_err("stopped");
    assert!(
        matches!(
            err,
            LearningError::Cancelled {
                after_epoch: 2,
                epochs: 5
            }
        ),
        "{err}"
    );
    assert!(!stop.1, "the simulated arm needs no go");
}

#[test]
fn paired_trials_are_the_same_for_one_seed_and_differ_between_seeds() {
    let bench = BenchConfig::default_sim();
    let a = PairedTrials::new(&bench, 5, 3);
    assert_eq!(a, PairedTrials::new(&bench, 5, 3));
    assert_eq!(a.starts.len(), 5);
    let b = PairedTrials::new(&bench, 5, 4);
    assert_ne!(a.starts, b.starts);
    assert_ne!(a.tracking_noise_seed, b.tracking_noise_seed);
    // Silent is a progress that never stops anything.
    let mut s = Silent;
    assert!(!PipelineProgress::cancelled(&s));
    PipelineProgress::stage(&mut s, "nothing", 0.0);
}

/// Two takes of a shipped participant through the simulated motion capture.
fn two_takes(bench: &BenchConfig) -> Vec<fabco_hw::Demonstration> {
    use fabco_hw::sim::{Participant, ParticipantConfig, capture_demonstration};
    use rand::SeedableRng;
    let scene = fabco_hw::TaskScene::new(bench);
    let person = Participant::new(ParticipantConfig::shipped().remove(0), bench);
    let mut rng = rand::rngs::StdRng::seed_from_u64(9);
    (0..2)
        .map(|k| {
            let start = scene.random_demonstration_start(&mut rng);
            let motion = person.demonstrate(&scene, &start, &mut rng);
            (0..10)
                .find_map(|s| capture_demonstration(&motion, bench, 100 * k + s).ok())
                .expect("a take")
        })
        .collect()
}

#[test]
fn every_w_names_its_model_set_and_a_policy_records_the_scoring_it_learned_from() {
    use fabco_learning::pipeline::{PoseSequence, Scorer, score_demonstrations, score_or_reuse};
    use fabco_learning::{FeasibilitySettings, Method, Policy, PolicyData, PolicySettings, keep_training};
    let bench = BenchConfig::default_sim();
    let cpu = backend::select(BackendChoice::Cpu).expect("cpu");
    let set = build_dynamics_set(&bench, &tiny_build(), &cpu, &mut Silent).expect("build");
    let dir = tempfile::tempdir().expect("tmp");
    let folder = ModelSetDir::new(dir.path().join("set"));
    set.save(&folder, "the scoring test", None).expect("save");

    // The same models in memory and read back from their folder: one scoring.
    let settings = FeasibilitySettings::default();
    let in_memory = Scorer::new(set.idm.clone(), set.fdm.clone(), settings).expect("scorer");
    let loaded = Scorer::load(&folder, settings, &cpu.device).expect("load");
    assert_eq!(in_memory.scoring(), loaded.scoring());
    assert_eq!(in_memory.scoring().model_set_sha256.len(), 64);
    assert_eq!(loaded.model_dir(), Some(folder.path()));
    // Another sigma_w is another scoring of the same model set; other models another set.
    let wider = loaded
        .with_settings(FeasibilitySettings {
            sigma_w: 0.3,
            ..settings
        })
        .expect("wider");
    assert_eq!(
        wider.scoring().model_set_sha256,
        loaded.scoring().model_set_sha256
    );
    assert_ne!(wider.scoring().sha256(), loaded.scoring().sha256());
    let mut other_build = tiny_build();
    other_build.collection_seed = 5;
    let other_set = build_dynamics_set(&bench, &other_build, &cpu, &mut Silent).expect("other");
    let other = Scorer::new(other_set.idm, other_set.fdm, settings).expect("other scorer");
    assert_ne!(
        other.scoring().model_set_sha256,
        loaded.scoring().model_set_sha256
    );

    // Every report carries its scoring; a stored report of the target scoring is kept as it was,
    // one of another scoring is scored again.
    let demos = two_takes(&bench);
    let seqs: Vec<PoseSequence<'_>> = demos.iter().map(Into::into).collect();
    let reports = score_demonstrations(&loaded, &seqs).expect("score");
    assert!(reports.iter().all(|r| r.scoring == *loaded.scoring()));
    let by_wider = score_demonstrations(&wider, &seqs).expect("score wider");
    let mut marked = reports[0].clone();
    marked.transition_w[0] = 0.123;
    let again = score_or_reuse(
        &loaded,
        &[(seqs[0], Some(&marked)), (seqs[1], Some(&by_wider[1]))],
    )
    .expect("again");
    assert_eq!(again.reused, 1);
    assert!(
        (again.reports[0].transition_w[0] - 0.123).abs() < 1e-12,
        "the stored w is kept"
    );
    assert_eq!(
        again.reports[1], reports[1],
        "the other scoring's report is scored again"
    );

    // A policy trained on those rows records the scoring and how many demonstrations it scored.
    let data = PolicyData::from_demonstrations(&demos, &reports, true).expect("rows");
    let settings = PolicySettings {
        hidden: vec![8],
        ..PolicySettings::default().with_epochs(1)
    };
    let norm = loaded.idm().meta.normalization.action.clone();
    let policy =
        Policy::train(&data, Method::Fabco, &settings, &norm, &cpu, &mut keep_training).expect("policy");
    assert_eq!(policy.meta.trained_on.len(), 1);
    assert_eq!(policy.meta.trained_on[0].scoring, *loaded.scoring());
    assert_eq!(policy.meta.trained_on[0].demonstrations, 2);
    policy.save(&dir.path().join("policy")).expect("save policy");
    let back = Policy::load(&dir.path().join("policy"), &cpu.device).expect("load policy");
    assert_eq!(back.meta.trained_on, policy.meta.trained_on);
}
