//! LeRobot v3 export and import: the layout LeRobot reads (files, features, totals, episode
//! ranges, stats), the per-frame feasibility equal to the store, the round trip store ->
//! dataset -> store, and damaged datasets refused before the store is touched.

use std::path::Path;

use fabco::domain::{AttemptStatus, Condition, StopReason};
use fabco::lerobot::columns::Table;
use fabco::lerobot::export::{EnvironmentState, ExportFilter, export_dataset};
use fabco::lerobot::features::{self as f, FEATURES, Info};
use fabco::lerobot::import::{ImportOptions, import_dataset};
use fabco::lerobot::read::read_dataset;
use fabco::lerobot::{EPISODES_FILE, TASKS_FILE};
use fabco::store::{NewAttempt, NewParticipant, ScoredBy, Store};
use fabco_hw::BenchConfig;

fn take(seed: u64) -> (Vec<fabco_hw::TrackerFrame>, fabco_hw::Demonstration) {
    crate::support::tracked_take(seed, (seed % 4) as usize)
}

/// A report with values that differ per step and per seed (no models needed).
fn report_for(demo: &fabco_hw::Demonstration, seed: u64) -> fabco_learning::FeasibilityReport {
    let n = demo.len() - 1;
    let transition_w: Vec<f64> = (0..n)
        .map(|t| 0.5 + 0.49 * ((t as f64 * 0.7 + seed as f64).sin()))
        .collect();
    let mut pose_w = transition_w.clone();
    pose_w.push(transition_w[n - 1]);
    fabco_learning::FeasibilityReport {
        residual: (0..n)
            .map(|t| [t as f64 * 1e-3 + seed as f64 * 1e-4; 6])
            .collect(),
        idm_actions: (0..n)
            .map(|t| std::array::from_fn(|k| (t as f64 * 0.01 + k as f64 * 0.003).sin() * 0.1))
            .collect(),
        valid: (0..n).map(|t| t != 3).collect(),
        transition_w,
        pose_w,
        scoring: test_scoring(),
    }
}

/// The scoring the test store's attempts name (a made-up model set).
fn test_scoring() -> fabco_learning::Scoring {
    fabco_learning::Scoring {
        model_set_sha256: "ab".repeat(32),
        sigma_w: 0.15,
        norm: fabco_learning::ResidualNorm::L1,
    }
}

/// Two participants, both conditions; per session 2 accepted, and in P1's sessions one redone
/// and one rejected attempt.
fn filled_store(dir: &Path) -> Store {
    let mut s = Store::open(&dir.join("s.sqlite3")).expect("open");
    let reg = |s: &mut Store, kind: fabco::store::ModelKind, hash: &str| {
        s.register_model(&fabco::store::NewModel {
            kind,
            path: format!("/models/{hash}.bpk"),
            sha256: hash.into(),
            config_json: "{}".into(),
            made_by: "test".into(),
        })
        .expect("register")
    };
    let idm = reg(&mut s, fabco::store::ModelKind::Idm, "idm-hash");
    let fdm = reg(&mut s, fabco::store::ModelKind::Fdm, "fdm-hash");
    let scoring_id = s
        .register_scoring(&fabco::store::NewScoring {
            scoring: &test_scoring(),
            idm_model_id: Some(idm),
            fdm_model_id: Some(fdm),
            model_dir: None,
        })
        .expect("scoring");
    let mut seed = 0u64;
    for code in ["P1", "P2"] {
        let p = s
            .create_participant(&NewParticipant {
                code: code.into(),
                name: None,
                notes: String::new(),
                synthetic_profile_toml: None,
            })
            .expect("participant");
        for condition in Condition::BOTH {
            let session = s
                .open_session(
                    p.id,
                    condition,
                    2,
                    &fabco::domain::BenchIdentity::simulated(),
                    "test",
                )
                .expect("session");
            let mut statuses = vec![AttemptStatus::Accepted, AttemptStatus::Accepted];
            if code == "P1" {
                statuses.insert(1, AttemptStatus::Redone);
                statuses.push(AttemptStatus::Rejected);
            }
            for status in statuses {
                seed += 1;
                let (frames, demo) = take(seed);
                let report = report_for(&demo, seed);
                let rejected = status == AttemptStatus::Rejected;
                s.save_attempt(&NewAttempt {
                    session_id: session.id,
                    status,
                    stop_reason: StopReason::Inserted,
                    reject_reason: rejected.then(|| "lost tracking".into()),
                    feedback_shown: condition.shows_feedback(),
                    recorded_at_unix_s: 1.0,
                    frames: &frames,
                    demonstration: (!rejected).then_some(&demo),
                    scored: (!rejected).then_some(ScoredBy {
                        report: &report,
                        scoring_id,
                    }),
                    insertion_outcome: Some(fabco::domain::OutcomeKind::Success),
                    synthetic_state_json: None,
                    tracking: demo.stats,
                    base_from_mocap: None,
                    habit_tags: None,
                    infeasibility_tags: None,
                })
                .expect("save");
            }
        }
    }
    s
}

