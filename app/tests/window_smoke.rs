//! The real window under Xvfb: `fabco app --script accept-one` sets up a participant, records
//! one synthetic demonstration, accepts it and quits; it must exit 0 and the store must hold
//! the demonstration. `scripts/test` installs xvfb; without `xvfb-run` this test fails.

mod support;

use std::process::Command;

use fabco::store::{AttemptStatus, Store};

#[test]
fn a_scripted_session_in_a_real_window_stores_one_demonstration() {
    assert!(
        Command::new("xvfb-run").arg("--help").output().is_ok(),
        "xvfb-run is missing: run scripts/test (it installs xvfb) or `apt-get install xvfb`"
    );
    let dir = tempfile::tempdir().expect("tmp");
    let models = support::smoke_models(dir.path());
    let out = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x800x24"])
        .arg(env!("CARGO_BIN_EXE_fabco"))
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
        .current_dir(dir.path())
        .env("FABCO_BACKEND", "cpu")
        .env("XDG_DATA_HOME", dir.path().join("xdg-data"))
        .env("RUST_LOG", "warn")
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
