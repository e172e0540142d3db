//! The study store: schema, refusals that leave files untouched, locks, attempts round trip.

use fabco::domain::{AttemptStatus, Condition, StopReason};
use fabco::store::{
    NewAttempt, NewParticipant, ParticipantRow, SCHEMA_VERSION, SessionRow, Store, StoreError,
};
use fabco_hw::BenchConfig;

/// A fresh store with participant P1 and their session with feedback (2 demonstrations).
fn store_with_session() -> (tempfile::TempDir, Store, ParticipantRow, SessionRow) {
    let dir = tempfile::tempdir().expect("tmp");
    let mut s = Store::open(&dir.path().join("s.sqlite3")).expect("open");
    let p = s.create_participant(&participant("P1")).expect("p");
    let session = s
        .open_session(
            p.id,
            Condition::WithFeedback,
            2,
            &fabco::domain::BenchIdentity::simulated(),
            "test",
        )
        .expect("session");
    (dir, s, p, session)
}

fn participant(code: &str) -> NewParticipant {
    NewParticipant {
        code: code.into(),
        name: Some("Ada".into()),
        notes: "right-handed".into(),
        synthetic_profile_toml: None,
    }
}

fn take(seed: u64) -> (Vec<fabco_hw::TrackerFrame>, fabco_hw::Demonstration) {
    crate::support::tracked_take(seed, 1)
}

/// A feasibility report with known values (the store's tests need no models).
fn report_for(demo: &fabco_hw::Demonstration) -> fabco_learning::FeasibilityReport {
    let n = demo.len() - 1;
    let transition_w: Vec<f64> = (0..n).map(|t| t as f64 / n as f64).collect();
    let mut pose_w = transition_w.clone();
    pose_w.push(transition_w[n - 1]);
    fabco_learning::FeasibilityReport {
        residual: (0..n).map(|t| [t as f64 * 1e-3; 6]).collect(),
        idm_actions: (0..n).map(|t| [t as f64 * 1e-2; 6]).collect(),
        valid: vec![true; n],
        transition_w,
        pose_w,
        scoring: fabco_learning::Scoring::default(),
    }
}

fn attempt<'a>(
    session_id: i64,
    status: AttemptStatus,
    frames: &'a [fabco_hw::TrackerFrame],
    demo: &'a fabco_hw::Demonstration,
) -> NewAttempt<'a> {
    NewAttempt {
        session_id,
        status,
        stop_reason: StopReason::SourceEnded,
        reject_reason: None,
        feedback_shown: true,
        recorded_at_unix_s: 1.0,
        frames,
        demonstration: Some(demo),
        scored: None,
        insertion_outcome: Some(fabco::domain::OutcomeKind::Success),
        synthetic_state_json: None,
        tracking: demo.stats,
        base_from_mocap: None,
        habit_tags: None,
        infeasibility_tags: None,
    }
}

fn register(s: &mut Store, kind: &str) -> i64 {
    s.register_model(&fabco::store::NewModel {
        kind: if kind == "idm" {
            fabco::store::ModelKind::Idm
        } else {
            fabco::store::ModelKind::Fdm
        },
        path: format!("/models/{kind}.bpk"),
        sha256: format!("{kind}-hash"),
        config_json: "{}".into(),
        made_by: "test".into(),
    })
    .expect("register")
}

#[test]
fn a_new_store_has_the_schema_and_reopens() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("nested/study.sqlite3");
    {
        let mut s = Store::open(&path).expect("create");
        assert_eq!(s.schema_version().expect("version"), SCHEMA_VERSION);
        s.create_participant(&participant("P1")).expect("participant");
    }
    let s = Store::open(&path).expect("reopen");
    let ps = s.participants().expect("list");
    assert_eq!(ps.len(), 1);
    assert_eq!(ps[0].code, "P1");
    assert_eq!(ps[0].name.as_deref(), Some("Ada"));
    s.integrity_check().expect("integrity");
}

