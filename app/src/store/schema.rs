//! The schema of the store and its migrations. `PRAGMA user_version` holds the version; each
//! migration runs in one transaction with the version bump, so a store is always at a
//! version this list names. Add a migration at the end; never edit one that has shipped.

use rusqlite::Connection;

use super::{StoreResult, classify};

/// Column names of a pose in the workspace frame as six numbers (m, rad; fixed-axis XYZ Euler).
pub(crate) const POSE6_COLUMNS: [&str; 6] = ["x_m", "y_m", "z_m", "rx_rad", "ry_rad", "rz_rad"];
/// Column names of a pose as position and unit quaternion (raw tracker frames).
pub(crate) const POSE7_COLUMNS: [&str; 7] = ["x_m", "y_m", "z_m", "qx", "qy", "qz", "qw"];
/// Column names of the per-axis feasibility residual (normalised pose units, no dimension).
pub(crate) const RESIDUAL_COLUMNS: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];
/// Column names of a TCP twist (m/s, rad/s).
pub(crate) const TWIST_COLUMNS: [&str; 6] =
    ["vx_mps", "vy_mps", "vz_mps", "wx_radps", "wy_radps", "wz_radps"];

fn prefixed(prefix: &str, cols: &[&str], ty: &str, nullable: bool) -> String {
    cols.iter()
        .map(|c| format!("{prefix}_{c} {ty}{}", if nullable { "" } else { " NOT NULL" }))
        .collect::<Vec<_>>()
        .join(",\n    ")
}

/// Migration 1: participants, models, sessions, demonstrations with frames and steps.
fn migration_1() -> String {
    format!(
        "
CREATE TABLE participants (
    id INTEGER PRIMARY KEY,
    code TEXT NOT NULL UNIQUE CHECK (length(trim(code)) > 0),
    name TEXT,
    notes TEXT NOT NULL DEFAULT '',
    -- The synthetic demonstrator that plays this participant on the simulated bench (its
    -- TOML), and its adapted traits after the latest demonstration (JSON).
    synthetic_profile_toml TEXT,
    synthetic_state_json TEXT,
    created_at_unix_s REAL NOT NULL
);
CREATE TABLE models (
    id INTEGER PRIMARY KEY,
    kind TEXT NOT NULL CHECK (kind IN ('idm', 'fdm', 'policy')),
    path TEXT NOT NULL,
    sha256 TEXT NOT NULL,
    config_json TEXT NOT NULL,
    made_by TEXT NOT NULL,
    created_at_unix_s REAL NOT NULL,
    UNIQUE (kind, sha256)
);
CREATE TABLE sessions (
    id INTEGER PRIMARY KEY,
    participant_id INTEGER NOT NULL REFERENCES participants(id),
    condition TEXT NOT NULL CHECK (condition IN ('with_feedback', 'without_feedback')),
    order_index INTEGER NOT NULL CHECK (order_index IN (1, 2)),
    demonstrations_target INTEGER NOT NULL CHECK (demonstrations_target > 0),
    bench TEXT NOT NULL,
    source TEXT NOT NULL,
    created_at_unix_s REAL NOT NULL,
    completed_at_unix_s REAL,
    UNIQUE (participant_id, condition)
);
CREATE TABLE demonstrations (
    id INTEGER PRIMARY KEY,
    session_id INTEGER NOT NULL REFERENCES sessions(id),
    attempt INTEGER NOT NULL CHECK (attempt > 0),
    accepted_index INTEGER CHECK (accepted_index > 0),
    status TEXT NOT NULL CHECK (status IN ('accepted', 'redone', 'rejected')),
    stop_reason TEXT NOT NULL,
    reject_reason TEXT,
    feedback_shown INTEGER NOT NULL CHECK (feedback_shown IN (0, 1)),
    recorded_at_unix_s REAL NOT NULL,
    decided_at_unix_s REAL NOT NULL,
    control_period_s REAL,
    tracking_stats_json TEXT,
    idm_model_id INTEGER REFERENCES models(id),
    fdm_model_id INTEGER REFERENCES models(id),
    sigma_w REAL,
    residual_norm TEXT,
    mean_w REAL,
    share_below_half REAL,
    insertion_outcome TEXT,
    UNIQUE (session_id, attempt),
    UNIQUE (session_id, accepted_index),
    CHECK ((status = 'accepted') = (accepted_index IS NOT NULL))
);
CREATE INDEX demonstrations_by_session ON demonstrations (session_id, status);
CREATE TABLE tracker_frames (
    demonstration_id INTEGER NOT NULL REFERENCES demonstrations(id),
    frame_index INTEGER NOT NULL,
    time_s REAL NOT NULL,
    {interface},
    {pipette},
    gripper_opening_m REAL,
    PRIMARY KEY (demonstration_id, frame_index)
) WITHOUT ROWID;
CREATE TABLE demonstration_steps (
    demonstration_id INTEGER NOT NULL REFERENCES demonstrations(id),
    step INTEGER NOT NULL,
    time_s REAL NOT NULL,
    {interface6},
    {pipette6},
    gripper_opening_m REAL NOT NULL,
    tracked INTEGER NOT NULL CHECK (tracked IN (0, 1)),
    -- Feasibility of the transition leaving this step (the last step: the one entering it).
    w REAL,
    valid INTEGER CHECK (valid IN (0, 1)),
    {residual},
    {action},
    PRIMARY KEY (demonstration_id, step)
) WITHOUT ROWID;
",
        interface = prefixed("interface", &POSE7_COLUMNS, "REAL", true),
        pipette = prefixed("pipette", &POSE7_COLUMNS, "REAL", true),
        interface6 = prefixed("interface", &POSE6_COLUMNS, "REAL", false),
        pipette6 = prefixed("pipette", &POSE6_COLUMNS, "REAL", false),
        residual = prefixed("residual", &RESIDUAL_COLUMNS, "REAL", true),
        action = prefixed("idm", &TWIST_COLUMNS, "REAL", true),
    )
}

