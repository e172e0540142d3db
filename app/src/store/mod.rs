//! The study store: one SQLite file holding participants, sessions, every demonstration
//! attempt (raw tracker frames, resampled steps, feasibility per step, the decision), the
//! models that scored them, NASA-TLX questionnaires and the app's training jobs.
//!
//! Durability rules (see ARCHITECTURE.md): WAL with `synchronous=FULL` (a committed
//! transaction survives a kill and a power cut), foreign keys on, one transaction per
//! demonstration, committed before the UI says it is saved. A file that is not a SQLite
//! database, a store written by a newer schema, or a store locked by another process is
//! reported and never touched.

mod demonstrations;
mod models;
mod participants;
mod questionnaires;
mod schema;
mod scorings;
mod sessions;
mod study_import;
mod training_jobs;

use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use rusqlite::{Connection, OpenFlags};

pub use demonstrations::{DemonstrationRow, NewAttempt, ScoredBy, StepRow, StoredDemonstration};
pub use models::{ModelKind, ModelRow, NewModel};
pub use participants::{NewParticipant, ParticipantRow};
pub use questionnaires::{NextItem, QuestionnaireRow, QuestionnaireSettings};
pub use schema::SCHEMA_VERSION;
pub use scorings::{DemonstrationScore, NewScoring, ScoringRow};
pub use sessions::{SessionProgress, SessionRow};
pub use study_import::ImportSummary;
pub use training_jobs::{EpochRow, JobKind, JobState, TrainingJobRow};

/// A text column parsed into a domain type by its id; an unknown id is an error naming the
/// column and the value.
pub(crate) fn parse_text<T>(
    r: &rusqlite::Row<'_>,
    column: &str,
    parse: impl Fn(&str) -> Option<T>,
) -> rusqlite::Result<T> {
    let text: String = r.get(column)?;
    parse(&text).ok_or_else(|| unknown_text(column, &text))
}

/// [`parse_text`] for a nullable column (NULL reads as `None`).
pub(crate) fn parse_optional_text<T>(
    r: &rusqlite::Row<'_>,
    column: &str,
    parse: impl Fn(&str) -> Option<T>,
) -> rusqlite::Result<Option<T>> {
    match r.get::<_, Option<String>>(column)? {
        None => Ok(None),
        Some(text) => parse(&text).map(Some).ok_or_else(|| unknown_text(column, &text)),
    }
}

fn unknown_text(column: &str, text: &str) -> rusqlite::Error {
    rusqlite::Error::FromSqlConversionFailure(
        0,
        rusqlite::types::Type::Text,
        format!("unknown {column} `{text}`").into(),
    )
}

/// Errors of the store.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The file exists but is not a SQLite database (or is damaged).
    #[error(
        "{path} is not a FABCO study store (not a SQLite database, or damaged: {reason}); it was left untouched"
    )]
    NotAStore {
        /// The file.
        path: String,
        /// What SQLite or the header check said.
        reason: String,
    },
    /// Written by a newer FABCO.
    #[error(
        "{path} was written by a newer FABCO (store schema {found}, this build knows up to {known}); it was left untouched — use a newer build"
    )]
    NewerSchema {
        /// The file.
        path: String,
        /// Its schema version.
        found: i64,
        /// The newest this build knows.
        known: i64,
    },
    /// Another process holds the store.
    #[error(
        "{path} is locked by another process (is another FABCO app or `fabco study` writing to it?): {reason}"
    )]
    Locked {
        /// The file.
        path: String,
        /// SQLite's words.
        reason: String,
    },
    /// The store (or its folder) cannot be written: read-only media, a read-only mount, or
    /// no write permission. Commands that only read open it with [`Store::open_read_only`].
    #[error(
        "{path} is read-only ({reason}): this command writes to the store; copy it somewhere writable, or use a command that only reads (report, export)"
    )]
    ReadOnly {
        /// The file.
        path: String,
        /// What the file system said.
        reason: String,
    },
    /// A store opened read-only that a newer FABCO must upgrade first.
    #[error(
        "{path} has schema version {found}, older than this FABCO's {known}; it is read-only here, so it cannot be upgraded: open it writable once (any command) to upgrade it"
    )]
    NeedsUpgrade {
        /// The file.
        path: String,
        /// Its schema version.
        found: i64,
        /// This build's.
        known: i64,
    },
    /// A value the store refuses.
    #[error("invalid {what}: {reason}")]
    Invalid {
        /// What.
        what: String,
        /// Why.
        reason: String,
    },
    /// A row that should be there is not.
    #[error("{0} not found in the store")]
    NotFound(String),
    /// Creating the folder of the store failed.
    #[error("cannot create {path}: {source}")]
    Io {
        /// The folder.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// Anything else SQLite reports.
    #[error("store {path}: {source}")]
    Sqlite {
        /// The file.
        path: String,
        /// The cause.
        source: rusqlite::Error,
    },
}