#[test]
fn duplicate_and_empty_participant_ids_are_refused() {
    let dir = tempfile::tempdir().expect("tmp");
    let mut s = Store::open(&dir.path().join("s.sqlite3")).expect("open");
    s.create_participant(&participant("P1")).expect("first");
    let e = s.create_participant(&participant(" P1 ")).expect_err("duplicate");
    assert!(e.to_string().contains("already"), "{e}");
    let e = s.create_participant(&participant("  ")).expect_err("empty");
    assert!(e.to_string().contains("empty"), "{e}");
}

#[test]
fn a_file_that_is_not_a_database_is_refused_and_left_untouched() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("notes.sqlite3");
    let bytes = b"these are my lab notes, not a database\n".repeat(200);
    std::fs::write(&path, &bytes).expect("write");
    let e = Store::open(&path).expect_err("refused");
    assert!(matches!(e, StoreError::NotAStore { .. }), "{e}");
    assert!(e.to_string().contains("left untouched"), "{e}");
    assert_eq!(std::fs::read(&path).expect("read"), bytes);
}

#[test]
fn a_store_from_a_newer_schema_is_refused_and_left_untouched() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("newer.sqlite3");
    {
        let c = rusqlite::Connection::open(&path).expect("sqlite");
        c.execute_batch("CREATE TABLE future (x); PRAGMA user_version = 99;")
            .expect("future schema");
    }
    let before = std::fs::read(&path).expect("read");
    let e = Store::open(&path).expect_err("refused");
    match &e {
        StoreError::NewerSchema { found, known, .. } => {
            assert_eq!((*found, *known), (99, SCHEMA_VERSION));
        }
        other => panic!("wrong error: {other}"),
    }
    assert!(e.to_string().contains("newer"), "{e}");
    assert_eq!(std::fs::read(&path).expect("read"), before);
    assert!(
        !dir.path().join("newer.sqlite3-wal").exists(),
        "no WAL was started"
    );
}

#[test]
fn a_store_locked_by_another_writer_gives_a_clear_error_and_keeps_its_data() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("locked.sqlite3");
    let mut a = Store::open(&path).expect("open a");
    a.create_participant(&participant("P1")).expect("p1");
    let holder = rusqlite::Connection::open(&path).expect("holder");
    holder
        .execute_batch(
            "BEGIN IMMEDIATE; INSERT INTO participants (code, notes, created_at_unix_s) VALUES ('X', '', 0);",
        )
        .expect("hold the write lock");
    let e = a.create_participant(&participant("P2")).expect_err("locked");
    assert!(matches!(e, StoreError::Locked { .. }), "{e}");
    assert!(e.to_string().contains("locked by another process"), "{e}");
    holder.execute_batch("ROLLBACK").expect("release");
    let codes: Vec<String> = a
        .participants()
        .expect("list")
        .into_iter()
        .map(|p| p.code)
        .collect();
    assert_eq!(codes, ["P1"]);
    a.create_participant(&participant("P2")).expect("after release");
}

