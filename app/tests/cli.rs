//! The CLI end to end with the smoke preset: collect, train, evaluate.

use crate::support;

fn fabco(args: &[&str], dir: &std::path::Path) -> String {
    support::fabco_ok(dir, args)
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
    // The IDM's labels against the commands sent, one row per speed bin.
    assert!(out.contains("IDM labels on the validation trajectories"), "{out}");
    assert_eq!(out.matches("| robot motion |").count(), 4, "{out}");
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
    let out = support::fabco_command(dir.path())
        .args(["train-dynamics", "--preset", "smoke"])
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
    let out = support::fabco_command(dir.path())
        .args(["collect", "--preset", "smoke", "--bench"])
        .arg(&bench)
        .output()
        .expect("run");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("arm.dls_damping"));
}

#[test]
fn the_text_demo_runs() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = fabco(&["demo"], dir.path());
    assert!(out.contains("random trajectory 2: 50 samples"), "{out}");
}

#[test]
fn without_a_display_the_app_exits_non_zero_with_one_clear_line() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = support::fabco_command(dir.path())
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env("RUST_LOG", "off")
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("fabco study") && err.contains("xvfb-run"), "{err}");
    assert!(out.stdout.is_empty());
}

#[test]
fn renders_a_pose_csv_and_a_turntable() {
    let dir = tempfile::tempdir().expect("tmp");
    let mut csv = String::from("x_m,y_m,z_m,w\n");
    for i in 0..30 {
        let t = i as f64 / 29.0;
        csv.push_str(&format!(
            "{},{},{},{}\n",
            0.1 * (t * 6.0).cos(),
            0.1 * (t * 6.0).sin(),
            -0.1 + 0.2 * t,
            t
        ));
    }
    std::fs::write(dir.path().join("path.csv"), csv).expect("write");
    let out = fabco(
        &[
            "render", "path.csv", "--out", "view.png", "--size", "160x120", "--time", "2",
        ],
        dir.path(),
    );
    assert!(out.contains("wrote view.png (160x120"), "{out}");
    let img = fabco_render::export::load_png(&dir.path().join("view.png")).expect("png");
    assert_eq!((img.width, img.height), (160, 120));
    let out = fabco(
        &[
            "render",
            "path.csv",
            "--out",
            "spin.png",
            "--size",
            "80x60",
            "--turntable",
            "4",
        ],
        dir.path(),
    );
    assert!(out.contains("4-frame turntable"), "{out}");
    let bytes = std::fs::read(dir.path().join("spin.png")).expect("apng");
    // An animated PNG carries an animation-control chunk.
    assert!(bytes.windows(4).any(|w| w == b"acTL"));
    // A NaN pose is a clear error.
    std::fs::write(dir.path().join("bad.csv"), "x_m,y_m,z_m,w\n0,0,0,1\nNaN,0,0,1\n").expect("write");
    let out = support::fabco_command(dir.path())
        .args(["render", "bad.csv", "--out", "x.png"])
        .output()
        .expect("run");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("pose 1 is not finite"));
}