/// Result of the store.
pub type StoreResult<T> = Result<T, StoreError>;

/// The first 16 bytes of every SQLite 3 database file.
const SQLITE_HEADER: &[u8; 16] = b"SQLite format 3\0";

/// How long a write waits for another process's transaction before reporting a lock.
const BUSY_TIMEOUT: Duration = Duration::from_millis(1500);

/// An open study store.
#[derive(Debug)]
pub struct Store {
    conn: Connection,
    path: PathBuf,
}

/// Seconds since the Unix epoch, now.
pub fn now_unix_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// The default location: `<user data dir>/fabco/study.sqlite3`
/// (`~/.local/share/fabco/study.sqlite3` on Linux).
pub fn default_store_path() -> PathBuf {
    dirs::data_dir()
        .unwrap_or_else(|| PathBuf::from("."))
        .join("fabco")
        .join("study.sqlite3")
}

impl Store {
    /// Open (or create) the store at `path`, migrating an older schema.
    pub fn open(path: &Path) -> StoreResult<Self> {
        check_header(path)?;
        match Self::open_writable(path) {
            // SQLite says "unable to open database file" on read-only media: say why.
            Err(e) if !matches!(e, StoreError::ReadOnly { .. }) => {
                Err(check_writable(path).err().unwrap_or(e))
            }
            other => other,
        }
    }