#[test]
fn attempts_keep_frames_steps_and_decisions_and_redone_ones_are_not_accepted() {
    let (_dir, mut s, p, session) = store_with_session();
    assert_eq!(session.order_index, 1);
    let (frames, demo) = take(3);
    let report = report_for(&demo);
    let (idm, fdm) = (register(&mut s, "idm"), register(&mut s, "fdm"));
    let scoring_id = s
        .register_scoring(&fabco::store::NewScoring {
            scoring: &fabco_learning::Scoring::default(),
            idm_model_id: Some(idm),
            fdm_model_id: Some(fdm),
            model_dir: None,
        })
        .expect("scoring");
    let scored = fabco::store::ScoredBy {
        report: &report,
        scoring_id,
    };
    let redone = s
        .save_attempt(&attempt(session.id, AttemptStatus::Redone, &frames, &demo))
        .expect("redone");
    let mut a = attempt(session.id, AttemptStatus::Accepted, &frames, &demo);
    a.scored = Some(scored);
    let accepted = s.save_attempt(&a).expect("accepted");
    let progress = s.session_progress(session.id).expect("progress");
    assert_eq!((progress.accepted, progress.attempts, progress.target), (1, 2, 2));
    let rows = s.demonstrations(session.id).expect("rows");
    assert_eq!(rows.len(), 2);
    assert_eq!(
        (rows[0].id, rows[0].status, rows[0].accepted_index),
        (redone, AttemptStatus::Redone, None)
    );
    assert_eq!(
        (rows[1].id, rows[1].status, rows[1].accepted_index),
        (accepted, AttemptStatus::Accepted, Some(1))
    );
    let back = s.load_demonstration(accepted).expect("load");
    assert_eq!(back.row.frames, frames.len());
    assert_eq!(back.steps.len(), demo.len());
    for (k, st) in back.steps.iter().enumerate() {
        // SQLite's REAL is an IEEE double: the round trip is bit-exact.
        assert_eq!(
            st.interface.map(f64::to_bits),
            demo.interface[k].map(f64::to_bits),
            "step {k}"
        );
        assert_eq!(
            st.pipette.map(f64::to_bits),
            demo.pipette[k].map(f64::to_bits),
            "step {k}"
        );
        assert_eq!(st.tracked, demo.tracked[k]);
        assert_eq!(st.w, Some(report.pose_w[k]), "step {k}");
        assert_eq!(st.residual, Some(report.pose_residual()[k]));
        assert_eq!(st.idm_action, report.idm_actions.get(k).copied());
    }
    assert!((back.row.mean_w.expect("mean w") - report.mean_w()).abs() < 1e-12);
    assert!(
        s.load_demonstration(redone)
            .expect("redone")
            .steps
            .iter()
            .all(|st| st.w.is_none())
    );
    // The other condition becomes session 2.
    let other = s
        .open_session(
            p.id,
            Condition::WithoutFeedback,
            2,
            &fabco::domain::BenchIdentity::simulated(),
            "test",
        )
        .expect("second");
    assert_eq!(other.order_index, 2);
    // Reopening a session resumes it (its target stays).
    let again = s
        .open_session(
            p.id,
            Condition::WithFeedback,
            9,
            &fabco::domain::BenchIdentity::simulated(),
            "test",
        )
        .expect("resume");
    assert_eq!((again.id, again.demonstrations_target), (session.id, 2));
}

#[test]
fn an_accepted_attempt_without_steps_or_a_rejection_without_reason_is_refused() {
    let (_dir, mut s, _p, session) = store_with_session();
    let (frames, demo) = take(4);
    let mut a = attempt(session.id, AttemptStatus::Accepted, &frames, &demo);
    a.demonstration = None;
    assert!(s.save_attempt(&a).is_err());
    let mut r = attempt(session.id, AttemptStatus::Rejected, &frames, &demo);
    r.demonstration = None;
    assert!(s.save_attempt(&r).is_err(), "a rejection needs its reason");
    assert_eq!(
        s.session_progress(session.id).expect("progress").attempts,
        0,
        "nothing half-written"
    );
}

/// Several processes (here threads with their own connections) opening a new store at the same
/// moment: each migration is applied once, every open succeeds.
#[test]
fn concurrent_opens_of_a_new_store_all_succeed() {
    for round in 0..20 {
        let dir = tempfile::tempdir().expect("tmp");
        let path = dir.path().join("new.sqlite3");
        let barrier = std::sync::Arc::new(std::sync::Barrier::new(4));
        let handles: Vec<_> = (0..4)
            .map(|_| {
                let (p, b) = (path.clone(), std::sync::Arc::clone(&barrier));
                std::thread::spawn(move || {
                    b.wait();
                    Store::open(&p).map(|_| ())
                })
            })
            .collect();
        for h in handles {
            h.join()
                .expect("thread")
                .unwrap_or_else(|e| panic!("round {round}: {e}"));
        }
    }
}

