//! The CLI end to end with the smoke preset: collect, train, evaluate.

use std::process::Command;

fn fabco(args: &[&str], dir: &std::path::Path) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_fabco"))
        .args(args)
        .current_dir(dir)
        .env("FABCO_BACKEND", "cpu")
        .output()
        .expect("run fabco");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "fabco {args:?} failed:\n{text}");
    text
}

#[test]
fn smoke_preset_collects_trains_and_evaluates() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = fabco(&["collect", "--preset", "smoke"], dir.path());
    assert!(out.contains("wrote 40 trajectories (2000 samples)"), "{out}");
    let out = fabco(&["train-dynamics", "--preset", "smoke"], dir.path());
    assert!(
        out.contains("idm: best validation L1") && out.contains("fdm: best validation L1"),
        "{out}"
    );
    assert!(dir.path().join("runs/smoke/dynamics/idm.bpk").exists());
    assert!(dir.path().join("runs/smoke/dynamics/fdm.json").exists());
    let out = fabco(
        &["eval-dynamics", "--preset", "smoke", "--json", "eval.json"],
        dir.path(),
    );
    assert!(
        out.contains("IDM on 8 validation trajectories") && out.contains("deg/s"),
        "{out}"
    );
    let evals: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("eval.json")).expect("json"))
            .expect("parse");
    assert_eq!(evals.as_array().map(Vec::len), Some(2));
}

#[test]
fn bad_input_gives_a_clear_error() {
    let dir = tempfile::tempdir().expect("tmp");
    std::fs::create_dir_all(dir.path().join("runs/smoke")).expect("mkdir");
    std::fs::write(
        dir.path().join("runs/smoke/robot_motion.csv"),
        "trajectory,step\n0,0\n",
    )
    .expect("write");
    let out = Command::new(env!("CARGO_BIN_EXE_fabco"))
        .args(["train-dynamics", "--preset", "smoke"])
        .current_dir(dir.path())
        .output()
        .expect("run");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("header"), "{err}");
    let bench = dir.path().join("bench.toml");
    std::fs::write(
        &bench,
        fabco_hw::config::DEFAULT_BENCH_TOML.replace("dls_damping = 0.002", "dls_damping = -3"),
    )
    .expect("write");
    let out = Command::new(env!("CARGO_BIN_EXE_fabco"))
        .args(["collect", "--preset", "smoke", "--bench"])
        .arg(&bench)
        .current_dir(dir.path())
        .output()
        .expect("run");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("arm.dls_damping"));
}

#[test]
fn runs_without_a_subcommand() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = fabco(&[], dir.path());
    assert!(out.contains("random trajectory 2: 50 samples"), "{out}");
}
