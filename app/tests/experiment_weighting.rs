//! `fabco experiment weighting` as a user runs it: the smoke design end to end (report,
//! figure, CSVs with both ground truths), a run killed with SIGKILL resumed to the same result
//! as an uninterrupted one, `--cell` runs merged, seeds added as a named extension (and a silent
//! change refused), the positive control, and bad input refused before any work.

use crate::support;

use std::path::Path;
use std::time::{Duration, Instant};

use support::{fabco_command, fabco_ok};

/// The smoke design with `seeds` seeds into `out`.
fn smoke_args(out: &str, seeds: &str) -> Vec<String> {
    [
        "experiment",
        "weighting",
        "--preset",
        "smoke",
        "--seeds",
        seeds,
        "--underpowered",
        "--out",
        out,
    ]
    .map(String::from)
    .to_vec()
}

/// Run the smoke design with `seeds` seeds into `out` with `extra` arguments; its output.
fn smoke_ok(dir: &Path, out: &str, seeds: &str, extra: &[&str]) -> String {
    let mut args = smoke_args(out, seeds);
    args.extend(extra.iter().map(|a| (*a).to_owned()));
    fabco_ok(dir, &args.iter().map(String::as_str).collect::<Vec<_>>())
}

fn cell_files(dir: &Path) -> usize {
    std::fs::read_dir(dir.join("cells")).map_or(0, |d| {
        d.filter_map(Result::ok)
            .filter(|e| e.path().extension().is_some_and(|x| x == "json"))
            .count()
    })
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn the_smoke_experiment_writes_its_design_report_figure_and_one_row_per_trial() {
    let dir = tempfile::tempdir().expect("tmp");
    let args = smoke_args("exp", "2");
    let text = fabco_ok(dir.path(), &args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(text.contains("l2 loss, arm − unweighted"), "{text}");
    let exp = dir.path().join("exp");
    for f in [
        "design.toml",
        "report.md",
        "trials.csv",
        "cells.csv",
        "summary.json",
        "rows.csv",
        "success_vs_dose.png",
    ] {
        assert!(exp.join(f).is_file(), "{f} missing:\n{text}");
    }
    let report = read(&exp.join("report.md"));
    assert!(report.contains("| jump | approach |"), "{report}");
    assert!(report.contains("| pause | approach |"), "{report}");
    assert!(
        report.contains("| threshold:0.5 |") && report.contains("| habit-oracle |"),
        "{report}"
    );
    assert!(
        report.contains("## L1 loss") && report.contains("## L2 loss"),
        "{report}"
    );
    assert!(
        report.contains("Power: ") && report.contains("underpowered on purpose"),
        "{report}"
    );
    // 2 seeds × (baseline + 2 factors × 1 dose) cells × 4 arms × 2 losses × 3 trials.
    let trials = read(&exp.join("trials.csv"));
    assert_eq!(trials.lines().count(), 1 + 2 * 3 * 4 * 2 * 3, "{trials}");
    // Every training row with its w and both tags; the jump's rows are tagged infeasible.
    let rows = read(&exp.join("rows.csv"));
    assert!(rows.starts_with("cell,seed,kind,phase,dose,row,demonstration,w,habit,infeasibility\n"));
    assert!(
        rows.lines()
            .any(|l| l.contains(",jump,") && l.ends_with(",1,speed")),
        "no infeasible jump row"
    );
    // At dose 0 nothing is injected: every arm whose weights are all 1 gives unweighted's trials.
    let summary = read(&exp.join("summary.json"));
    assert!(summary.contains("\"dose0_identical\": true"), "{summary}");
    let png = fabco_render::export::load_png(&exp.join("success_vs_dose.png")).expect("a PNG");
    assert!(png.width >= 800 && png.height >= 300);
    let non_white = png
        .rgba
        .chunks(4)
        .filter(|p| p[0] < 200 || p[1] < 200 || p[2] < 200)
        .count();
    assert!(
        non_white > 5000,
        "the figure is nearly empty ({non_white} drawn pixels)"
    );
    // The same command again reads every cell back and writes the same tables.
    let again = fabco_ok(dir.path(), &args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(again.contains("0 cells run"), "{again}");
    assert_eq!(read(&exp.join("trials.csv")), trials);
}

#[test]
fn cells_run_two_at_a_time_give_the_result_of_one_at_a_time() {
    let dir = tempfile::tempdir().expect("tmp");
    let one = smoke_ok(dir.path(), "one", "2", &["--jobs", "1"]);
    assert!(one.contains("1 cells at once"), "{one}");
    let two = smoke_ok(dir.path(), "two", "2", &["--jobs", "2"]);
    assert!(two.contains("2 cells at once"), "{two}");
    for f in ["trials.csv", "cells.csv", "summary.json", "report.md"] {
        assert_eq!(
            read(&dir.path().join("one").join(f)),
            read(&dir.path().join("two").join(f)),
            "{f} differs between one and two cells at once"
        );
    }
}

#[test]
fn a_killed_experiment_resumes_to_the_result_of_an_uninterrupted_one() {
    let dir = tempfile::tempdir().expect("tmp");
    let whole = smoke_args("whole", "6");
    fabco_ok(dir.path(), &whole.iter().map(String::as_str).collect::<Vec<_>>());
    let cut = dir.path().join("cut");
    let mut child = fabco_command(dir.path())
        .args(smoke_args("cut", "6"))
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("spawn");
    let start = Instant::now();
    while cell_files(&cut) < 2 {
        assert!(start.elapsed() < Duration::from_secs(300), "no cell was written");
        if child.try_wait().expect("wait").is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().expect("SIGKILL");
    let _ = child.wait();
    let done_when_killed = cell_files(&cut);
    assert!(
        done_when_killed < 18 && !cut.join("report.md").exists(),
        "the run finished before it was killed ({done_when_killed} cells)"
    );
    let text = fabco_ok(
        dir.path(),
        &smoke_args("cut", "6")
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert!(
        text.contains(&format!("{done_when_killed} read back")),
        "the resumed run did not reuse the {done_when_killed} finished cells:\n{text}"
    );
    for f in ["trials.csv", "cells.csv", "summary.json", "report.md"] {
        assert_eq!(
            read(&cut.join(f)),
            read(&dir.path().join("whole").join(f)),
            "{f} differs between the resumed and the uninterrupted run"
        );
    }
}

#[test]
fn cells_run_apart_merge_into_the_whole_experiment() {
    let dir = tempfile::tempdir().expect("tmp");
    let listed = smoke_ok(dir.path(), "a", "1", &["--list-cells"]);
    assert_eq!(
        listed.lines().filter(|l| l.contains("to do")).count(),
        3,
        "{listed}"
    );
    assert!(
        !dir.path().join("a").join("design.toml").exists(),
        "--list-cells runs nothing"
    );
    for (k, out) in [(0, "a"), (1, "b"), (2, "b")] {
        let text = smoke_ok(dir.path(), out, "1", &["--cell", &k.to_string()]);
        assert!(
            text.contains("not done yet") || text.contains("arm − unweighted"),
            "{text}"
        );
    }
    // A changed design is refused in a folder that holds another one, naming what differs.
    let changed = fabco_command(dir.path())
        .args([
            "experiment",
            "weighting",
            "--preset",
            "smoke",
            "--seeds",
            "1",
            "--underpowered",
            "--out",
            "a",
            "--trials",
            "4",
        ])
        .output()
        .expect("run");
    let text = String::from_utf8_lossy(&changed.stderr);
    assert!(
        !changed.status.success() && text.contains("differs in: trials"),
        "{text}"
    );
    // A merge of folders that lack a cell names it and writes no report.
    let partial = fabco_command(dir.path())
        .args(["experiment", "merge", "--out", "p", "b"])
        .output()
        .expect("run");
    let text = String::from_utf8_lossy(&partial.stderr);
    assert!(
        !partial.status.success()
            && text.contains("1 of 3 cells are missing, so no report was written: cell 0 ("),
        "{text}"
    );
    assert!(
        !dir.path().join("p/report.md").exists(),
        "no report over a missing cell"
    );
    let merged = fabco_ok(dir.path(), &["experiment", "merge", "--out", "m", "a", "b"]);
    assert!(
        merged.contains("cells copied into m") && merged.contains("report.md"),
        "{merged}"
    );
    let whole = smoke_ok(dir.path(), "w", "1", &[]);
    assert!(whole.contains("3 cells run"), "{whole}");
    assert_eq!(
        read(&dir.path().join("m/trials.csv")),
        read(&dir.path().join("w/trials.csv"))
    );
}

#[test]
fn bad_input_is_refused_before_any_work() {
    let dir = tempfile::tempdir().expect("tmp");
    let run = |extra: &[&str]| {
        let mut args = vec!["experiment", "weighting", "--out", "exp"];
        if !extra.contains(&"--preset") {
            args.extend_from_slice(&["--preset", "smoke"]);
        }
        args.extend_from_slice(extra);
        let out = fabco_command(dir.path()).args(&args).output().expect("run");
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(!out.status.success(), "{args:?} should fail:\n{text}");
        text
    };
    assert!(run(&["--doses", "0,1.5"]).contains("in [0, 1]"));
    assert!(run(&["--doses", "0.25,0.5"]).contains("must include 0"));
    assert!(run(&["--factor", "wobble:approach"]).contains("unknown habit kind `wobble`"));
    assert!(run(&["--factor", "jump:hover"]).contains("unknown phase `hover`"));
    assert!(run(&["--cell", "99"]).contains("cell 99 does not exist: the design has cells 0 to 5"));
    assert!(run(&["--participants", "missing.toml"]).contains("missing.toml"));
    assert!(run(&["--preset", "huge"]).contains("unknown design `huge`"));
    assert!(run(&["--jobs", "0"]).contains("--jobs must be at least 1"));
    assert!(run(&["--arms", "unweighted,wobble"]).contains("unknown rule `wobble`"));
    assert!(run(&["--arms", "unweighted,threshold:1.5"]).contains("must be in [0, 1]"));
    assert!(run(&["--arms", "unweighted,dilated:-1"]).contains("must not be negative"));
    assert!(run(&["--losses", "l3"]).contains("l3"));
    assert!(run(&["--sigma-w", "0"]).contains("sigma_w"));
    assert!(run(&["--sigma-w=-0.1"]).contains("sigma_w"));
    let few = run(&["--preset", "default", "--seeds", "2"]);
    assert!(
        few.contains("the power calculation asks for") && few.contains("--underpowered"),
        "{few}"
    );
    assert!(
        !dir.path().join("exp").exists(),
        "nothing may be written for bad input"
    );
    std::fs::create_dir_all(dir.path().join("exp")).expect("dir");
    std::fs::write(dir.path().join("exp/design.toml"), "format = [\n").expect("write");
    let text = run(&[]);
    assert!(text.contains("not a weighting-experiment design"), "{text}");
    assert!(!dir.path().join("exp/cells").exists());
}

#[test]
fn seeds_added_later_are_a_named_extension_and_a_silent_change_is_refused() {
    let dir = tempfile::tempdir().expect("tmp");
    smoke_ok(dir.path(), "exp", "1", &[]);
    let exp = dir.path().join("exp");
    let design = read(&exp.join("design.toml"));
    // More seeds without --extend: refused, pointing to the extension.
    let silent = fabco_command(dir.path())
        .args(smoke_args("exp", "2"))
        .output()
        .expect("run");
    let text = String::from_utf8_lossy(&silent.stderr);
    assert!(
        !silent.status.success() && text.contains("--extend NAME"),
        "{text}"
    );
    let text = smoke_ok(
        dir.path(),
        "exp",
        "2",
        &["--extend", "second", "--extend-reason", "a test"],
    );
    assert!(text.contains("extension `second`: seeds [1]"), "{text}");
    assert_eq!(
        read(&exp.join("design.toml")),
        design,
        "design.toml is never rewritten"
    );
    let ext = read(&exp.join("extension-second.toml"));
    assert!(ext.contains("seeds = [1]") && ext.contains("a test"), "{ext}");
    let own = read(&exp.join("report.md"));
    let all = read(&exp.join("report-extended.md"));
    assert!(own.contains("Seeds: 1 (0)"), "{own}");
    assert!(
        all.contains("smoke + second design") && all.contains("Seeds: 2 (0, 1)"),
        "{all}"
    );
}

#[test]
fn the_positive_control_finds_the_effect_built_into_it() {
    // Wrong labels on the infeasible rows of the jump: an L2 policy that follows them fails,
    // and w, which flags the jump's rows, must win back success with an interval above 0.
    let dir = tempfile::tempdir().expect("tmp");
    let text = fabco_ok(
        dir.path(),
        &[
            "experiment",
            "weighting",
            "--preset",
            "control",
            "--dynamics",
            "starter",
            "--seeds",
            "4",
            "--underpowered",
            "--trials",
            "6",
            "--jobs",
            "2",
            "--out",
            "control",
        ],
    );
    let report = read(&dir.path().join("control/report.md"));
    assert!(
        text.contains("Positive control: passes"),
        "the control did not find its built-in effect:\n{text}\n{report}"
    );
}

#[test]
fn the_experiment_runs_on_the_demonstrations_of_a_store_written_by_a_study() {
    let dir = tempfile::tempdir().expect("tmp");
    fabco_ok(
        dir.path(),
        &[
            "study",
            "--preset",
            "smoke",
            "--seed",
            "3",
            "--out",
            "study",
            "--store",
            "s.sqlite3",
        ],
    );
    let text = smoke_ok(dir.path(), "exp", "1", &["--demonstrations-from", "s.sqlite3"]);
    assert!(text.contains("arm − unweighted"), "{text}");
    let exp = dir.path().join("exp");
    assert!(exp.join("base-demonstrations.json").is_file());
    let design = read(&exp.join("design.toml"));
    assert!(
        design.contains("[recorded]") && design.contains("s.sqlite3"),
        "{design}"
    );
    let report = read(&exp.join("report.md"));
    assert!(
        report.contains("the recorded demonstrations of s.sqlite3"),
        "{report}"
    );
    // The jump injected into recorded demonstrations: its rows carry the habit tag.
    let rows = read(&exp.join("rows.csv"));
    assert!(
        rows.lines()
            .any(|l| l.contains(",jump,approach,") && l.contains(",1,")),
        "no jump row"
    );
    // A store with no accepted demonstration is refused before any work.
    let empty = dir.path().join("empty.sqlite3");
    fabco::store::Store::open(&empty).expect("an empty store");
    let out = fabco_command(dir.path())
        .args(smoke_args("exp2", "1"))
        .args(["--demonstrations-from", "empty.sqlite3"])
        .output()
        .expect("run");
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && e.contains("no accepted demonstrations"),
        "{e}"
    );
    assert!(!dir.path().join("exp2").exists());
}