/// Every exported demonstration of `s`, in export order (participant code, session, attempt).
fn exported_demos(s: &Store, accepted_only: bool) -> Vec<fabco::store::StoredDemonstration> {
    let mut parts = s.participants().expect("participants");
    parts.sort_by(|a, b| a.code.cmp(&b.code));
    let mut sessions = s.sessions().expect("sessions");
    sessions.sort_by_key(|x| x.order_index);
    let mut out = Vec::new();
    for p in &parts {
        for session in sessions.iter().filter(|x| x.participant_id == p.id) {
            for d in s.demonstrations(session.id).expect("demos") {
                let keep = d.status == AttemptStatus::Accepted
                    || (!accepted_only && d.status == AttemptStatus::Redone);
                if keep {
                    out.push(s.load_demonstration(d.id).expect("load"));
                }
            }
        }
    }
    out
}

/// The environment state of the simulated bench.
fn env() -> EnvironmentState {
    EnvironmentState::of_bench(&BenchConfig::default_sim())
}

fn f32_eq(a: f64, b: f64) -> bool {
    (a as f32).to_bits() == (b as f32).to_bits()
}

#[test]
fn the_dataset_has_lerobots_layout_and_the_stores_feasibility() {
    let dir = tempfile::tempdir().expect("tmp");
    let store = filled_store(dir.path());
    let out = dir.path().join("ds");
    let summary = export_dataset(&store, &ExportFilter::default(), &env(), &out).expect("export");
    // 2 participants x 2 sessions x 2 accepted + P1's 2 redone; rejected ones have no steps.
    assert_eq!(summary.episodes, 10);
    assert_eq!(summary.skipped_unscored, 0);
    for file in [
        "meta/info.json",
        "meta/stats.json",
        "meta/fabco.json",
        TASKS_FILE,
        EPISODES_FILE,
        "data/chunk-000/file-000.parquet",
    ] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    assert!(!dir.path().join("ds.partial").exists());
    let info: Info =
        serde_json::from_str(&std::fs::read_to_string(out.join("meta/info.json")).expect("info"))
            .expect("json");
    assert_eq!(info.codebase_version, "v3.0");
    assert_eq!(info.fps, 10);
    assert_eq!(info.total_episodes, 10);
    assert_eq!(info.total_tasks, 1);
    assert_eq!(info.splits["train"], "0:10");
    assert_eq!(info.features.len(), FEATURES.len());
    assert_eq!(
        info.features[f::STATE].names,
        Some(serde_json::json!(f::STATE_NAMES))
    );
    assert_eq!(info.features["index"].dtype, "int64");

    let demos = exported_demos(&store, false);
    let frames: usize = demos.iter().map(|d| d.steps.len()).sum();
    assert_eq!(info.total_frames as usize, frames);
    assert_eq!(summary.frames, frames);

    let data = Table::read(&out.join("data/chunk-000/file-000.parquet")).expect("data");
    assert_eq!(data.rows(), frames);
    let names = data.column_names();
    let expected: Vec<&str> = FEATURES.iter().map(|s| s.key).collect();
    assert_eq!(names, expected);
    let w = data.f64(f::FEASIBILITY).expect("w");
    let state = data.vectors(f::STATE, 12).expect("state");
    let action = data.vectors(f::ACTION, 6).expect("action");
    let action_valid = data.bool(f::ACTION_VALID).expect("action.valid");
    let environment = data.vectors(f::ENVIRONMENT_STATE, 7).expect("environment state");
    // LeRobot feeds every `observation.*` and `action*` feature to a policy: no bool there.
    for spec in FEATURES {
        let policy_facing = spec.key.starts_with("observation") || spec.key.starts_with("action");
        assert!(
            !(policy_facing && spec.dtype == f::Dtype::Bool),
            "{} is a bool a policy would see",
            spec.key
        );
    }
    assert!(
        !f::FEASIBILITY.starts_with("observation"),
        "w is not a policy input"
    );
    // The filled store's participants are people (no habit tags) whose steps were stored
    // without the arm's limits: both annotations say "not known" (-1), never a guess.
    let habit = data.i64(f::HABIT).expect("habit");
    let infeasibility = data.i64(f::INFEASIBILITY).expect("infeasibility");
    assert!(habit.iter().all(|h| *h == -1), "{habit:?}");
    assert!(infeasibility.iter().all(|k| *k == -1), "{infeasibility:?}");
    assert!(f::HABIT.starts_with("fabco.") && f::INFEASIBILITY.starts_with("fabco."));
    let valid = data.bool(f::FEASIBILITY_VALID).expect("valid");
    let index = data.i64("index").expect("index");
    let episode = data.i64("episode_index").expect("episode");
    let frame = data.i64("frame_index").expect("frame");
    let ts = data.f64("timestamp").expect("timestamp");
    let mut row = 0usize;
    for (e, d) in demos.iter().enumerate() {
        let n = d.steps.len();
        for (t, st) in d.steps.iter().enumerate() {
            assert_eq!(
                (episode[row], frame[row], index[row]),
                (e as i64, t as i64, row as i64)
            );
            assert!(f32_eq(w[row], st.w.expect("w")), "episode {e} frame {t}");
            assert!(f32_eq(ts[row], t as f64 / 10.0));
            assert!(f32_eq(state[row * 12], st.interface[0]) && f32_eq(state[row * 12 + 11], st.pipette[5]));
            assert_eq!(valid[row], st.valid.expect("valid"));
            assert_eq!(action_valid[row], t + 1 < n);
            if t + 1 < n {
                let a = st.idm_action.expect("label");
                assert!((0..6).all(|k| f32_eq(action[row * 6 + k], a[k])));
            } else {
                // The last frame holds the action before it, as LeRobot's recorders do.
                assert_eq!(action[row * 6..row * 6 + 6], action[(row - 1) * 6..row * 6]);
            }
            assert!((0..7).all(|k| f32_eq(environment[row * 7 + k], env().0[k])));
            row += 1;
        }
    }

    let episodes = Table::read(&out.join(EPISODES_FILE)).expect("episodes");
    assert_eq!(episodes.rows(), 10);
    let from = episodes.i64("dataset_from_index").expect("from");
    let to = episodes.i64("dataset_to_index").expect("to");
    let length = episodes.i64("length").expect("length");
    let mut acc = 0i64;
    for (e, d) in demos.iter().enumerate() {
        assert_eq!(
            (from[e], to[e], length[e]),
            (acc, acc + d.steps.len() as i64, d.steps.len() as i64)
        );
        acc += d.steps.len() as i64;
    }
    let status = episodes.strings("status").expect("status");
    assert_eq!(
        status.iter().filter(|s| s.as_deref() == Some("redone")).count(),
        2
    );
    let mean = episodes.f64("mean_feasibility").expect("mean");
    for (e, d) in demos.iter().enumerate() {
        assert!((mean[e] - d.row.mean_w.expect("mean_w")).abs() < 1e-12);
    }
    let participant = episodes.strings("participant").expect("participant");
    assert_eq!(participant[0].as_deref(), Some("P1"));
    assert_eq!(participant[9].as_deref(), Some("P2"));
    // Per-episode statistics, as LeRobot keeps them.
    assert!(episodes.has("stats/fabco.feasibility/q50") && episodes.has("stats/action/count"));

    let tasks = Table::read(&out.join(TASKS_FILE)).expect("tasks");
    assert_eq!(tasks.strings("task").expect("task")[0].as_deref(), Some(f::TASK));
    assert!(tasks.metadata()["pandas"].contains(r#""index_columns":["task"]"#));

    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("meta/stats.json")).expect("stats"))
            .expect("json");
    let ws = &stats[f::FEASIBILITY];
    assert_eq!(ws["count"], serde_json::json!([frames]));
    let stored_w: Vec<f64> = w.clone();
    let mean_w = stored_w.iter().sum::<f64>() / frames as f64;
    assert!((ws["mean"][0].as_f64().expect("mean") - mean_w).abs() < 1e-9);
    for key in ["min", "max", "std", "q01", "q10", "q50", "q90", "q99"] {
        assert!(ws[key][0].is_f64(), "{key}");
    }
    assert_eq!(stats[f::STATE]["q99"].as_array().map(Vec::len), Some(12));
}

