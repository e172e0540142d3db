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
