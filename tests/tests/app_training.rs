//! The Training screen driven by egui_kittest: a smoke-sized dynamics training started from
//! the screen's form trains for real on the CPU backend on its own thread (the harness steps
//! simulated time; the test waits on the job). Its curve gains points as epochs finish, Cancel
//! stops it within an epoch and the models from before stay selected; a finished job is
//! selected, recorded in the store and trains exactly what the library trains for that seed.

use crate::app_common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use app_common::{FixedDir, snapshot};
use egui::Key;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use fabco::gui::screens::ScreenId;
use fabco::gui::{AppState, FabcoApp};
use fabco::jobs::JobEnd;
use fabco::jobs::dynamics::DynamicsJobSettings;
use fabco::store::{EpochRow, JobKind, JobState, ModelKind, Store};
use fabco_hw::{BenchConfig, RandomMotion, sim_bench};
use fabco_learning::backend::{self, BackendChoice};
use fabco_learning::collect::collect_random_motion;
use fabco_learning::{DynamicsKind, DynamicsModel};
use fabco_tests::dynamics::small_dynamics;

/// A folder with a small IDM/FDM pair (the "previous" models) and the app on a fresh store.
fn app_with_previous_models(name: &str) -> (Harness<'static, FabcoApp>, FixedDir, PathBuf) {
    let dir = FixedDir::new(&format!("fabco-app-training-{name}"));
    let previous = dir.path().join("previous").join("small");
    let d = small_dynamics(40, 5);
    d.idm.save(&previous).expect("save idm");
    d.fdm.save(&previous).expect("save fdm");
    let options = app_common::options(
        dir.path(),
        BenchConfig::default_sim(),
        vec![dir.path().join("previous")],
    );
    let state = AppState::new(options).expect("state");
    let mut h = app_common::harness(state, [1100.0, 1400.0], false);
    h.state_mut().show_screen(ScreenId::TRAINING);
    h.run_steps(3);
    assert_eq!(selected_dir(&h).as_deref(), Some(previous.as_path()));
    (h, dir, previous)
}

fn selected_dir(h: &Harness<'static, FabcoApp>) -> Option<PathBuf> {
    let s = &h.state().state;
    s.selected_model
        .and_then(|i| s.model_sets.get(i))
        .map(|m| m.dir.clone())
}

/// Replace the text of the field labelled `label`.
fn set_field(h: &mut Harness<'static, FabcoApp>, label: &str, text: &str) {
    h.get_by_label(label).focus();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, Key::A);
    h.get_by_label(label).type_text(text);
    h.run_steps(2);
}

fn choose_preset(h: &mut Harness<'static, FabcoApp>, preset: &str) {
    h.get_by_label("Preset").click();
    h.run_steps(2);
    h.get_by_label(preset).click();
    h.run_steps(2);
}

/// IDM epochs the screen's live job has received so far.
fn idm_epochs(h: &Harness<'static, FabcoApp>) -> usize {
    h.state()
        .state
        .training
        .as_ref()
        .and_then(|j| j.curves.iter().find(|c| c.model == "IDM"))
        .map_or(0, |c| c.epochs.len())
}

