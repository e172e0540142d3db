//! Kill -9 while accepting demonstrations: a child process accepts synthetic demonstrations
//! into a store, printing each id once its transaction committed; it is killed with SIGKILL
//! at a random moment. The store must reopen, pass `PRAGMA integrity_check` and hold every
//! acknowledged demonstration with its frames and steps.

use crate::support;

use std::io::{BufRead, BufReader};
use std::process::Stdio;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use fabco::domain::AttemptStatus;
use fabco::store::Store;
use rand::{Rng, SeedableRng};

#[test]
fn acknowledged_demonstrations_survive_sigkill() {
    let dir = tempfile::tempdir().expect("tmp");
    let models = support::smoke_models(dir.path());
    let store_path = dir.path().join("durable.sqlite3");
    // A different kill point on every run, printed so a failure can be replayed.
    let seed = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(7, |d| d.as_nanos() as u64);
    println!("kill-point seed {seed}");
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut acknowledged: Vec<(i64, String)> = Vec::new();
    for round in 0..3 {
        let kill_after = rng.random_range(1..6usize);
        let extra_delay = Duration::from_millis(rng.random_range(0..40));
        let mut child = support::fabco_command(dir.path())
            .args([
                "--store",
                "durable.sqlite3",
                "store-soak",
                "--count",
                "100000",
                "--models",
            ])
            .arg(&models)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn");
        let stdout = child.stdout.take().expect("stdout");
        let mut lines = BufReader::new(stdout).lines();
        let mut seen = 0;
        while seen < kill_after {
            let line = lines.next().expect("child ended early").expect("read");
            let mut f = line.split_whitespace();
            assert_eq!(f.next(), Some("ACK"), "{line}");
            let id: i64 = f.next().expect("id").parse().expect("id");
            acknowledged.push((id, f.next().expect("status").to_owned()));
            seen += 1;
        }
        std::thread::sleep(extra_delay);
        child.kill().expect("SIGKILL");
        let status = child.wait().expect("wait");
        assert!(!status.success(), "round {round}: the child was killed");
        // Anything it printed before dying was committed too.
        for line in lines.map_while(Result::ok) {
            if let Some(rest) = line.strip_prefix("ACK ") {
                let mut f = rest.split_whitespace();
                let id: i64 = f.next().expect("id").parse().expect("id");
                acknowledged.push((id, f.next().expect("status").to_owned()));
            }
        }
        let store = Store::open(&store_path).expect("reopen after SIGKILL");
        store.integrity_check().expect("integrity_check after SIGKILL");
        let rows = store.all_demonstrations().expect("rows");
        for (id, status) in &acknowledged {
            let row = rows
                .iter()
                .find(|r| r.id == *id)
                .unwrap_or_else(|| panic!("round {round}: acknowledged demonstration {id} is missing"));
            assert_eq!(row.status.as_str(), status);
            assert!(row.frames > 0, "demonstration {id} lost its frames");
            if row.status == AttemptStatus::Accepted {
                assert!(
                    row.steps > 0 && row.mean_w.is_some(),
                    "demonstration {id} lost its steps"
                );
            }
        }
    }
    assert!(acknowledged.len() >= 3);
}

/// Kill -9 mid-questionnaire: a child answers a NASA-TLX questionnaire item by item, printing
/// each committed item; killed after a random number of them, the reopened store resumes at the
/// item right after the last acknowledged one (or one later, if the kill fell between a commit
/// and its print), and a rerun finishes it.
#[test]
fn an_interrupted_questionnaire_survives_sigkill_and_resumes_at_the_next_item() {
    use fabco::domain::Condition;
    use fabco::store::NextItem;
    let dir = tempfile::tempdir().expect("tmp");
    let seed = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(3, |d| d.as_nanos() as u64);
    println!("kill-point seed {seed}");
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let kill_after = rng.random_range(2..18usize);
    let mut child = support::fabco_command(dir.path())
        .args(["--store", "tlx.sqlite3", "tlx-soak", "--pause-ms", "30"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn");
    let mut lines = BufReader::new(child.stdout.take().expect("stdout")).lines();
    for _ in 0..kill_after {
        let line = lines.next().expect("child ended early").expect("read");
        assert!(line.starts_with("ACK "), "{line}");
    }
    child.kill().expect("SIGKILL");
    assert!(!child.wait().expect("wait").success());
    let late = lines
        .map_while(Result::ok)
        .filter(|l| l.starts_with("ACK "))
        .count();
    let acknowledged = kill_after + late;
    let store = Store::open(&dir.path().join("tlx.sqlite3")).expect("reopen");
    store.integrity_check().expect("integrity_check");
    let p = store
        .participant_by_code("P1")
        .expect("query")
        .expect("participant");
    let q = store
        .latest_questionnaire(p.id, Condition::WithFeedback)
        .expect("query")
        .expect("questionnaire");
    // Items in order: six ratings, then fifteen pairs.
    let index = |n: NextItem| match n {
        NextItem::Rating(s) => s.index(),
        NextItem::Pair(k) => 6 + k,
        NextItem::Done => 21,
    };
    let next = index(q.next_item());
    assert!(
        next == acknowledged || next == acknowledged + 1,
        "acknowledged {acknowledged}, store resumes at item {next}"
    );
    drop(store);
    let out = support::fabco_ok(
        dir.path(),
        &["--store", "tlx.sqlite3", "tlx-soak", "--pause-ms", "0"],
    );
    assert!(out.contains("DONE"), "{out}");
    let store = Store::open(&dir.path().join("tlx.sqlite3")).expect("reopen");
    let q = store.questionnaire(q.id).expect("questionnaire");
    assert!(q.finished_at_unix_s.is_some() && q.score().is_ok());
}

/// `fabco report` on a store with one finished questionnaire writes the table and one CSV
/// row per answer (6 ratings + 15 pairs).
#[test]
fn report_writes_the_workload_table_figure_and_every_answer() {
    let dir = tempfile::tempdir().expect("tmp");
    support::fabco_ok(
        dir.path(),
        &["--store", "tlx.sqlite3", "tlx-soak", "--pause-ms", "0"],
    );
    let out = support::fabco_ok(dir.path(), &["--store", "tlx.sqlite3", "report", "--out", "tlx"]);
    assert!(out.contains("| Mental demand | 35.00"), "{out}");
    assert!(out.contains("| Frustration | 60.00"), "position 7 + 5: {out}");
    let csv = std::fs::read_to_string(dir.path().join("tlx/tlx_answers.csv")).expect("csv");
    assert_eq!(csv.lines().count(), 1 + 6 + 15, "{csv}");
    assert!(dir.path().join("tlx/workload.md").exists());
    let png = fabco_render::export::load_png(&dir.path().join("tlx/workload.png")).expect("figure");
    assert_eq!((png.width, png.height), (1100, 560));
    // Not blank: the bars are drawn in the conditions' colours.
    let blue = png
        .rgba
        .chunks(4)
        .filter(|p| p[0] == 0 && p[1] == 114 && p[2] == 178)
        .count();
    assert!(blue > 1000, "{blue} pixels of the with-feedback colour");
}