#[test]
fn filters_choose_participants_conditions_and_accepted_only() {
    let dir = tempfile::tempdir().expect("tmp");
    let store = filled_store(dir.path());
    let count = |filter: ExportFilter, name: &str| {
        export_dataset(&store, &filter, &env(), &dir.path().join(name)).map(|s| s.episodes)
    };
    assert_eq!(
        count(
            ExportFilter {
                accepted_only: true,
                ..ExportFilter::default()
            },
            "a"
        )
        .expect("a"),
        8
    );
    assert_eq!(
        count(
            ExportFilter {
                participants: vec!["P1".into()],
                condition: Some(Condition::WithFeedback),
                accepted_only: false,
                min_feasibility: None,
            },
            "b"
        )
        .expect("b"),
        3
    );
    // --min-feasibility keeps the episodes whose mean w reaches it, and refuses a bound
    // outside [0, 1] before writing anything.
    let means: Vec<f64> = exported_demos(&store, false)
        .iter()
        .map(|d| d.row.mean_w.expect("mean w"))
        .collect();
    let mut sorted = means.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let kept = means.iter().filter(|w| **w >= median).count();
    assert!(kept > 0 && kept < means.len(), "a bound that splits the episodes");
    let cut = ExportFilter {
        min_feasibility: Some(median),
        ..ExportFilter::default()
    };
    let s = export_dataset(&store, &cut, &env(), &dir.path().join("w")).expect("w");
    assert_eq!((s.episodes, s.below_min_feasibility), (kept, means.len() - kept));
    let episodes = Table::read(&dir.path().join("w").join(EPISODES_FILE)).expect("episodes");
    assert!(
        episodes
            .f64("mean_feasibility")
            .expect("mean")
            .iter()
            .all(|w| *w >= median)
    );
    for bad in [-0.1, 1.5, f64::NAN] {
        let filter = ExportFilter {
            min_feasibility: Some(bad),
            ..ExportFilter::default()
        };
        let err = count(filter, "bad").expect_err("out of range");
        assert!(err.to_string().contains("outside [0, 1]"), "{err}");
        assert!(!dir.path().join("bad").exists() && !dir.path().join("bad.partial").exists());
    }
    let err = count(
        ExportFilter {
            participants: vec!["P9".into()],
            ..ExportFilter::default()
        },
        "c",
    )
    .expect_err("unknown participant");
    assert!(err.to_string().contains("no participant `P9`"), "{err}");
    // A non-empty folder is refused and left as it was.
    std::fs::create_dir_all(dir.path().join("d")).expect("mkdir");
    std::fs::write(dir.path().join("d/keep.txt"), "mine").expect("write");
    let err = count(ExportFilter::default(), "d").expect_err("non-empty");
    assert!(err.to_string().contains("not empty"), "{err}");
    assert_eq!(
        std::fs::read_to_string(dir.path().join("d/keep.txt")).expect("read"),
        "mine"
    );
    assert_eq!(std::fs::read_dir(dir.path().join("d")).expect("ls").count(), 1);
}