#[test]
#[expect(
    clippy::too_many_lines,
    reason = "one end-to-end scenario, read top to bottom as a user runs it"
)]
fn smoke_study_writes_all_four_outputs() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = fabco(
        &[
            "study",
            "--preset",
            "smoke",
            "--seed",
            "1",
            "--out",
            "study",
            // Naming a store writes the study there (no --write-store needed).
            "--store",
            "study.sqlite3",
        ],
        dir.path(),
    );
    // Printed: Table I, the feasibility comparison, the transition, sigma_w.
    for section in [
        "## Table I",
        "| P1 |",
        "| P4 |",
        "## Which models scored w",
        "## Feasibility with vs without feedback",
        "## Feasibility transition",
        "## Demonstrations (insertion monitor",
        "## Action labels against the true commands",
        "| demonstrations | near vial | IDM |",
        "## sigma_w",
        "calibrated:",
    ] {
        assert!(out.contains(section), "missing `{section}` in:\n{out}");
    }
    let read = |name: &str| std::fs::read_to_string(dir.path().join("study").join(name)).expect(name);
    let table1 = read("table1.csv");
    // 4 participants x 4 methods, each with 4 trials.
    assert_eq!(table1.lines().count(), 1 + 16, "{table1}");
    for line in table1.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f[3], "4", "{line}");
        let rate: f64 = f[4].parse().expect("rate");
        let (lo, hi): (f64, f64) = (f[5].parse().expect("lo"), f[6].parse().expect("hi"));
        assert!((0.0..=1.0).contains(&rate) && lo <= rate && rate <= hi, "{line}");
    }
    let feas = read("feasibility.csv");
    // One row per demonstration: 4 participants x 2 conditions x 6.
    assert_eq!(feas.lines().count(), 1 + 48, "{feas}");
    for line in feas.lines().skip(1) {
        let w: f64 = line.rsplit(',').next().expect("w").parse().expect("mean w");
        assert!((0.0..=1.0).contains(&w), "{line}");
    }
    let transition = read("transition.csv");
    assert_eq!(transition.lines().count(), 1 + 6, "{transition}");
    // Per participant and condition: 6 demonstrations each, every one checked for insertion.
    let summary = read("demonstration_summary.csv");
    assert_eq!(summary.lines().count(), 1 + 4 * 2, "{summary}");
    for line in summary.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let (n, inserted): (usize, usize) = (f[2].parse().expect("n"), f[3].parse().expect("inserted"));
        let failed: usize = f[4]
            .split(';')
            .filter(|s| !s.is_empty())
            .map(|s| {
                s.rsplit(':')
                    .next()
                    .expect("count")
                    .parse::<usize>()
                    .expect("count")
            })
            .sum();
        assert_eq!((n, inserted + failed), (6, 6), "{line}");
        let (rows, near): (f64, f64) = (f[5].parse().expect("rows"), f[6].parse().expect("near"));
        assert!(rows > 10.0 && (0.0..=rows).contains(&near), "{line}");
    }
    let sigma = read("sigma_w.csv");
    let row: Vec<f64> = sigma
        .lines()
        .nth(1)
        .expect("row")
        .split(',')
        .map(|v| v.parse().expect("num"))
        .collect();
    assert!((row[0] - 0.15).abs() < 1e-12 && row[2] > 0.0, "{sigma}");
    assert!(read("report.md").contains("## Table I"));
    // The report's tables and figure, as `fabco report` writes them from a store.
    for name in ["table1.md", "feasibility.md", "transition.md", "transition.png"] {
        assert!(dir.path().join("study").join(name).is_file(), "{name}");
    }
    // Every demonstration step and every rollout step is kept.
    assert!(read("demonstrations.csv").lines().count() > 4 * 2 * 6 * 20);
    assert!(read("rollouts.csv").lines().count() > 16 * 4);
    // The same study in the app's store format.
    assert!(
        out.contains("wrote 4 participants, 8 sessions, 48 accepted demonstrations"),
        "{out}"
    );
    let store = fabco::store::Store::open(&dir.path().join("study.sqlite3")).expect("store");
    store.integrity_check().expect("integrity");
    let ps = store.participants().expect("participants");
    assert_eq!(
        ps.iter().map(|p| p.code.as_str()).collect::<Vec<_>>(),
        [
            "smoke-seed1-P1",
            "smoke-seed1-P2",
            "smoke-seed1-P3",
            "smoke-seed1-P4"
        ]
    );
    assert!(ps.iter().all(|p| p.synthetic_profile_toml.is_some()));
    let demos = store.all_demonstrations().expect("demos");
    let accepted: Vec<_> = demos
        .iter()
        .filter(|d| d.status == fabco::domain::AttemptStatus::Accepted)
        .collect();
    assert_eq!(accepted.len(), 48);
    assert!(
        accepted
            .iter()
            .all(|d| d.frames > 100 && d.steps > 10 && d.mean_w.is_some())
    );
    // The feasibility in the store is the study's (P1's demonstrations with feedback).
    let p1_with: Vec<f64> = read("feasibility.csv")
        .lines()
        .filter(|l| l.starts_with("P1,with_feedback,"))
        .map(|l| l.rsplit(',').next().expect("w").parse().expect("w"))
        .collect();
    assert_eq!(p1_with.len(), 6);
    let csv_w = p1_with.iter().sum::<f64>() / 6.0;
    let sessions = store.sessions().expect("sessions");
    let p1_fb = sessions
        .iter()
        .find(|s| s.participant_id == ps[0].id && s.condition == fabco::domain::Condition::WithFeedback)
        .expect("P1 with feedback");
    let ws: Vec<f64> = store
        .demonstrations(p1_fb.id)
        .expect("rows")
        .iter()
        .filter_map(|d| d.mean_w)
        .collect();
    let mean = ws.iter().sum::<f64>() / ws.len() as f64;
    assert!((mean - csv_w).abs() < 5e-4, "store {mean} vs report {csv_w}");
    drop(store);

    // `fabco report` on that store: Table I with the study's own numbers, the feasibility
    // table, the workload table and figure, and the answers.
    let report = fabco(
        &["report", "--store", "study.sqlite3", "--out", "report"],
        dir.path(),
    );
    assert!(report.contains("## Table I"), "{report}");
    let written = |name: &str| std::fs::read_to_string(dir.path().join("report").join(name)).expect(name);
    // One report generator (learning's), two adapters: the store's tables are the study's,
    // line for line (the participants carry the import's prefix).
    let prefixed = |csv: &str| -> String {
        csv.lines()
            .enumerate()
            .map(|(i, l)| {
                if i == 0 {
                    l.to_owned()
                } else {
                    format!("smoke-seed1-{l}")
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    for name in ["table1.csv", "feasibility.csv"] {
        assert_eq!(
            written(name).trim_end(),
            prefixed(&read(name)).trim_end(),
            "the store's {name} differs from the study's"
        );
    }
    assert_eq!(written("transition.csv"), read("transition.csv"));
    let from_store = written("table1.csv");
    assert_eq!(from_store.lines().count(), 1 + 16, "{from_store}");
    for name in [
        "table1.md",
        "feasibility.md",
        "feasibility.csv",
        "transition.csv",
        "transition.png",
        "trajectories_smoke-seed1-P1.png",
        "trajectories_smoke-seed1-P4.png",
        "workload.md",
        "workload.png",
        "tlx_answers.csv",
    ] {
        assert!(dir.path().join("report").join(name).is_file(), "{name}");
    }
    assert_eq!(
        written("feasibility.csv").lines().count(),
        1 + 48,
        "one row per accepted demonstration"
    );
    // 6 accepted demonstrations per participant and condition: 6 indices, 4 participants each.
    let transition = written("transition.csv");
    assert_eq!(transition.lines().count(), 1 + 6, "{transition}");
    assert!(
        transition.lines().skip(1).all(|l| l.ends_with(",4")),
        "{transition}"
    );
}

#[test]
fn export_model_writes_safetensors_with_its_metadata_and_refuses_other_files() {
    let dir = tempfile::tempdir().expect("tmp");
    let models = support::smoke_models(dir.path());
    for kind in ["idm", "fdm"] {
        let record = models.join(format!("{kind}.bpk"));
        let out = dir.path().join(format!("{kind}.safetensors"));
        let text = fabco(
            &[
                "export",
                "model",
                "--model",
                record.to_str().expect("utf8"),
                "--out",
                out.to_str().expect("utf8"),
            ],
            dir.path(),
        );
        assert!(text.contains("PyTorch layout"), "{text}");
        let bytes = std::fs::read(&out).expect("written");
        // The safetensors header: an 8-byte length, then JSON with the tensors and metadata.
        let n = u64::from_le_bytes(bytes[..8].try_into().expect("8 bytes")) as usize;
        let header = std::str::from_utf8(&bytes[8..8 + n]).expect("json header");
        assert!(
            header.contains("\"layers.0.weight\"") && header.contains("fabco.meta"),
            "{header}"
        );
        assert!(header.contains(&format!("\"fabco.kind\":\"{kind}\"")), "{header}");
    }
    let out = support::fabco_command(dir.path())
        .args([
            "export",
            "model",
            "--model",
            "robot.csv",
            "--out",
            "x.safetensors",
        ])
        .output()
        .expect("run");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("metadata") || err.contains("idm.bpk"), "{err}");
}

#[test]
fn a_smoke_study_goes_out_as_a_lerobot_dataset_and_comes_back_rescored() {
    let dir = tempfile::tempdir().expect("tmp");
    fabco(
        &[
            "study",
            "--preset",
            "smoke",
            "--seed",
            "2",
            "--out",
            "study",
            "--write-store",
            "--store",
            "s.sqlite3",
        ],
        dir.path(),
    );
    let out = fabco(
        &["--store", "s.sqlite3", "export", "lerobot", "--out", "ds"],
        dir.path(),
    );
    // 4 participants x 2 conditions x 6 demonstrations.
    assert!(out.contains("48 episodes"), "{out}");
    let out = fabco(
        &[
            "--store",
            "s.sqlite3",
            "export",
            "lerobot",
            "--out",
            "p1",
            "--participant",
            "smoke-seed2-P1",
            "--condition",
            "with-feedback",
        ],
        dir.path(),
    );
    assert!(out.contains("6 episodes"), "{out}");
    // Back into a new store with the dataset's w, and into another scored by the study's models.
    let out = fabco(
        &["--store", "back.sqlite3", "import", "lerobot", "ds"],
        dir.path(),
    );
    assert!(
        out.contains("imported 48 episodes") && out.contains("4 participants, 8 sessions, 48 accepted"),
        "{out}"
    );
    let out = fabco(
        &[
            "--store",
            "rescored.sqlite3",
            "import",
            "lerobot",
            "ds",
            "--models",
            "study/dynamics",
            "--code-prefix",
            "lab2-",
        ],
        dir.path(),
    );
    assert!(out.contains("scored with the given IDM/FDM"), "{out}");
    let w = |store: &str, code: &str| -> Vec<f64> {
        let s = fabco::store::Store::open(&dir.path().join(store)).expect("open");
        let p = s.participant_by_code(code).expect("query").expect(code);
        s.accepted_demonstrations(p.id)
            .expect("demos")
            .iter()
            .flat_map(|(_, d)| s.load_demonstration(d.id).expect("load").steps)
            .map(|st| st.w.expect("w"))
            .collect()
    };
    let (original, back, rescored) = (
        w("s.sqlite3", "smoke-seed2-P1"),
        w("back.sqlite3", "smoke-seed2-P1"),
        w("rescored.sqlite3", "lab2-smoke-seed2-P1"),
    );
    assert_eq!(original.len(), back.len());
    assert!(
        original
            .iter()
            .zip(&back)
            .all(|(a, b)| (*a as f32).to_bits() == (*b as f32).to_bits())
    );
    // The same models score the float32-rounded poses: the same w up to that rounding.
    let worst = original
        .iter()
        .zip(&rescored)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-3, "rescored w differs by {worst}");
    // A folder that is not a dataset is a clear error, and the store stays as it was.
    std::fs::create_dir_all(dir.path().join("empty")).expect("mkdir");
    let out = support::fabco_command(dir.path())
        .args(["--store", "back.sqlite3", "import", "lerobot", "empty"])
        .output()
        .expect("run");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("meta/info.json"));
    assert_eq!(w("back.sqlite3", "smoke-seed2-P1").len(), back.len());
}