/// Migration 2: NASA-TLX questionnaires, their ratings and pairwise choices, each committed
/// as it is given. A finished questionnaire is never changed: editing it makes a new version.
fn migration_2() -> String {
    "
CREATE TABLE questionnaires (
    id INTEGER PRIMARY KEY,
    participant_id INTEGER NOT NULL REFERENCES participants(id),
    condition TEXT NOT NULL CHECK (condition IN ('with_feedback', 'without_feedback')),
    version INTEGER NOT NULL CHECK (version > 0),
    scale TEXT NOT NULL CHECK (scale IN ('standard_0_100', 'paper_0_9_5')),
    pairs_offered INTEGER NOT NULL CHECK (pairs_offered IN (0, 1)),
    pair_seed INTEGER NOT NULL,
    started_at_unix_s REAL NOT NULL,
    finished_at_unix_s REAL,
    UNIQUE (participant_id, condition, version)
);
CREATE TABLE tlx_ratings (
    questionnaire_id INTEGER NOT NULL REFERENCES questionnaires(id),
    subscale TEXT NOT NULL,
    position INTEGER NOT NULL CHECK (position >= 0),
    value REAL NOT NULL,
    answered_at_unix_s REAL NOT NULL,
    PRIMARY KEY (questionnaire_id, subscale)
) WITHOUT ROWID;
-- Study-wide settings as key and JSON value (e.g. `questionnaire`: the scale and whether the
-- pairs are given for new questionnaires).
CREATE TABLE study_settings (
    key TEXT PRIMARY KEY,
    value_json TEXT NOT NULL
);
CREATE TABLE tlx_pair_choices (
    questionnaire_id INTEGER NOT NULL REFERENCES questionnaires(id),
    pair_index INTEGER NOT NULL CHECK (pair_index BETWEEN 0 AND 14),
    left_subscale TEXT NOT NULL,
    right_subscale TEXT NOT NULL,
    chosen TEXT NOT NULL CHECK (chosen IN (left_subscale, right_subscale)),
    answered_at_unix_s REAL NOT NULL,
    PRIMARY KEY (questionnaire_id, pair_index)
) WITHOUT ROWID;
"
    .to_owned()
}

/// Migration 3: training jobs the app ran (dynamics models, policies, evaluations), their
/// settings, every epoch's losses as it finished, where the models went, and every rollout of
/// an evaluation.
fn migration_3() -> String {
    "
CREATE TABLE training_jobs (
    id INTEGER PRIMARY KEY,
    kind TEXT NOT NULL CHECK (kind IN ('dynamics', 'policies', 'evaluation')),
    settings_json TEXT NOT NULL,
    backend TEXT NOT NULL,
    state TEXT NOT NULL
        CHECK (state IN ('running', 'finished', 'cancelled', 'failed', 'interrupted')),
    started_at_unix_s REAL NOT NULL,
    ended_at_unix_s REAL,
    message TEXT,
    -- The folder of the job's models, set only once they are complete (renamed into place).
    model_dir TEXT
);
CREATE TABLE training_epochs (
    job_id INTEGER NOT NULL REFERENCES training_jobs(id),
    -- Which network of the job: 'IDM', 'FDM', or a policy's name.
    model TEXT NOT NULL,
    epoch INTEGER NOT NULL CHECK (epoch > 0),
    epochs INTEGER NOT NULL CHECK (epochs >= epoch),
    train_loss REAL NOT NULL,
    val_loss REAL NOT NULL,
    is_best INTEGER NOT NULL CHECK (is_best IN (0, 1)),
    -- Seconds since the job started when the epoch finished.
    elapsed_s REAL NOT NULL,
    PRIMARY KEY (job_id, model, epoch)
) WITHOUT ROWID;
CREATE TABLE rollouts (
    job_id INTEGER NOT NULL REFERENCES training_jobs(id),
    participant TEXT NOT NULL,
    method TEXT NOT NULL,
    trial INTEGER NOT NULL CHECK (trial >= 0),
    -- Outcome label (success, missed_opening, touched_wall, too_tilted, timeout, safety_stop).
    outcome TEXT NOT NULL,
    -- The whole rollout (poses, requested and sent twists, outcome) as JSON.
    rollout_json TEXT NOT NULL,
    PRIMARY KEY (job_id, participant, method, trial)
) WITHOUT ROWID;
"
    .to_owned()
}

