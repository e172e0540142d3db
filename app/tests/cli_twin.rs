//! `fabco twin` and a bench that names the twins: `fabco collect` through the real UR driver
//! gives the simulator's data, and `fabco check-bench` reaches every twin through its driver.

use crate::support;

use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

struct KillOnDrop(Child);

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `fabco twin` on free ports with `extra` arguments, as a child; returns it and the bench
/// file it wrote (waited for).
fn start_twins(dir: &Path, extra: &[&str]) -> (KillOnDrop, PathBuf) {
    let bench = dir.join("twins.toml");
    let child = support::fabco_command(dir)
        .args([
            "twin",
            "--rtde-port",
            "0",
            "--script-port",
            "0",
            "--dashboard-port",
            "0",
        ])
        .args(extra)
        .arg("--write-bench")
        .arg(&bench)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start the twins");
    let twins = KillOnDrop(child);
    let deadline = Instant::now() + Duration::from_secs(30);
    while !bench.exists() {
        assert!(Instant::now() < deadline, "the twin wrote no bench file");
        std::thread::sleep(Duration::from_millis(20));
    }
    (twins, bench)
}

fn read_csv(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .expect("csv")
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|f| f.trim().parse::<f64>().expect("number"))
                .collect()
        })
        .collect()
}

#[test]
fn collect_through_the_twin_equals_the_simulator() {
    let dir = tempfile::tempdir().expect("tmp");
    let (_twin, bench) = start_twins(dir.path(), &["--stepped"]);
    let text = std::fs::read_to_string(&bench).expect("bench");
    assert!(text.contains("kind = \"ur5e\""), "{text}");
    let collect = ["collect", "--trajectories", "3", "--seed", "4", "--out"];
    // On a UR5e bench random motion waits for the operator's go: with nobody at the terminal
    // (standard input closed) it does not start, and nothing is written.
    let mut refused = vec!["--bench", "twins.toml"];
    refused.extend(collect);
    refused.push("refused.csv");
    let out = support::fabco_command(dir.path())
        .args(&refused)
        .stdin(Stdio::null())
        .output()
        .expect("run fabco");
    let text = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{text}");
    assert!(
        text.contains("random motion on the UR5e at 127.0.0.1 was not started: the operator cancelled it")
            && text.contains("Clear the workspace"),
        "{text}"
    );
    assert!(!dir.path().join("refused.csv").exists());
    let mut through_ur = vec!["--bench", "twins.toml"];
    through_ur.extend(collect);
    through_ur.extend(["ur.csv", "--unattended"]);
    let out = support::fabco_ok(dir.path(), &through_ur);
    assert!(out.contains("UR5e at 127.0.0.1"), "{out}");
    let mut on_sim = collect.to_vec();
    on_sim.push("sim.csv");
    support::fabco_ok(dir.path(), &on_sim);
    let ur = read_csv(&dir.path().join("ur.csv"));
    let sim = read_csv(&dir.path().join("sim.csv"));
    assert_eq!(ur.len(), sim.len());
    assert_eq!(ur.len(), 150, "3 trajectories of 50 samples");
    let worst = ur
        .iter()
        .zip(&sim)
        .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
        .fold(0.0, f64::max);
    // The CSV keeps 10 significant digits: equal up to its last digit.
    assert!(
        worst < 1e-8,
        "the twin's data differs from the simulator's by {worst:e}"
    );
}

#[test]
fn check_bench_reaches_every_twin_through_the_real_drivers() {
    let dir = tempfile::tempdir().expect("tmp");
    let (_twins, _bench) = start_twins(dir.path(), &["--natnet-port", "0", "--gripper", "--encoder"]);
    let out = support::fabco_ok(
        dir.path(),
        &["--bench", "twins.toml", "check-bench", "--seconds", "0.5"],
    );
    for want in [
        "ok    arm: UR5e at 127.0.0.1",
        "robot mode RUNNING, safety mode NORMAL",
        "ok    motion capture: OptiTrack NatNet at 127.0.0.1 (bitstream 4.1.0.0",
        "`interface` id 1 and `pipette` id 2",
        "ok    gripper: RH-P12-RN(A) id 1",
        "model 35073",
        "ok    finger encoder: /dev/pts/",
    ] {
        assert!(out.contains(want), "missing {want:?} in:\n{out}");
    }
}