    /// [`Store::open`] past the header check.
    fn open_writable(path: &Path) -> StoreResult<Self> {
        let display = path.display().to_string();
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| StoreError::Io {
                path: dir.display().to_string(),
                source,
            })?;
        }
        let flags = OpenFlags::SQLITE_OPEN_READ_WRITE
            | OpenFlags::SQLITE_OPEN_CREATE
            | OpenFlags::SQLITE_OPEN_NO_MUTEX
            | OpenFlags::SQLITE_OPEN_URI;
        let conn = Connection::open_with_flags(path, flags).map_err(|e| classify(&display, e))?;
        let store = Self {
            conn,
            path: path.to_path_buf(),
        };
        store.configure()?;
        schema::migrate(&store.conn, &display)?;
        Ok(store)
    }

    /// Open an existing store for reading only, also on read-only media (an archived study, a
    /// folder mounted read-only): nothing is created, migrated or written. Writing through it
    /// fails. A store whose write-ahead log could not be read where it lies is opened as it was
    /// last checkpointed only when it has no log left to read.
    pub fn open_read_only(path: &Path) -> StoreResult<Self> {
        let display = path.display().to_string();
        if !path.is_file() {
            return Err(StoreError::Io {
                path: display,
                source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such store"),
            });
        }
        check_header(path)?;
        let flags =
            OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX | OpenFlags::SQLITE_OPEN_URI;
        let uri = |extra: &str| format!("file:{}?mode=ro{extra}", uri_path(path));
        // Reading the schema version is the first touch of the file: it fails here if the
        // store cannot be read this way.
        let try_open = |extra: &str| -> Result<(Connection, i64), rusqlite::Error> {
            let c = Connection::open_with_flags(uri(extra), flags)?;
            let version = c.query_row("PRAGMA user_version", [], |r| r.get::<_, i64>(0))?;
            Ok((c, version))
        };
        let (conn, version) = match try_open("") {
            Ok(c) => c,
            // On read-only media SQLite cannot make the shared-memory file a WAL store needs;
            // without a log to replay, the file itself is the whole store.
            Err(first) => {
                let wal = PathBuf::from(format!("{}-wal", path.display()));
                let log_left = std::fs::metadata(&wal).is_ok_and(|m| m.len() > 0);
                if log_left {
                    return Err(classify(&display, first));
                }
                try_open("&immutable=1").map_err(|e| classify(&display, e))?
            }
        };
        if version > SCHEMA_VERSION {
            return Err(StoreError::NewerSchema {
                path: display,
                found: version,
                known: SCHEMA_VERSION,
            });
        }
        if version < SCHEMA_VERSION {
            return Err(StoreError::NeedsUpgrade {
                path: display,
                found: version,
                known: SCHEMA_VERSION,
            });
        }
        Ok(Self {
            conn,
            path: path.to_path_buf(),
        })
    }

    /// Run `f` as one transaction: everything it writes is committed together, or nothing is
    /// when it fails (or the process dies before the commit). `save_attempt` inside it joins
    /// the batch's transaction.
    pub fn batch<T, E: From<StoreError>>(
        &mut self,
        f: impl FnOnce(&mut Self) -> Result<T, E>,
    ) -> Result<T, E> {
        self.conn
            .execute_batch("BEGIN IMMEDIATE")
            .map_err(|e| self.err(e))?;
        match f(self) {
            Ok(v) => {
                self.conn.execute_batch("COMMIT").map_err(|e| self.err(e))?;
                Ok(v)
            }
            Err(e) => {
                if let Err(rollback) = self.conn.execute_batch("ROLLBACK") {
                    log::warn!("{}: rolling back a failed batch: {rollback}", self.path.display());
                }
                Err(e)
            }
        }
    }

    fn configure(&self) -> StoreResult<()> {
        let c = &self.conn;
        c.busy_timeout(BUSY_TIMEOUT).map_err(|e| self.err(e))?;
        // Reading the schema version first touches the file: a damaged file fails here,
        // before anything is written to it.
        let version: i64 = c
            .query_row("PRAGMA user_version", [], |r| r.get(0))
            .map_err(|e| self.err(e))?;
        if version > SCHEMA_VERSION {
            return Err(StoreError::NewerSchema {
                path: self.path.display().to_string(),
                found: version,
                known: SCHEMA_VERSION,
            });
        }
        // Switching a new file to WAL needs it to itself; SQLite answers "busy" at once (without
        // the busy handler) while another process is opening it too, so try again a while.
        let deadline = std::time::Instant::now() + BUSY_TIMEOUT;
        let mode: String = loop {
            match c.query_row("PRAGMA journal_mode=WAL", [], |r| r.get(0)) {
                Ok(m) => break m,
                Err(rusqlite::Error::SqliteFailure(f, _))
                    if f.code == rusqlite::ErrorCode::DatabaseBusy
                        && std::time::Instant::now() < deadline =>
                {
                    std::thread::sleep(Duration::from_millis(10));
                }
                Err(e) => return Err(self.err(e)),
            }
        };
        if !mode.eq_ignore_ascii_case("wal") {
            return Err(StoreError::Invalid {
                what: "journal mode".into(),
                reason: format!("SQLite refused WAL (got {mode}); is the store on a network file system?"),
            });
        }
        c.pragma_update(None, "synchronous", "FULL")
            .map_err(|e| self.err(e))?;
        c.pragma_update(None, "foreign_keys", "ON")
            .map_err(|e| self.err(e))?;
        Ok(())
    }

    /// Where the store lives.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The schema version of the open store.
    pub fn schema_version(&self) -> StoreResult<i64> {
        self.conn
            .query_row("PRAGMA user_version", [], |r| r.get(0))
            .map_err(|e| self.err(e))
    }

    /// `PRAGMA integrity_check`: `Ok(())` when SQLite finds nothing wrong.
    pub fn integrity_check(&self) -> StoreResult<()> {
        let mut stmt = self
            .conn
            .prepare("PRAGMA integrity_check")
            .map_err(|e| self.err(e))?;
        let rows: Vec<String> = stmt
            .query_map([], |r| r.get(0))
            .map_err(|e| self.err(e))?
            .collect::<Result<_, _>>()
            .map_err(|e| self.err(e))?;
        if rows.len() == 1 && rows[0] == "ok" {
            Ok(())
        } else {
            Err(StoreError::NotAStore {
                path: self.path.display().to_string(),
                reason: rows.join("; "),
            })
        }
    }

    /// Changes whenever the store's contents may have: a write through this connection or a
    /// commit by another process. Screens that summarise the store recompute when it changes,
    /// not every frame.
    pub fn revision(&self) -> StoreResult<(u64, i64)> {
        let other: i64 = self
            .conn
            .query_row("PRAGMA data_version", [], |r| r.get(0))
            .map_err(|e| self.err(e))?;
        Ok((self.conn.total_changes(), other))
    }

    fn err(&self, e: rusqlite::Error) -> StoreError {
        classify(&self.path.display().to_string(), e)
    }
}