#[test]
fn export_then_import_gives_the_same_demonstrations_and_w() {
    let dir = tempfile::tempdir().expect("tmp");
    let store = filled_store(dir.path());
    let out = dir.path().join("ds");
    export_dataset(&store, &ExportFilter::default(), &env(), &out).expect("export");
    let dataset = read_dataset(&out).expect("read");
    assert_eq!(dataset.episodes.len(), 10);
    let mut back = Store::open(&dir.path().join("back.sqlite3")).expect("open");
    let summary = import_dataset(&mut back, &dataset, &ImportOptions::default()).expect("import");
    assert_eq!(
        (summary.participants, summary.sessions, summary.accepted),
        (2, 4, 8)
    );

    let a = exported_demos(&store, false);
    let b = exported_demos(&back, false);
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.row.status, y.row.status);
        assert_eq!(x.row.feedback_shown, y.row.feedback_shown);
        assert_eq!(x.row.insertion_outcome, y.row.insertion_outcome);
        assert_eq!(x.row.sigma_w, y.row.sigma_w);
        assert_eq!(x.steps.len(), y.steps.len());
        for (s, t) in x.steps.iter().zip(&y.steps) {
            assert!((s.time_s - t.time_s).abs() < 1e-9);
            assert!(
                (0..6).all(|k| f32_eq(s.interface[k], t.interface[k]) && f32_eq(s.pipette[k], t.pipette[k]))
            );
            assert!(f32_eq(s.w.expect("w"), t.w.expect("w")));
            assert_eq!(s.valid, t.valid);
            assert_eq!(s.tracked, t.tracked);
            assert!(f32_eq(s.gripper_opening_m, t.gripper_opening_m));
            let (r, q) = (s.residual.expect("r"), t.residual.expect("r"));
            assert!((0..6).all(|k| f32_eq(r[k], q[k])));
            match (s.idm_action, t.idm_action) {
                (Some(u), Some(v)) => assert!((0..6).all(|k| f32_eq(u[k], v[k]))),
                (None, None) => {}
                other => panic!("labels differ: {other:?}"),
            }
        }
        // Mean w is recomputed from the stored w, so it matches to float32 rounding.
        assert!((x.row.mean_w.expect("m") - y.row.mean_w.expect("m")).abs() < 1e-6);
    }
    let codes: Vec<String> = back
        .participants()
        .expect("p")
        .into_iter()
        .map(|p| p.code)
        .collect();
    assert_eq!(codes, ["P1", "P2"]);
    // The models that scored them come along by hash.
    let hashes: Vec<String> = back.models().expect("m").into_iter().map(|m| m.sha256).collect();
    assert_eq!(hashes, ["idm-hash", "fdm-hash"]);

    // Exporting the imported store again gives the same frames, bit for bit.
    let again = dir.path().join("again");
    export_dataset(&back, &ExportFilter::default(), &env(), &again).expect("export again");
    let d1 = Table::read(&out.join("data/chunk-000/file-000.parquet")).expect("d1");
    let d2 = Table::read(&again.join("data/chunk-000/file-000.parquet")).expect("d2");
    for spec in FEATURES {
        let (u, v) = (
            d1.vectors(spec.key, spec.width).or_else(|_| d1.f64(spec.key)),
            d2.vectors(spec.key, spec.width).or_else(|_| d2.f64(spec.key)),
        );
        match (u, v) {
            (Ok(u), Ok(v)) => assert!(
                u.iter().zip(&v).all(|(p, q)| p.to_bits() == q.to_bits()) && u.len() == v.len(),
                "{}",
                spec.key
            ),
            _ => assert_eq!(
                d1.bool(spec.key).expect("bool"),
                d2.bool(spec.key).expect("bool"),
                "{}",
                spec.key
            ),
        }
    }

    // Importing the same participants again is refused before anything is written.
    let before = back.all_demonstrations().expect("all").len();
    let err = import_dataset(&mut back, &dataset, &ImportOptions::default()).expect_err("duplicate");
    assert!(err.to_string().contains("already in the store"), "{err}");
    assert_eq!(back.all_demonstrations().expect("all").len(), before);
    // With a prefix it goes in beside them.
    let s = import_dataset(
        &mut back,
        &dataset,
        &ImportOptions {
            code_prefix: "lab2-".into(),
            ..ImportOptions::default()
        },
    )
    .expect("prefixed");
    assert_eq!(s.participants, 2);
}