#[test]
fn a_session_records_the_real_bench_it_ran_on() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("s.sqlite3");
    let mut s = Store::open(&path).expect("open");
    let p = s.create_participant(&participant("P1")).expect("p");
    let mut bench = BenchConfig::default_sim();
    bench.robot.kind = fabco_hw::RobotKind::Ur5e;
    bench.robot.ur5e.host = "192.0.2.7".into();
    let on_ur = fabco::domain::BenchIdentity::of(&bench, "motion capture (NatNet)");
    let session = s
        .open_session(
            p.id,
            Condition::WithFeedback,
            2,
            &on_ur,
            "motion capture (NatNet)",
        )
        .expect("session");
    assert_eq!(session.bench, on_ur);
    drop(s);
    let again = Store::open(&path).expect("reopen");
    let back = again.session(session.id).expect("session");
    assert_eq!(back.bench.kind, fabco::domain::BenchKind::Ur5e);
    assert_eq!(back.bench.arm_address.as_deref(), Some("192.0.2.7:30004"));
    assert_eq!(back.bench.tracker.as_deref(), Some("motion capture (NatNet)"));
}

#[test]
fn habit_tags_are_kept_with_each_step_and_must_match_the_steps() {
    use fabco_hw::sim::HabitKind;
    let (_dir, mut s, _p, session) = store_with_session();
    let (frames, demo) = take(4);
    let mut tags = vec![None; demo.len()];
    tags[2] = Some(HabitKind::Jump);
    tags[3] = Some(HabitKind::Jump);
    let mut a = attempt(session.id, AttemptStatus::Redone, &frames, &demo);
    a.habit_tags = Some(&tags);
    let id = s.save_attempt(&a).expect("saved");
    let steps = s.demonstration_steps(id).expect("steps");
    let back: Vec<Option<HabitKind>> = steps.iter().map(|st| st.habit).collect();
    assert_eq!(back, tags);
    let short = vec![None; demo.len() - 1];
    a.habit_tags = Some(&short);
    let e = s
        .save_attempt(&a)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(e.contains("habit tags"), "{e}");
    assert_eq!(
        s.demonstrations(session.id).expect("rows").len(),
        1,
        "the refused attempt left nothing"
    );
}

/// Two accepted demonstrations scored at the bench by scoring `a`, rescored by `b`, and a
/// finished evaluation job whose policies were trained on `policies`.
fn store_scored_by(policies_on_b: bool) -> (tempfile::TempDir, Store) {
    use fabco::store::{JobKind, JobState, NewScoring, ScoredBy};
    let (dir, mut s, _p, session) = store_with_session();
    let idm = register(&mut s, "idm");
    let fdm = register(&mut s, "fdm");
    let scoring = |digest: char| fabco_learning::Scoring {
        model_set_sha256: std::iter::repeat_n(digest, 64).collect(),
        sigma_w: 0.15,
        norm: fabco_learning::ResidualNorm::L1,
    };
    let (sa, sb) = (scoring('a'), scoring('b'));
    let new = |sc| NewScoring {
        scoring: sc,
        idm_model_id: Some(idm),
        fdm_model_id: Some(fdm),
        model_dir: Some("runs/models"),
    };
    let a = s.register_scoring(&new(&sa)).expect("a");
    let b = s.register_scoring(&new(&sb)).expect("b");
    assert_ne!(a, b);
    let mut rescored = Vec::new();
    for seed in [1, 2] {
        let (frames, demo) = take(seed);
        let report = report_for(&demo);
        let mut at = attempt(session.id, AttemptStatus::Accepted, &frames, &demo);
        at.scored = Some(ScoredBy {
            report: &report,
            scoring_id: a,
        });
        let id = s.save_attempt(&at).expect("saved");
        let mut other = report.clone();
        other.transition_w.iter_mut().for_each(|w| *w *= 0.5);
        rescored.push((id, other));
    }
    let refs: Vec<(i64, &fabco_learning::FeasibilityReport)> =
        rescored.iter().map(|(i, r)| (*i, r)).collect();
    s.record_scores(b, &refs).expect("rescored");
    let job = s
        .create_training_job(JobKind::Evaluation, "{}", "cpu")
        .expect("job");
    s.set_job_scoring(job, if policies_on_b { b } else { a })
        .expect("job scoring");
    s.end_training_job(job, JobState::Finished, None, Some("runs/eval"))
        .expect("end");
    (dir, s)
}