/// Refuse a file that exists, is not empty and does not start with SQLite's header.
/// `path` as a SQLite URI path (`%`, `?` and `#` escaped).
fn uri_path(path: &Path) -> String {
    let mut out = String::new();
    for c in path.display().to_string().chars() {
        match c {
            '%' => out.push_str("%25"),
            '?' => out.push_str("%3f"),
            '#' => out.push_str("%23"),
            c => out.push(c),
        }
    }
    out
}

/// Open `path` for a command that only reads: read-only when it exists (also on read-only
/// media; a store of an older schema is opened writable once, to upgrade it, as before), created
/// empty when it does not.
pub fn open_for_reading(path: &Path) -> StoreResult<Store> {
    if !path.exists() {
        return Store::open(path);
    }
    match Store::open_read_only(path) {
        Err(StoreError::NeedsUpgrade { .. }) => Store::open(path),
        other => other,
    }
}

/// An existing store that cannot be opened for writing is [`StoreError::ReadOnly`], named so
/// before SQLite's own "unable to open database file".
fn check_writable(path: &Path) -> StoreResult<()> {
    if !path.exists() {
        return Ok(());
    }
    match std::fs::OpenOptions::new().write(true).open(path) {
        Ok(_) => {}
        Err(e) if refuses_writes(&e) => {
            return Err(StoreError::ReadOnly {
                path: path.display().to_string(),
                reason: e.to_string(),
            });
        }
        Err(_) => {}
    }
    // SQLite writes its journal beside the file: a folder it cannot write is read-only too.
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        let probe = dir.join(format!(".fabco-write-probe-{}", std::process::id()));
        match std::fs::File::create(&probe) {
            Ok(_) => {
                let _ = std::fs::remove_file(&probe);
            }
            Err(e) if refuses_writes(&e) => {
                return Err(StoreError::ReadOnly {
                    path: path.display().to_string(),
                    reason: format!("its folder {}: {e}", dir.display()),
                });
            }
            Err(_) => {}
        }
    }
    Ok(())
}

/// The file system's "you may not write here" (read-only media or mount, no permission).
fn refuses_writes(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::ReadOnlyFilesystem | std::io::ErrorKind::PermissionDenied
    )
}

fn check_header(path: &Path) -> StoreResult<()> {
    use std::io::Read;
    let Ok(mut f) = std::fs::File::open(path) else {
        return Ok(()); // missing: created on open
    };
    let mut head = [0u8; 16];
    let mut got = 0;
    while got < head.len() {
        match f.read(&mut head[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) => {
                return Err(StoreError::NotAStore {
                    path: path.display().to_string(),
                    reason: e.to_string(),
                });
            }
        }
    }
    if got == 0 || (got == head.len() && &head == SQLITE_HEADER) {
        return Ok(());
    }
    Err(StoreError::NotAStore {
        path: path.display().to_string(),
        reason: "the file does not start with the SQLite header".into(),
    })
}

/// Map SQLite's error codes to the store's errors.
fn classify(path: &str, e: rusqlite::Error) -> StoreError {
    use rusqlite::ErrorCode;
    if let rusqlite::Error::SqliteFailure(f, msg) = &e {
        let reason = msg.clone().unwrap_or_else(|| f.to_string());
        match f.code {
            ErrorCode::NotADatabase | ErrorCode::DatabaseCorrupt => {
                return StoreError::NotAStore {
                    path: path.into(),
                    reason,
                };
            }
            ErrorCode::ReadOnly => {
                return StoreError::ReadOnly {
                    path: path.into(),
                    reason,
                };
            }
            ErrorCode::DatabaseBusy | ErrorCode::DatabaseLocked => {
                return StoreError::Locked {
                    path: path.into(),
                    reason,
                };
            }
            _ => {}
        }
    }
    StoreError::Sqlite {
        path: path.into(),
        source: e,
    }
}