#[test]
fn a_study_over_two_seeds_writes_table_one_with_intervals_and_one_row_per_trial() {
    let dir = tempfile::tempdir().expect("tmp");
    let args = [
        "study", "--preset", "smoke", "--seed", "5", "--seeds", "2", "--trials", "2", "--out", "multi",
    ];
    let out = fabco(&args, dir.path());
    assert!(out.contains("# Table I over 2 seeds"), "{out}");
    assert!(out.contains("| all |") && out.contains("FABCO − BCO"), "{out}");
    for seed in ["seed5", "seed6"] {
        assert!(
            dir.path().join("multi").join(seed).join("report.md").is_file(),
            "{seed}"
        );
    }
    let csv = std::fs::read_to_string(dir.path().join("multi/multi_seed_trials.csv")).expect("trials csv");
    // 2 seeds x 4 participants x 4 methods x 2 trials, and a header.
    assert_eq!(csv.lines().count(), 1 + 2 * 4 * 4 * 2, "{csv}");
    assert!(
        csv.starts_with("seed,participant,method,trial,success,outcome"),
        "{csv}"
    );
    assert!(out.contains("Every seed varies the robot motion"), "{out}");
    for seed in ["seed5", "seed6"] {
        assert!(
            dir.path().join("multi").join(seed).join("dynamics").is_dir(),
            "{seed}: its own IDM/FDM"
        );
    }
    // With --dynamics-seed the seeds share one IDM/FDM, and the tables say so.
    let shared = fabco(
        &[
            "study",
            "--preset",
            "smoke",
            "--seeds",
            "2",
            "--dynamics-seed",
            "0",
            "--trials",
            "2",
            "--out",
            "shared",
        ],
        dir.path(),
    );
    assert!(
        shared.contains("the robot motion and the IDM/FDM are seed 0's"),
        "{shared}"
    );
    let top = dir.path().join("shared");
    assert!(
        top.join("dynamics/model_set.json").is_file(),
        "one shared model set"
    );
    assert!(!top.join("seed0/dynamics").exists() && !top.join("seed1/dynamics").exists());
    let report = std::fs::read_to_string(top.join("seed1/report.md")).expect("report");
    assert!(
        report.contains("Robot motion and IDM/FDM of seed 0, shared"),
        "{report}"
    );
    // Each seed is a cell: listed as done, read back rather than run again, merged on its own;
    // a missing cell stops the merge by name, and `--cell` runs just it.
    let cells = |extra: &[&str]| {
        let mut a = vec![
            "study",
            "--preset",
            "smoke",
            "--seeds",
            "2",
            "--dynamics-seed",
            "0",
            "--trials",
            "2",
            "--out",
            "shared",
        ];
        a.extend_from_slice(extra);
        support::fabco_command(dir.path()).args(&a).output().expect("run")
    };
    let text = |o: &std::process::Output| {
        format!(
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        )
    };
    let listed = text(&cells(&["--list-cells"]));
    assert_eq!(
        listed.lines().filter(|l| l.contains(" done ")).count(),
        2,
        "{listed}"
    );
    let trials = std::fs::read(top.join("multi_seed_trials.csv")).expect("trials");
    let again = text(&cells(&[]));
    assert!(again.contains("seed 1 (2 of 2): read back"), "{again}");
    std::fs::remove_file(top.join("multi_seed_trials.csv")).expect("rm");
    assert!(cells(&["--merge"]).status.success());
    assert_eq!(
        std::fs::read(top.join("multi_seed_trials.csv")).expect("merged"),
        trials
    );
    let out_of_range = text(&cells(&["--cell", "2"]));
    assert!(
        out_of_range.contains("--cell 2: a study of --seeds 2 has cells 0 to 1"),
        "{out_of_range}"
    );
    std::fs::remove_file(top.join("seed1/results.json")).expect("rm");
    std::fs::remove_file(top.join("multi_seed.md")).expect("rm");
    let partial = cells(&["--merge"]);
    assert!(!partial.status.success());
    assert!(
        text(&partial)
            .contains("1 of 2 cells are not done, so no summary is written: cell 1 (seed 1): not run"),
        "{}",
        text(&partial)
    );
    assert!(
        !top.join("multi_seed.md").exists(),
        "no summary over a missing cell"
    );
    let one = text(&cells(&["--cell", "1"]));
    assert!(one.contains("cell 1 (seed 1) done"), "{one}");
    assert!(text(&cells(&["--cell", "1"])).contains("already done"));
    assert!(cells(&["--merge"]).status.success());
    assert_eq!(
        std::fs::read(top.join("multi_seed_trials.csv")).expect("merged"),
        trials,
        "a cell run on its own gives the same trials"
    );
    let no_shared = support::fabco_command(dir.path())
        .args([
            "study",
            "--preset",
            "smoke",
            "--seeds",
            "2",
            "--prepare",
            "--out",
            "x",
        ])
        .output()
        .expect("run");
    assert!(!no_shared.status.success() && text(&no_shared).contains("--dynamics-seed"));
    // Zero seeds is refused before anything runs.
    let bad = support::fabco_command(dir.path())
        .args(["study", "--preset", "smoke", "--seeds", "0", "--out", "none"])
        .output()
        .expect("run");
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--seeds must be at least 1"));
    assert!(!dir.path().join("none").exists());
}