/// Rewrite one column of the data file through `edit`.
fn damage(out: &Path, what: &str) {
    let path = out.join("data/chunk-000/file-000.parquet");
    match what {
        "truncate" => {
            let bytes = std::fs::read(&path).expect("read");
            std::fs::write(&path, &bytes[..bytes.len() / 2]).expect("write");
        }
        "version" => {
            let p = out.join("meta/info.json");
            let text = std::fs::read_to_string(&p)
                .expect("info")
                .replace("\"v3.0\"", "\"v2.1\"");
            std::fs::write(&p, text).expect("write");
        }
        "state-width" => {
            let p = out.join("meta/info.json");
            let mut info: Info =
                serde_json::from_str(&std::fs::read_to_string(&p).expect("info")).expect("json");
            info.features.get_mut(f::STATE).expect("state").shape = vec![7];
            std::fs::write(&p, serde_json::to_string(&info).expect("json")).expect("write");
        }
        "no-episodes" => std::fs::remove_file(out.join(EPISODES_FILE)).expect("rm"),
        "nan-state" | "short-episode" | "bool-w" | "former-names" => {
            let t = Table::read(&path).expect("data");
            let mut c = fabco::lerobot::columns::Columns::default();
            let keep = if what == "short-episode" {
                t.rows() - 1
            } else {
                t.rows()
            };
            for spec in FEATURES {
                // An export from before the annotations left `observation.` / `action.`.
                let key = match f::FORMER_NAMES.iter().find(|(new, _)| *new == spec.key) {
                    Some((_, old)) if what == "former-names" => *old,
                    _ => spec.key,
                };
                match (spec.dtype, spec.width) {
                    (f::Dtype::Bool, _) => c.bool(key, t.bool(spec.key).expect("b")[..keep].to_vec()),
                    (f::Dtype::Int64, _) => c.i64(
                        key,
                        t.i64(spec.key).expect("i")[..keep]
                            .iter()
                            .map(|v| Some(*v))
                            .collect(),
                    ),
                    (f::Dtype::Float32, 1) if what == "bool-w" && spec.key == f::FEASIBILITY => {
                        c.bool(spec.key, vec![true; keep]);
                    }
                    (f::Dtype::Float32, 1) => c.f32(
                        key,
                        t.f64(spec.key).expect("f")[..keep]
                            .iter()
                            .map(|v| *v as f32)
                            .collect(),
                    ),
                    (f::Dtype::Float32, w) => {
                        let mut v: Vec<f32> = t.vectors(spec.key, w).expect("v")[..keep * w]
                            .iter()
                            .map(|v| *v as f32)
                            .collect();
                        if what == "nan-state" && spec.key == f::STATE {
                            v[40 * 12 + 1] = f32::NAN;
                        }
                        c.f32_vectors(key, w, v);
                    }
                }
            }
            c.write(&path, std::collections::HashMap::new()).expect("rewrite");
        }
        _ => unreachable!(),
    }
}