/// Step the app (real time passes for the training thread) until `done` or `limit`.
fn step_until(
    h: &mut Harness<'static, FabcoApp>,
    limit: Duration,
    mut done: impl FnMut(&Harness<'static, FabcoApp>) -> bool,
) {
    let start = Instant::now();
    while !done(h) {
        assert!(start.elapsed() < limit, "waited {limit:?}");
        h.run_steps(1);
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn partial_folders(models_dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(models_dir)
        .map(|r| {
            r.flatten()
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|e| e == "partial"))
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn the_curve_gains_points_as_epochs_finish_and_cancel_keeps_the_previous_models() {
    let (mut h, dir, previous) = app_with_previous_models("cancel");
    choose_preset(&mut h, "smoke");
    set_field(&mut h, "IDM epochs", "400");
    h.get_by_label("Start training").click();
    h.run_steps(2);
    step_until(&mut h, Duration::from_secs(120), |h| idm_epochs(h) >= 2);
    let first = idm_epochs(&h);
    assert!(
        h.query_by_label_contains("training the IDM: epoch").is_some(),
        "the stage is shown"
    );
    step_until(&mut h, Duration::from_secs(60), |h| idm_epochs(h) >= first + 2);
    h.get_by_label("Cancel").click();
    h.run_steps(1);
    let at_cancel = {
        let job = h.state().state.training.as_ref().expect("job");
        assert!(job.cancel_requested());
        job.job_id.expect("recorded")
    };
    step_until(&mut h, Duration::from_secs(60), |h| {
        h.state().state.training.as_ref().is_some_and(|j| !j.is_running())
    });
    h.run_steps(2);
    let job = h.state().state.training.as_ref().expect("job");
    assert!(matches!(job.ended, Some(JobEnd::Cancelled(_))), "{:?}", job.ended);
    let trained = idm_epochs(&h);
    assert!(trained < 400, "stopped early: {trained} epochs");
    assert_eq!(
        selected_dir(&h).as_deref(),
        Some(previous.as_path()),
        "the previous models stay selected"
    );
    let models_dir = dir.path().join("app-models");
    assert!(
        partial_folders(&models_dir).is_empty(),
        "no half-written models left"
    );
    let store = Store::open(&dir.path().join("study.sqlite3")).expect("store");
    let row = store.training_job(at_cancel).expect("job row");
    assert_eq!((row.kind, row.state), (JobKind::Dynamics, JobState::Cancelled));
    assert!(row.model_dir.is_none());
    let recorded = store.training_epochs(at_cancel).expect("epochs");
    assert_eq!(
        recorded.len(),
        trained,
        "every epoch the curve shows is in the store"
    );
    assert!(
        h.query_by_label_contains("the models from before stay selected")
            .is_some(),
        "the notice says so"
    );
}

#[test]
fn a_finished_training_is_selected_recorded_and_the_same_as_the_library_for_its_seed() {
    let (mut h, dir, _) = app_with_previous_models("finish");
    choose_preset(&mut h, "smoke");
    set_field(&mut h, "Trajectories", "20");
    set_field(&mut h, "IDM epochs", "3");
    set_field(&mut h, "FDM epochs", "2");
    set_field(&mut h, "Seed", "7");
    // Another store on this machine already trained its job 1 with these settings into the
    // models folder every store shares: this job must not write into it or fail on it.
    let models_dir = dir.path().join("app-models");
    let others = models_dir.join("job1-smoke-seed7");
    std::fs::create_dir_all(&others).expect("the other store's models");
    std::fs::write(others.join("model_set.json"), "{}").expect("write");
    h.get_by_label("Start training").click();
    h.run_steps(2);
    step_until(&mut h, Duration::from_secs(120), |h| {
        h.state().state.training.as_ref().is_some_and(|j| !j.is_running())
    });
    h.run_steps(2);
    let job = h.state().state.training.as_ref().expect("job");
    let Some(JobEnd::Finished(models)) = job.ended.clone() else {
        panic!("{:?}", job.ended)
    };
    let id = job.job_id.expect("id");
    assert_eq!(id, 1, "a fresh store's first job");
    assert_eq!(
        models,
        models_dir.join("job1-smoke-seed7-2"),
        "the next free name"
    );
    assert_eq!(
        std::fs::read_to_string(others.join("model_set.json")).expect("read"),
        "{}",
        "the other store's folder is left as it was"
    );
    assert_eq!(
        selected_dir(&h).as_deref(),
        Some(models.as_path()),
        "the new models are selected"
    );
    assert!(models.join("idm.bpk").is_file() && models.join("fdm.json").is_file());
    assert!(models.join("model_set.json").is_file());
    let store = Store::open(&dir.path().join("study.sqlite3")).expect("store");
    let row = store.training_job(id).expect("row");
    assert_eq!(row.state, JobState::Finished);
    assert_eq!(row.model_dir.as_deref(), Some(models.to_string_lossy().as_ref()));
    let settings: DynamicsJobSettings = serde_json::from_str(&row.settings_json).expect("settings");
    assert_eq!(
        (
            settings.preset.trajectories,
            settings.preset.idm.train.epochs,
            settings.preset.fdm.train.epochs,
            settings.seed
        ),
        (20, 3, 2, 7)
    );
    let recorded: Vec<EpochRow> = store.training_epochs(id).expect("epochs");
    assert_eq!(recorded.len(), 5);

    // The same settings through the library directly: the same data, the same losses.
    let bench = BenchConfig::default_sim();
    let mut arm = sim_bench(&bench).expect("sim");
    let data =
        collect_random_motion(&mut arm, &RandomMotion::new(&bench), 20, 7, &mut |_| {}).expect("collect");
    let (train, val) = data.split(settings.preset.validation_fraction, 7).expect("split");
    let cpu = backend::select(BackendChoice::Cpu).expect("cpu");
    let mut library = Vec::new();
    DynamicsModel::train(
        DynamicsKind::Idm,
        &train,
        &val,
        &settings.preset.idm,
        &cpu,
        &mut |r| {
            library.push(r.val_loss);
            fabco_learning::EpochControl::Continue(())
        },
    )
    .expect("idm");
    let app: Vec<f64> = recorded
        .iter()
        .filter(|e| e.model == "IDM")
        .map(|e| e.val_loss)
        .collect();
    assert_eq!(
        app, library,
        "the app's job trains what the library trains for this seed"
    );
}

#[test]
fn the_training_screen_shows_a_stored_job_with_its_curves() {
    let dir = FixedDir::new("fabco-app-training-golden");
    let store_path = dir.path().join("study.sqlite3");
    {
        let mut s = Store::open(&store_path).expect("store");
        let settings = DynamicsJobSettings::from_preset(
            fabco_learning::DynamicsPresetName::Smoke,
            &BenchConfig::default_sim(),
            0,
        );
        let id = s
            .create_training_job(
                JobKind::Dynamics,
                &serde_json::to_string(&settings).expect("json"),
                "flex (CPU)",
            )
            .expect("job");
        // A made-up but typical curve: falling, validation flattening, the best at epoch 9.
        let mut t = 0.0;
        for (model, epochs, scale) in [("IDM", 12, 1.0), ("FDM", 8, 0.5)] {
            let mut best = f64::INFINITY;
            for e in 1..=epochs {
                t += 0.8;
                let x = e as f64;
                let train_loss = scale * (0.2 / x + 0.01);
                let overfit = if x > 9.0 { 0.004 * (x - 9.0).powi(2) } else { 0.0 };
                let val_loss = scale * (0.25 / x + 0.012 + overfit);
                let is_best = val_loss < best;
                best = best.min(val_loss);
                s.record_epoch(
                    id,
                    &EpochRow {
                        model: model.into(),
                        epoch: e,
                        epochs,
                        train_loss,
                        val_loss,
                        is_best,
                        elapsed_s: t,
                    },
                )
                .expect("epoch");
            }
        }
        s.end_training_job(id, JobState::Finished, None, Some("app-models/job1-smoke-seed0"))
            .expect("end");
    }
    let state = AppState::new(app_common::options(
        dir.path(),
        BenchConfig::default_sim(),
        vec![],
    ))
    .expect("state");
    let mut h = app_common::harness(state, [1100.0, 1000.0], true);
    h.state_mut().show_screen(ScreenId::TRAINING);
    h.run_steps(4);
    assert!(h.query_by_label_contains("IDM 0.0398 (epoch 9)").is_some());
    snapshot(&mut h, "app_training");
}

/// A store filled by the scripted synthetic study (`fabco study --preset smoke --write-store`
/// in-process: one shipped participant, both conditions), with the study's IDM / FDM beside it.
fn study_store(dir: &Path) -> (PathBuf, PathBuf) {
    use fabco_hw::sim::ParticipantConfig;
    use fabco_learning::{FeasibilitySettings, LabelSource, StudyConfig, StudyPreset, run_study};
    let bench = BenchConfig::default_sim();
    let mut preset = StudyPreset::by_name("smoke").expect("preset");
    preset.dynamics = preset.dynamics.with_control_period(bench.arm.control_period_secs);
    preset.trials = 1;
    let participant = ParticipantConfig::shipped().remove(0);
    let profiles = vec![(
        participant.name.clone(),
        toml::to_string(&participant).expect("profile"),
    )];
    let dynamics = dir.join("study-dynamics");
    let cfg = StudyConfig {
        preset,
        seed: 0,
        dynamics_seed: None,
        participants: vec![participant],
        feasibility: FeasibilitySettings::default(),
        dynamics_cache: Some(dynamics.clone()),
        labels: LabelSource::Idm,
        weighting: fabco_learning::WeightingRule::W,
        made_by: "the app_training test's smoke study".into(),
    };
    let cpu = backend::select(BackendChoice::Cpu).expect("cpu");
    let results = run_study(&bench, &cfg, &cpu, None, &mut |_| {}).expect("study");
    let store_path = dir.join("study.sqlite3");
    let mut store = Store::open(&store_path).expect("store");
    let (idm, fdm) = fabco::dynamics_models::register(&mut store, &dynamics, "test").expect("register");
    let dir = dynamics.display().to_string();
    let scoring_id = store
        .register_scoring(&fabco::store::NewScoring {
            scoring: &results.scoring,
            idm_model_id: Some(idm),
            fdm_model_id: Some(fdm),
            model_dir: Some(&dir),
        })
        .expect("scoring");
    store
        .import_study(
            &results,
            scoring_id,
            "smoke-",
            &profiles,
            &fabco::domain::BenchIdentity::simulated(),
        )
        .expect("import");
    (store_path, dynamics)
}

#[test]
#[expect(
    clippy::too_many_lines,
    reason = "one end-to-end scenario, read top to bottom as a user runs it"
)]
fn the_four_policies_train_from_a_scripted_session_and_their_evaluation_is_table_one() {
    let dir = FixedDir::new("fabco-app-training-policies");
    let (store_path, dynamics) = study_store(dir.path());
    let participant = {
        let s = Store::open(&store_path).expect("store");
        let p = s.participants().expect("participants");
        assert_eq!(p.len(), 1);
        p[0].clone()
    };
    let state = AppState::new(app_common::options(
        dir.path(),
        BenchConfig::default_sim(),
        vec![dynamics.clone()],
    ))
    .expect("state");
    let mut h = app_common::harness(state, [1100.0, 1000.0], true);
    h.state_mut().show_screen(ScreenId::TRAINING);
    h.run_steps(3);
    assert_eq!(selected_dir(&h).as_deref(), Some(dynamics.as_path()));
    h.get_by_label_contains(&format!(
        "{}: 6 accepted with feedback, 6 without",
        participant.code
    ))
    .click();
    h.run_steps(2);
    h.get_by_label("Train the four policies").click();
    h.run_steps(2);
    step_until(&mut h, Duration::from_secs(300), |h| {
        h.state().state.training.as_ref().is_some_and(|j| !j.is_running())
    });
    h.run_steps(2);
    let job = h.state().state.training.as_ref().expect("job");
    let Some(JobEnd::Finished(folder)) = job.ended.clone() else {
        panic!("{:?}", job.ended)
    };
    assert_eq!(job.curves.len(), 4, "one curve per method");
    let id = job.job_id.expect("id");
    let store = Store::open(&store_path).expect("store");
    let row = store.training_job(id).expect("row");
    assert_eq!((row.kind, row.state), (JobKind::Policies, JobState::Finished));
    let epochs = store.training_epochs(id).expect("epochs");
    assert_eq!(epochs.len(), 4 * 4, "4 methods x 4 epochs of the smoke preset");
    // The four policies are registered by hash beside the dynamics models.
    let policies: Vec<_> = store
        .models()
        .expect("models")
        .into_iter()
        .filter(|m| m.kind == ModelKind::Policy)
        .collect();
    assert_eq!(policies.len(), 4, "{policies:?}");
    for m in &policies {
        assert!(m.path.starts_with(&folder.display().to_string()), "{}", m.path);
        assert_eq!(
            m.sha256,
            fabco::dynamics_models::sha256_file(Path::new(&m.path)).expect("hash")
        );
    }
    let cpu = backend::select(BackendChoice::Cpu).expect("cpu");
    let idm = DynamicsModel::load(&dynamics, DynamicsKind::Idm, &cpu.device).expect("idm");
    let range = &idm.meta.normalization.action;
    // The job trained on the bench's own scoring (the same model set the study scored with):
    // recorded on the job, and on every policy with the demonstrations it scored.
    let bench_scoring = store
        .demonstrations(store.sessions().expect("sessions")[0].id)
        .expect("demonstrations")
        .iter()
        .find_map(|d| d.scoring_id)
        .expect("a bench scoring");
    assert_eq!(store.job_scoring(id).expect("job scoring"), Some(bench_scoring));
    let scoring = store.scoring(bench_scoring).expect("scoring").scoring;
    assert!(scoring.is_recorded(), "{scoring:?}");
    for method in fabco_learning::Method::ALL {
        let p = fabco_learning::Policy::load(
            &fabco::jobs::policies::policy_dir(&folder, &participant.code, method),
            &cpu.device,
        )
        .expect("policy");
        assert_eq!(p.meta.method, method);
        assert_eq!(
            p.meta.trained_on,
            vec![fabco_learning::policy::ScoringUse {
                scoring: scoring.clone(),
                demonstrations: 6,
            }],
            "{method:?} records the scoring of its demonstrations"
        );
        let a = p.act(&[[0.0; 12], [0.3; 12]]).expect("act");
        for row in a {
            for (k, v) in row.iter().enumerate() {
                assert!(
                    v.is_finite() && *v >= range.min[k] - 1e-9 && *v <= range.max[k] + 1e-9,
                    "{method:?} axis {k}: {v} outside the IDM's action range"
                );
            }
        }
    }

    // Evaluate them (3 paired trials per policy) and read Table I on the Results screen.
    h.state_mut().show_screen(ScreenId::EVALUATE);
    h.run_steps(3);
    set_field(&mut h, "Trials per policy", "3");
    h.get_by_label("Run the evaluation").click();
    h.run_steps(2);
    step_until(&mut h, Duration::from_secs(300), |h| {
        h.state()
            .state
            .training
            .as_ref()
            .is_some_and(|j| j.kind == JobKind::Evaluation && !j.is_running())
    });
    h.run_steps(3);
    let eval = h.state().state.training.as_ref().expect("job");
    assert!(
        matches!(eval.ended, Some(JobEnd::Finished(_))),
        "{:?}",
        eval.ended
    );
    let eval_id = eval.job_id.expect("id");
    let rollouts = store.rollouts(eval_id).expect("rollouts");
    assert_eq!(
        rollouts.len(),
        4 * 3,
        "3 trials of each of the 4 policies in the store"
    );
    assert!(
        h.query_by_label_contains(&format!("{} FABCO:", participant.code))
            .is_some(),
        "the Evaluate screen lists the policies"
    );
    snapshot(&mut h, "app_evaluate");
    h.state_mut().show_screen(ScreenId::RESULTS);
    h.run_steps(3);
    for method in fabco_learning::Method::ALL {
        let of: Vec<_> = rollouts.iter().filter(|(_, m, _)| *m == method).collect();
        let ok = of.iter().filter(|(_, _, r)| r.outcome.is_success()).count();
        let text = format!(" % ({ok}/3) [");
        let shown = h.query_all_by_label_contains(&text).count();
        assert!(shown >= 1, "{method:?}: Table I shows {ok}/3 as the store holds");
    }
    let table = fabco::results::table_one(&store)
        .expect("table")
        .expect("an evaluation");
    assert_eq!(table.job_id, eval_id);
    assert_eq!(table.cells.len(), 4);
    assert_eq!(
        table.scoring_id,
        Some(bench_scoring),
        "the evaluation names the policies' scoring"
    );
    let provenance = fabco::results::scoring_provenance(&store, Some(&table)).expect("provenance");
    assert!(!provenance.differs(), "{:?}", provenance.lines());
    assert!(
        h.query_by_label_contains("Table I's policies were trained on the same scoring")
            .is_some(),
        "the Results screen names the scoring"
    );
    snapshot(&mut h, "app_results_table1");
    evaluate_on_the_ur_twin(&mut h, &store);
    export_the_demonstrations_as_a_lerobot_dataset(&mut h, &store);
}

/// The Results screen's LeRobot button writes the store's demonstrations as a dataset into a
/// new folder inside the export folder, each time a new one.
fn export_the_demonstrations_as_a_lerobot_dataset(h: &mut Harness<'static, FabcoApp>, store: &Store) {
    let out = store.path().with_file_name("report");
    h.state_mut().show_screen(ScreenId::RESULTS);
    h.run_steps(3);
    app_common::retype_the_text_field(h, &out.display().to_string());
    for folder in ["lerobot", "lerobot-2"] {
        h.get_by_label("Export demonstrations (LeRobot v3)").click();
        h.run_steps(3);
        let dataset = fabco::lerobot::read::read_dataset(&out.join(folder)).expect("a dataset");
        let accepted = store
            .all_demonstrations()
            .expect("demos")
            .iter()
            .filter(|d| d.status != fabco::domain::AttemptStatus::Rejected)
            .count();
        assert_eq!(
            dataset.episodes.len(),
            accepted,
            "{folder}: one episode per accepted or redone demonstration"
        );
    }
}

/// The Setup screen's bench selector points the app at a UR5e twin and checks the connection;
/// the evaluation then runs trial by trial on it, each trial after the operator's go (the
/// button or Enter) in the operator window.
fn evaluate_on_the_ur_twin(h: &mut Harness<'static, FabcoApp>, store: &Store) {
    use fabco_hw::ur::{TwinOptions, UrTwin};
    let bench = BenchConfig::default_sim();
    let twin = UrTwin::start(&bench, &TwinOptions::default()).expect("twin");
    let twin_bench = twin.bench_config(&bench);
    h.state_mut().show_screen(ScreenId::SETUP);
    h.run_steps(3);
    h.get_by_label("Arm, motion capture, gripper, encoder").click();
    h.run_steps(2);
    h.get_by_label("Arm").click();
    h.run_steps(2);
    h.get_by_label("UR5e over RTDE (or its twin: fabco twin)").click();
    h.run_steps(2);
    assert!(
        h.query_by_label("RTDE port").is_some(),
        "the UR5e's host and ports are shown"
    );
    snapshot(h, "app_setup_ur5e");
    // The ports of the twin are free ones; the fields show what is set.
    h.state_mut().state.bench.robot.ur5e = twin_bench.robot.ur5e.clone();
    h.run_steps(2);
    h.get_by_label("Check connection").click();
    // The check runs on a worker: the window draws on while it waits for the controller.
    let asked = Instant::now();
    while h
        .query_by_label_contains(
            "controller 5.15.0, robot mode RUNNING, safety mode NORMAL, control program running",
        )
        .is_none()
    {
        assert!(
            asked.elapsed() < Duration::from_secs(30),
            "the check reports the twin's controller"
        );
        h.run_steps(1);
        std::thread::sleep(Duration::from_millis(10));
    }

    h.state_mut().show_screen(ScreenId::EVALUATE);
    h.run_steps(3);
    set_field(h, "Trials per policy", "2");
    h.get_by_label("Run the evaluation").click();
    h.run_steps(2);
    // Answer each prompt once: the button for even ones, Enter for odd ones.
    let mut answered: Vec<(String, usize)> = Vec::new();
    let start = Instant::now();
    while h
        .state()
        .state
        .training
        .as_ref()
        .is_some_and(|j| j.kind == JobKind::Evaluation && j.is_running())
    {
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "the evaluation did not end"
        );
        h.run_steps(1);
        let Some(p) = h.state().state.operator.prompt() else {
            std::thread::sleep(Duration::from_millis(5));
            continue;
        };
        if answered.contains(&(p.policy.clone(), p.trial)) {
            continue;
        }
        // The window appears on the frames after the prompt (egui sizes a new window first).
        h.run_steps(2);
        assert!(
            h.query_by_label_contains(&format!(
                "{}: trial {} of 2 on the UR5e at 127.0.0.1",
                p.policy,
                p.trial + 1
            ))
            .is_some(),
            "the operator window names the trial"
        );
        if answered.is_empty() {
            snapshot(h, "app_operator_prompt");
        }
        if answered.len().is_multiple_of(2) {
            h.get_by_label("Start trial (Enter)").click();
        } else {
            h.key_press(Key::Enter);
        }
        answered.push((p.policy.clone(), p.trial));
        h.run_steps(1);
    }
    h.run_steps(2);
    assert_eq!(answered.len(), 8, "one go per trial: {answered:?}");
    let eval = h.state().state.training.as_ref().expect("job");
    assert!(
        matches!(eval.ended, Some(JobEnd::Finished(_))),
        "{:?}",
        eval.ended
    );
    let rollouts = store.rollouts(eval.job_id.expect("id")).expect("rollouts");
    assert_eq!(
        rollouts.len(),
        4 * 2,
        "2 trials of each of the 4 policies, on the twin"
    );
    replay_on_the_ur_twin(h, store);
    drop(twin);
}

/// The Sessions screen replays an accepted demonstration on the twin after the operator's go;
/// the arm goes where the simulator takes the same actions.
fn replay_on_the_ur_twin(h: &mut Harness<'static, FabcoApp>, store: &Store) {
    use fabco::jobs::replay::{ReplayActions, motion_of};
    h.state_mut().show_screen(ScreenId::SESSIONS);
    h.run_steps(3);
    h.get_by_label("Replay on the UR5e at 127.0.0.1").click();
    h.run_steps(1);
    step_until(h, Duration::from_secs(60), |h| {
        h.state().state.operator.prompt().is_some()
    });
    h.run_steps(2);
    assert!(
        h.query_all_by_label_contains("trial 1 of 1 on the UR5e").count() == 1,
        "the operator window asks for the replay"
    );
    h.get_by_label("Start trial (Enter)").click();
    step_until(h, Duration::from_secs(60), |h| {
        h.state().state.replay.as_ref().is_some_and(|r| !r.is_running())
    });
    h.run_steps(2);
    let run = h.state().state.replay.as_ref().expect("replay");
    let on_twin = run.result().cloned().expect("ended").expect("replayed");
    assert_eq!(
        run.actions,
        ReplayActions::Idm,
        "the stored IDM labels are played"
    );
    let demo = store
        .load_demonstration(run.demonstration_id)
        .expect("demonstration");
    let motion = motion_of(&demo, BenchConfig::default_sim().arm.control_period_secs).expect("motion");
    let mut sim = sim_bench(&BenchConfig::default_sim()).expect("sim");
    let on_sim = fabco_learning::replay_on_arm(
        &mut sim,
        &motion.poses,
        &motion.actions,
        &mut fabco_learning::Unattended,
    )
    .expect("sim replay");
    assert_eq!(on_twin.tcp.len(), motion.poses.len());
    let worst = on_twin
        .tcp
        .iter()
        .zip(&on_sim.tcp)
        .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-9,
        "the twin's replay differs from the simulator's by {worst:e}"
    );
    let shown = format!(
        "at most {:.1} mm from the demonstration",
        on_sim.max_deviation_m * 1000.0
    );
    assert!(
        h.query_by_label_contains(&shown).is_some(),
        "the screen shows {shown}"
    );
    assert!(on_sim.max_deviation_m > 0.0 && on_sim.max_deviation_m < 0.2);
    snapshot(h, "app_sessions_replay");
}
