//! Kill -9 while accepting demonstrations: a child process accepts synthetic demonstrations
//! into a store, printing each id once its transaction committed; it is killed with SIGKILL
//! at a random moment. The store must reopen, pass `PRAGMA integrity_check` and hold every
//! acknowledged demonstration with its frames and steps.

mod support;

use std::io::{BufRead, BufReader};
use std::process::Stdio;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use fabco::store::{AttemptStatus, Store};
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