#[test]
fn damaged_datasets_are_refused_with_a_reason_and_the_store_keeps_its_data() {
    let dir = tempfile::tempdir().expect("tmp");
    let store = filled_store(dir.path());
    let mut target = Store::open(&dir.path().join("t.sqlite3")).expect("open");
    target
        .create_participant(&NewParticipant {
            code: "keep".into(),
            name: None,
            notes: String::new(),
            synthetic_profile_toml: None,
        })
        .expect("p");
    for (k, (what, says)) in [
        ("truncate", "parquet"),
        ("version", "codebase_version `v2.1`"),
        ("state-width", "12 values"),
        ("no-episodes", "no episodes parquet"),
        ("nan-state", "the state is not finite"),
        ("short-episode", "the episodes table says"),
        ("bool-w", "not a number"),
    ]
    .into_iter()
    .enumerate()
    {
        let out = dir.path().join(format!("ds{k}"));
        export_dataset(&store, &ExportFilter::default(), &env(), &out).expect("export");
        damage(&out, what);
        let err = read_dataset(&out).expect_err(what);
        assert!(err.to_string().contains(says), "{what}: {err}");
    }
    // A dataset exported before the annotations were renamed reads with its w and flags.
    let (now, before) = (dir.path().join("now"), dir.path().join("before"));
    export_dataset(&store, &ExportFilter::default(), &env(), &now).expect("export");
    export_dataset(&store, &ExportFilter::default(), &env(), &before).expect("export");
    damage(&before, "former-names");
    let old = Table::read(&before.join("data/chunk-000/file-000.parquet")).expect("data");
    assert!(old.has("observation.feasibility") && !old.has(f::FEASIBILITY));
    let (now, before) = (
        read_dataset(&now).expect("now"),
        read_dataset(&before).expect("before"),
    );
    assert_eq!(now.episodes.len(), before.episodes.len());
    for (a, b) in now.episodes.iter().zip(&before.episodes) {
        let (wa, wb) = (
            a.feasibility.as_ref().expect("w"),
            b.feasibility.as_ref().expect("w"),
        );
        assert_eq!(wa.pose_w, wb.pose_w, "w read under its former name");
    }
    // A dataset from elsewhere without w needs models to score it; nothing is written.
    let out = dir.path().join("foreign");
    export_dataset(&store, &ExportFilter::default(), &env(), &out).expect("export");
    let mut dataset = read_dataset(&out).expect("read");
    dataset.episodes[3].feasibility = None;
    let err = import_dataset(&mut target, &dataset, &ImportOptions::default()).expect_err("no w");
    assert!(err.to_string().contains("--models"), "{err}");
    assert_eq!(codes_of(&target), ["keep"]);
    assert!(target.all_demonstrations().expect("d").is_empty());
    assert!(target.models().expect("m").is_empty());
    // A failure half-way (the last episode's feasibility does not fit its steps; every episode
    // before it is written first) leaves nothing of the dataset: the import is one transaction.
    let mut dataset = read_dataset(&out).expect("read");
    let last = dataset.episodes.len() - 1;
    if let Some(report) = dataset.episodes[last].feasibility.as_mut() {
        report.pose_w.pop();
    }
    let err = import_dataset(&mut target, &dataset, &ImportOptions::default()).expect_err("half-way");
    assert!(err.to_string().contains("feasibility has"), "{err}");
    assert_eq!(
        codes_of(&target),
        ["keep"],
        "participants of a failed import stayed"
    );
    assert!(target.all_demonstrations().expect("d").is_empty());
    assert!(target.models().expect("m").is_empty());
    assert!(target.sessions().expect("s").is_empty());
    // The store still takes the whole dataset afterwards.
    let dataset = read_dataset(&out).expect("read");
    let summary = import_dataset(&mut target, &dataset, &ImportOptions::default()).expect("import");
    assert_eq!(
        target.all_demonstrations().expect("d").len(),
        dataset.episodes.len()
    );
    assert!(summary.participants > 0);
}

fn codes_of(store: &Store) -> Vec<String> {
    store
        .participants()
        .expect("participants")
        .into_iter()
        .map(|p| p.code)
        .collect()
}
