//! Errors of the learning layer.

use thiserror::Error;

/// Everything that can go wrong while loading data, training or loading models.
#[derive(Debug, Error)]
pub enum LearningError {
    /// File system error, with the path involved.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A data file is malformed.
    #[error("{path}: malformed data at record {record}: {reason}")]
    Malformed {
        /// The file.
        path: String,
        /// 1-based record number (0 for the header or the file as a whole).
        record: usize,
        /// What is wrong.
        reason: String,
    },
    /// A dimension does not match.
    #[error("wrong dimension for {what}: expected {expected}, got {got}")]
    Dimension {
        /// Which quantity.
        what: String,
        /// Expected size.
        expected: usize,
        /// Received size.
        got: usize,
    },
    /// Not enough data to do what was asked.
    #[error("not enough data: {0}")]
    NotEnoughData(String),
    /// A stored model could not be loaded.
    #[error("cannot load model {path}: {reason}")]
    Model {
        /// The file.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// A requested backend is not available.
    #[error("backend unavailable: {0}")]
    Backend(String),
    /// A setting is invalid.
    #[error("invalid setting `{field}`: {reason}")]
    InvalidSetting {
        /// The setting.
        field: String,
        /// Why.
        reason: String,
    },
    /// The caller stopped a training (or a collection) before it finished.
    #[error("random motion on the {arm} was not started: {reason}")]
    NoOperatorGo {
        /// The arm, in words.
        arm: String,
        /// Why (the operator ended it, or the caller cannot ask one).
        reason: String,
    },
    #[error("cancelled after epoch {after_epoch} of {epochs}")]
    Cancelled {
        /// The last epoch that finished (0: before the first).
        after_epoch: usize,
        /// Of how many.
        epochs: usize,
    },
    /// The bench failed while collecting data.
    #[error(transparent)]
    Hw(#[from] fabco_hw::HwError),
}

/// Result alias of the learning layer.
pub type LearningResult<T> = Result<T, LearningError>;

pub(crate) fn io_err(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> LearningError + '_ {
    move |source| LearningError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// Write `bytes` to `path` through a `.partial` file renamed into place, so a reader (or a run
/// killed half-way) never sees half a file.
pub(crate) fn write_atomically(path: &std::path::Path, bytes: &[u8]) -> LearningResult<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".partial");
    let tmp = std::path::PathBuf::from(tmp);
    std::fs::write(&tmp, bytes).map_err(io_err(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io_err(path))
}
