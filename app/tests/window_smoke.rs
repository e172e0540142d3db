//! The real window under Xvfb: `fabco app --script accept-one` sets up a participant, records
//! one synthetic demonstration, accepts it and quits; it must exit 0 and the store must hold
//! the demonstration. `scripts/test` installs xvfb; without `xvfb-run` this test fails.

use crate::support;

use std::process::Command;

use fabco::domain::AttemptStatus;
use fabco::store::Store;

/// `xvfb-run [prefix...] fabco` in `dir` with the CPU backend, a private data folder and quiet
/// logs (the caller adds fabco's arguments). `prefix` runs the app through another program (the
/// kill test's shell, which writes the app's pid).
fn under_xvfb(dir: &std::path::Path, prefix: &[&str]) -> Command {
    assert!(
        Command::new("xvfb-run").arg("--help").output().is_ok(),
        "xvfb-run is missing: run scripts/test (it installs xvfb) or `apt-get install xvfb`"
    );
    let mut c = Command::new("xvfb-run");
    c.args(["-a", "-s", "-screen 0 1280x800x24"])
        .args(prefix)
        .arg(env!("CARGO_BIN_EXE_fabco"))
        .current_dir(dir)
        .env("FABCO_BACKEND", "cpu")
        .env("XDG_DATA_HOME", dir.join("xdg-data"))
        .env("RUST_LOG", "warn");
    c
}

#[test]
fn a_scripted_session_in_a_real_window_stores_one_demonstration() {
    let dir = tempfile::tempdir().expect("tmp");
    let models = support::smoke_models(dir.path());
    let out = under_xvfb(dir.path(), &[])
        .args([
            "--store",
            "window.sqlite3",
            "app",
            "--script",
            "accept-one",
            "--hold-feedback-secs",
            "0.5",
            "--msaa",
            "1",
            "--models",
        ])
        .arg(&models)
        .output()
        .expect("run xvfb-run");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "the scripted session failed:\n{text}");
    assert!(text.contains("script: demonstration"), "{text}");
    let store = Store::open(&dir.path().join("window.sqlite3")).expect("store");
    let rows = store.all_demonstrations().expect("rows");
    let accepted: Vec<_> = rows
        .iter()
        .filter(|r| r.status == AttemptStatus::Accepted)
        .collect();
    assert_eq!(accepted.len(), 1, "{rows:?}");
    assert!(accepted[0].frames > 100 && accepted[0].steps > 10);
    assert!(accepted[0].mean_w.is_some_and(|w| (0.0..=1.0).contains(&w)));
}

/// `fabco app --script train-starter` under Xvfb, killed with SIGKILL once the job has recorded
/// an epoch (its models half-written in their `.partial` folder): the next start marks the job
/// interrupted, removes the folder, and no model of that job is offered.
#[test]
fn an_app_killed_mid_training_leaves_no_model_and_its_job_is_marked_interrupted() {
    use fabco::gui::{AppOptions, AppState};
    use fabco::store::JobState;
    use std::time::{Duration, Instant};

    let dir = tempfile::tempdir().expect("tmp");
    let store_path = dir.path().join("window.sqlite3");
    let models_dir = dir.path().join("xdg-data").join("fabco").join("models");
    let mut child = under_xvfb(
        dir.path(),
        &["sh", "-c", "\"$0\" \"$@\" & echo $! > app.pid; wait"],
    )
    .args([
        "--store",
        "window.sqlite3",
        "app",
        "--script",
        "train-starter",
        "--hold-feedback-secs",
        "600",
        "--msaa",
        "1",
    ])
    .spawn()
    .expect("run xvfb-run");
    let start = Instant::now();
    let partial = models_dir.join("job1-starter-seed0.partial");
    loop {
        assert!(
            start.elapsed() < Duration::from_secs(600),
            "the training never recorded an epoch"
        );
        std::thread::sleep(Duration::from_millis(100));
        let Ok(s) = Store::open(&store_path) else { continue };
        if s.training_epochs(1).is_ok_and(|e| !e.is_empty()) && partial.is_dir() {
            break;
        }
    }
    let pid = std::fs::read_to_string(dir.path().join("app.pid")).expect("pid");
    let killed = Command::new("kill")
        .args(["-9", pid.trim()])
        .status()
        .expect("kill");
    assert!(killed.success());
    let _ = child.wait();
    {
        let s = Store::open(&store_path).expect("store");
        assert_eq!(
            s.training_job(1).expect("row").state,
            JobState::Running,
            "cut off"
        );
    }
    let state = AppState::new(AppOptions {
        store_path: store_path.clone(),
        bench: fabco_hw::BenchConfig::default_sim(),
        model_roots: vec![],
        models_dir: models_dir.clone(),
        backend: fabco_learning::BackendChoice::Cpu,
        msaa: 1,
        script: None,
        frame_stats: false,
        full_quality: false,
    })
    .expect("the app starts again");
    let row = state.store.training_job(1).expect("row");
    assert_eq!(row.state, JobState::Interrupted);
    assert!(row.model_dir.is_none());
    assert!(!partial.exists(), "the half-written folder is removed");
    assert!(!models_dir.join("job1-starter-seed0").exists());
    assert!(
        state.model_sets.is_empty(),
        "no model of the cut-off job is offered"
    );
    assert!(!state.store.training_epochs(1).expect("epochs").is_empty());
}
