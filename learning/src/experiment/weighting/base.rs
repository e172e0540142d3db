//! The lab's own demonstrations as the experiment's base (`--demonstrations-from STORE`): the
//! accepted demonstrations of a store, written once into the experiment folder
//! (`base-demonstrations.json`) and named in the design by their SHA-256, so that every cell
//! (on any machine) reads the same ones. The cells inject the habits into them
//! ([`fabco_hw::sim::inject_into_recorded`]) instead of asking synthetic demonstrators.

use std::path::Path;

use fabco_hw::Demonstration;
use serde::{Deserialize, Serialize};

use crate::digest::sha256_hex;
use crate::error::{LearningError, LearningResult};

/// The base file's name inside an experiment folder.
pub const BASE_FILE: &str = "base-demonstrations.json";

/// One recorded demonstration and whose it is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordedDemonstration {
    /// The participant's code.
    pub participant: String,
    /// The demonstration as stored.
    pub demonstration: Demonstration,
}

/// How many demonstrations of one participant the base holds.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordedParticipant {
    /// The participant's code.
    pub code: String,
    /// Accepted demonstrations of theirs.
    pub demonstrations: usize,
}

/// The base as the design names it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordedBase {
    /// Where the demonstrations came from (the store's path as given).
    pub source: String,
    /// SHA-256 of [`BASE_FILE`].
    pub sha256: String,
    /// The participants, in the file's order.
    pub participants: Vec<RecordedParticipant>,
}

fn invalid(reason: String) -> LearningError {
    LearningError::InvalidSetting {
        field: "demonstrations-from".into(),
        reason,
    }
}

/// The base file's text and the design's description of `demos`; no demonstration, or one
/// that does not validate, is an error (nothing is written: see [`save_base`]).
pub fn prepare_base(
    source: &str,
    demos: &[RecordedDemonstration],
) -> LearningResult<(RecordedBase, Vec<u8>)> {
    if demos.is_empty() {
        return Err(invalid(format!(
            "{source} has no accepted demonstrations to build the experiment on"
        )));
    }
    for (i, d) in demos.iter().enumerate() {
        d.demonstration.validate().map_err(|e| {
            invalid(format!(
                "demonstration {i} of {} in {source} is not usable: {e}",
                d.participant
            ))
        })?;
        if d.demonstration.len() < 3 {
            return Err(invalid(format!(
                "demonstration {i} of {} in {source} has {} steps; a scored demonstration needs at least 3",
                d.participant,
                d.demonstration.len()
            )));
        }
    }
    let text = serde_json::to_string(demos).map_err(|e| invalid(e.to_string()))?;
    let mut participants: Vec<RecordedParticipant> = Vec::new();
    for d in demos {
        match participants.iter_mut().find(|p| p.code == d.participant) {
            Some(p) => p.demonstrations += 1,
            None => participants.push(RecordedParticipant {
                code: d.participant.clone(),
                demonstrations: 1,
            }),
        }
    }
    Ok((
        RecordedBase {
            source: source.to_owned(),
            sha256: sha256_hex(text.as_bytes()),
            participants,
        },
        text.into_bytes(),
    ))
}

/// Write the base file's `text` into `dir` (created when missing).
pub fn save_base(dir: &Path, text: &[u8]) -> LearningResult<()> {
    std::fs::create_dir_all(dir).map_err(crate::error::io_err(dir))?;
    crate::error::write_atomically(&dir.join(BASE_FILE), text)
}

/// The demonstrations of `base` from `dir`; a file that is missing or has another digest is an
/// error naming it.
pub fn read_base(dir: &Path, base: &RecordedBase) -> LearningResult<Vec<RecordedDemonstration>> {
    let path = dir.join(BASE_FILE);
    let text = std::fs::read(&path).map_err(crate::error::io_err(&path))?;
    if sha256_hex(&text) != base.sha256 {
        return Err(invalid(format!(
            "{} is not the file the design names (its SHA-256 differs): copy the experiment folder whole",
            path.display()
        )));
    }
    serde_json::from_slice(&text).map_err(|e| LearningError::Malformed {
        path: path.display().to_string(),
        record: 0,
        reason: e.to_string(),
    })
}