/// Version 4: a demonstration recorded by the real motion capture keeps the transform that
/// mapped Motive's frame to the robot base (JSON of `BaseFromMocap`; NULL for simulated ones).
fn migration_4() -> String {
    "ALTER TABLE demonstrations ADD COLUMN base_from_mocap_json TEXT;".to_owned()
}

/// Version 5: a session records its real bench: the arm's controller address (NULL on the
/// simulated bench) and the tracker behind its demonstrations. Sessions stored before keep
/// NULL there (not recorded), and their `bench` says "simulated" whatever the arm was; from
/// this version `bench` is the bench kind's id (`simulated`, `ur5e`, `imported`).
fn migration_5() -> String {
    "ALTER TABLE sessions ADD COLUMN arm_address TEXT;
ALTER TABLE sessions ADD COLUMN tracker TEXT;"
        .to_owned()
}

/// Version 6: every resampled step keeps its ground-truth tag when a synthetic demonstrator
/// injected a habit into it (`wrist_beyond_limit`, `leave_workspace`, `jump`, `acceleration`,
/// `pause`; NULL: a clean step, or a step recorded without tags).
fn migration_6() -> String {
    "ALTER TABLE demonstration_steps ADD COLUMN habit TEXT;".to_owned()
}

/// Version 7: scorings. A scoring is the IDM/FDM pair that made a w (the SHA-256 of both
/// models' weights and settings, and their model ids), sigma_w and the norm. Every scored
/// attempt names its bench scoring (`demonstrations.scoring_id`: the w the demonstrator was
/// shown, per step in `demonstration_steps`); `demonstration_scores` keeps every scoring of a
/// demonstration (the bench's and later ones, such as a policies job's with other models); a
/// policies or evaluation job names the scoring its policies were trained on. Attempts stored
/// before keep their model ids, sigma_w and norm as a scoring whose model-set digest is NULL
/// (not recorded).
fn migration_7() -> String {
    "
CREATE TABLE scorings (
    id INTEGER PRIMARY KEY,
    -- SHA-256 of the IDM's and FDM's weights and settings; NULL: not recorded.
    model_set_sha256 TEXT CHECK (model_set_sha256 IS NULL OR length(model_set_sha256) = 64),
    idm_model_id INTEGER REFERENCES models(id),
    fdm_model_id INTEGER REFERENCES models(id),
    -- NULL: not recorded (a dataset from elsewhere).
    sigma_w REAL CHECK (sigma_w IS NULL OR sigma_w > 0),
    residual_norm TEXT NOT NULL CHECK (residual_norm IN ('l1', 'l2')),
    model_dir TEXT,
    created_at_unix_s REAL NOT NULL
);
CREATE UNIQUE INDEX scorings_by_digest ON scorings (model_set_sha256, sigma_w, residual_norm)
    WHERE model_set_sha256 IS NOT NULL;
INSERT INTO scorings (idm_model_id, fdm_model_id, sigma_w, residual_norm, created_at_unix_s)
    SELECT DISTINCT idm_model_id, fdm_model_id, sigma_w, coalesce(residual_norm, 'l1'), 0
    FROM demonstrations WHERE mean_w IS NOT NULL OR sigma_w IS NOT NULL;
ALTER TABLE demonstrations ADD COLUMN scoring_id INTEGER REFERENCES scorings(id);
UPDATE demonstrations SET scoring_id = (
    SELECT s.id FROM scorings s
    WHERE s.idm_model_id IS demonstrations.idm_model_id AND s.fdm_model_id IS demonstrations.fdm_model_id
      AND s.sigma_w IS demonstrations.sigma_w AND s.residual_norm = coalesce(demonstrations.residual_norm, 'l1'))
WHERE mean_w IS NOT NULL OR sigma_w IS NOT NULL;
CREATE TABLE demonstration_scores (
    demonstration_id INTEGER NOT NULL REFERENCES demonstrations(id),
    scoring_id INTEGER NOT NULL REFERENCES scorings(id),
    mean_w REAL,
    share_below_half REAL,
    -- w per step as a JSON array (null where not finite), aligned with demonstration_steps.
    step_w_json TEXT NOT NULL,
    PRIMARY KEY (demonstration_id, scoring_id)
) WITHOUT ROWID;
INSERT INTO demonstration_scores (demonstration_id, scoring_id, mean_w, share_below_half, step_w_json)
    SELECT d.id, d.scoring_id, d.mean_w, d.share_below_half,
        (SELECT json_group_array(w) FROM
            (SELECT w FROM demonstration_steps s WHERE s.demonstration_id = d.id ORDER BY s.step))
    FROM demonstrations d WHERE d.scoring_id IS NOT NULL;
ALTER TABLE training_jobs ADD COLUMN scoring_id INTEGER REFERENCES scorings(id);
"
    .to_owned()
}