#[test]
fn a_study_takes_a_weighting_rule_and_refuses_an_unknown_one() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = fabco(
        &[
            "study",
            "--preset",
            "smoke",
            "--seed",
            "4",
            "--out",
            "thr",
            "--weighting",
            "threshold:0.5",
        ],
        dir.path(),
    );
    assert!(out.contains("## Table I"), "{out}");
    for (rule, why) in [
        ("wobble", "unknown rule `wobble`"),
        ("threshold:1.5", "must be in [0, 1]"),
        ("dilated:-2", "must not be negative"),
    ] {
        let bad = support::fabco_command(dir.path())
            .args(["study", "--preset", "smoke", "--out", "bad", "--weighting", rule])
            .output()
            .expect("run");
        let e = String::from_utf8_lossy(&bad.stderr);
        assert!(!bad.status.success() && e.contains(why), "{rule}: {e}");
    }
    assert!(!dir.path().join("bad").exists());
}

#[test]
fn the_manuals_cli_reference_is_the_one_these_definitions_write() {
    use clap::CommandFactory as _;
    let page = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(fabco::cli_reference::PAGE);
    let on_disk = std::fs::read_to_string(&page).expect("the CLI reference page");
    let now = fabco::cli_reference::markdown(&fabco::cli::Cli::command());
    assert!(
        on_disk == now,
        "{} is stale: regenerate it with `fabco cli-reference > {}`",
        page.display(),
        fabco::cli_reference::PAGE
    );
    // An option added without regenerating the page is caught.
    let added = fabco::cli::Cli::command().mut_subcommand("study", |c| {
        c.arg(
            clap::Arg::new("undocumented")
                .long("an-undocumented-option")
                .help("new"),
        )
    });
    let with_it = fabco::cli_reference::markdown(&added);
    assert!(with_it.contains("--an-undocumented-option") && with_it != on_disk);
    for must in [
        "`fabco study`",
        "`fabco experiment weighting`",
        "--list-cells",
        "--prepare",
    ] {
        assert!(on_disk.contains(must), "the page lacks {must}");
    }
}