#[test]
fn a_report_on_a_store_scored_by_two_model_sets_says_which_w_the_policies_learned_from() {
    let (_dir, s) = store_scored_by(true);
    let table = fabco::results::table_one(&s)
        .expect("table")
        .expect("an evaluation job");
    let p = fabco::results::scoring_provenance(&s, Some(&table)).expect("provenance");
    assert!(p.differs(), "{p:?}");
    // The report's feasibility section, as `fabco report` prints it and writes feasibility.md.
    let md = fabco::results::study_tables(&s)
        .expect("tables")
        .feasibility_markdown();
    assert!(
        md.contains("trained on another scoring than the one shown"),
        "{md}"
    );
    assert!(
        md.contains("model set aaaaaaaaaaaa") && md.contains("model set bbbbbbbbbbbb"),
        "{md}"
    );
    assert!(md.contains("## Feasibility under the policies' scoring"), "{md}");
    let (_dir, same) = store_scored_by(false);
    let table = fabco::results::table_one(&same).expect("table").expect("job");
    let p = fabco::results::scoring_provenance(&same, Some(&table)).expect("provenance");
    assert!(!p.differs());
    let md = fabco::results::study_tables(&same)
        .expect("tables")
        .feasibility_markdown();
    assert!(md.contains("trained on the same scoring"), "{md}");
    assert!(!md.contains("## Feasibility under the policies' scoring"), "{md}");
}

#[test]
fn infeasibility_tags_are_kept_with_each_step_judged_or_not() {
    use fabco_hw::InfeasibilityKind;
    let (_dir, mut s, _p, session) = store_with_session();
    let (frames, demo) = take(5);
    let limits = fabco_hw::ArmLimits::of_bench(&BenchConfig::default_sim());
    let mut tags = limits.tag_poses(&demo.interface, Some(&demo.tracked));
    tags[3] = Some(InfeasibilityKind::Speed);
    tags[4] = None;
    let mut a = attempt(session.id, AttemptStatus::Redone, &frames, &demo);
    a.infeasibility_tags = Some(&tags);
    let judged = s.save_attempt(&a).expect("saved");
    let steps = s.demonstration_steps(judged).expect("steps");
    assert_eq!(steps.iter().map(|st| st.infeasibility).collect::<Vec<_>>(), tags);
    assert!(
        steps.iter().all(|st| st.infeasibility_judged),
        "feasible steps are judged too"
    );
    a.infeasibility_tags = None;
    let unjudged = s.save_attempt(&a).expect("saved");
    assert!(
        s.demonstration_steps(unjudged)
            .expect("steps")
            .iter()
            .all(|st| !st.infeasibility_judged)
    );
    let short = vec![None; demo.len() - 1];
    a.infeasibility_tags = Some(&short);
    let e = s
        .save_attempt(&a)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(e.contains("infeasibility tags"), "{e}");
}

#[test]
fn a_store_opened_read_only_reads_everything_writes_nothing_and_says_so() {
    let (dir, s, p, _) = store_with_session();
    drop(s);
    let path = dir.path().join("s.sqlite3");
    let before = std::fs::read(&path).expect("read");
    let mut ro = Store::open_read_only(&path).expect("read-only open");
    assert_eq!(ro.participants().expect("participants")[0].id, p.id);
    let err = ro.create_participant(&participant("P2")).expect_err("a write");
    assert!(matches!(err, StoreError::ReadOnly { .. }), "{err:?}");
    assert!(err.to_string().contains("is read-only"), "{err}");
    drop(ro);
    assert_eq!(
        std::fs::read(&path).expect("read"),
        before,
        "the store is unchanged"
    );
    let missing = Store::open_read_only(&dir.path().join("none.sqlite3")).expect_err("missing");
    assert!(missing.to_string().contains("no such store"), "{missing}");
    assert!(!dir.path().join("none.sqlite3").exists(), "nothing is created");
}