/// Version 8: every resampled step keeps its infeasibility tag, from the bench's limits at save
/// time: the limit the transition leaving the step breaks (`workspace`, `rotation_limit`,
/// `speed`, `acceleration`), `feasible` when it breaks none; NULL: not judged (stored before,
/// or without the bench's limits).
fn migration_8() -> String {
    "ALTER TABLE demonstration_steps ADD COLUMN infeasibility TEXT;".to_owned()
}

/// The newest schema this build knows.
pub const SCHEMA_VERSION: i64 = 8;

fn migrations() -> Vec<String> {
    vec![
        migration_1(),
        migration_2(),
        migration_3(),
        migration_4(),
        migration_5(),
        migration_6(),
        migration_7(),
        migration_8(),
    ]
}

/// Bring the store at `conn` to [`SCHEMA_VERSION`], one transaction per migration. The version
/// is read inside each write transaction, so two processes opening a new store at once do not
/// both apply the same migration (the second waits for the first, then sees it done).
pub(crate) fn migrate(conn: &Connection, path: &str) -> StoreResult<()> {
    let err = |e| classify(path, e);
    for (i, sql) in migrations().iter().enumerate() {
        let version = i as i64 + 1;
        conn.execute_batch("BEGIN IMMEDIATE").map_err(err)?;
        let applied = conn
            .query_row("PRAGMA user_version", [], |r| r.get::<_, i64>(0))
            .map(|current| version <= current);
        let result = match applied {
            Ok(true) => conn.execute_batch("COMMIT"),
            Ok(false) => conn
                .execute_batch(&format!("{sql}\nPRAGMA user_version = {version};\nCOMMIT;"))
                .inspect(|()| log::info!("store {path}: schema migrated to version {version}")),
            Err(e) => Err(e),
        };
        result.map_err(|e| {
            // Leave no half-applied migration behind (a failed batch keeps its transaction).
            let _ = conn.execute_batch("ROLLBACK");
            err(e)
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_schema_creates_in_memory() {
        let c = Connection::open_in_memory().expect("memory db");
        migrate(&c, ":memory:").expect("migrate");
        let v: i64 = c
            .query_row("PRAGMA user_version", [], |r| r.get(0))
            .expect("version");
        assert_eq!(v, SCHEMA_VERSION);
        // Running again changes nothing.
        migrate(&c, ":memory:").expect("migrate twice");
        let cols: i64 = c
            .query_row(
                "SELECT count(*) FROM pragma_table_info('demonstration_steps')",
                [],
                |r| r.get(0),
            )
            .expect("columns");
        assert_eq!(cols, 3 + 6 + 6 + 1 + 1 + 2 + 6 + 6 + 1 + 1);
    }

    #[test]
    fn a_store_of_schema_4_is_migrated_and_its_sessions_read_as_not_recorded() {
        let dir = tempfile::tempdir().expect("tmp");
        let path = dir.path().join("old.sqlite3");
        {
            let c = Connection::open(&path).expect("open");
            for (i, sql) in migrations().into_iter().take(4).enumerate() {
                c.execute_batch(&format!("BEGIN; {sql}\nPRAGMA user_version = {}; COMMIT;", i + 1))
                    .expect("old migration");
            }
            c.execute_batch(
                "INSERT INTO participants (code, created_at_unix_s) VALUES ('P1', 0);
                 INSERT INTO sessions (participant_id, condition, order_index, demonstrations_target, bench,
                     source, created_at_unix_s)
                 VALUES (1, 'with_feedback', 1, 3, 'simulated', 'teleoperation', 0);",
            )
            .expect("an old session");
        }
        let store = crate::store::Store::open(&path).expect("migrated");
        assert_eq!(store.schema_version().expect("version"), SCHEMA_VERSION);
        let s = store.session(1).expect("the old session");
        assert_eq!(s.bench.kind, crate::domain::BenchKind::Simulated);
        assert_eq!(s.bench.tracker, None, "not recorded before schema 5");
        assert_eq!(s.bench.arm_address, None);
        assert_eq!(s.source, "teleoperation");
    }
}
