//! Helpers shared by the app's process-level tests (included with `mod support;`).

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// `fabco` with the CPU backend, a private data folder and quiet logs, in `dir`.
pub fn fabco_command(dir: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_fabco"));
    c.current_dir(dir)
        .env("FABCO_BACKEND", "cpu")
        .env("XDG_DATA_HOME", dir.join("xdg-data"))
        .env("RUST_LOG", "warn");
    c
}

/// Run `fabco args` in `dir`; panics with its output when it fails.
pub fn fabco_ok(dir: &Path, args: &[&str]) -> String {
    let out = fabco_command(dir).args(args).output().expect("run fabco");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "fabco {args:?} failed:\n{text}");
    text
}

/// Smoke-sized IDM/FDM trained by the project's own commands, in `dir/models`.
pub fn smoke_models(dir: &Path) -> PathBuf {
    fabco_ok(dir, &["collect", "--preset", "smoke", "--out", "robot.csv"]);
    fabco_ok(
        dir,
        &[
            "train-dynamics",
            "--preset",
            "smoke",
            "--data",
            "robot.csv",
            "--out",
            "models",
        ],
    );
    dir.join("models")
}

/// A real captured take of shipped participant `participant` (an index of
/// `ParticipantConfig::shipped()`), drawn from `seed`: its tracker frames and its demonstration
/// (no models needed).
pub fn tracked_take(seed: u64, participant: usize) -> (Vec<fabco_hw::TrackerFrame>, fabco_hw::Demonstration) {
    use fabco_hw::sim::{Participant, ParticipantConfig};
    use fabco_hw::{BenchConfig, TaskScene};
    use rand::SeedableRng;

    let bench = BenchConfig::default_sim();
    let scene = TaskScene::new(&bench);
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let person = Participant::new(ParticipantConfig::shipped().remove(participant), &bench);
    let take = fabco_learning::pipeline::simulated_take(
        &scene,
        &bench,
        &mut rng,
        &mut |start, rng| person.demonstrate(&scene, start, rng),
        &mut |_| {},
    )
    .expect("a tracked take");
    (take.frames, take.demonstration)
}
