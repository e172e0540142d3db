//! The report's tables as CSV, each written by `csv::Writer` from a `Serialize` row type whose
//! field names are the header.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::markdown::failures_text;
use super::{FeasibilityRow, SuccessCell, TransitionPoint};
use crate::condition::Condition;
use crate::error::{LearningResult, io_err};

/// Write `rows` as a CSV file at `path`.
pub(crate) fn write_rows<R: Serialize>(
    path: &Path,
    rows: impl IntoIterator<Item = R>,
) -> LearningResult<PathBuf> {
    let fail = |e: csv::Error| io_err(path)(e.into());
    let mut w = csv::Writer::from_path(path).map_err(fail)?;
    for r in rows {
        w.serialize(r).map_err(fail)?;
    }
    w.flush().map_err(io_err(path))?;
    Ok(path.to_path_buf())
}

#[derive(Serialize)]
struct Table1Row<'a> {
    participant: &'a str,
    method: &'a str,
    successes: usize,
    trials: usize,
    success_rate: f64,
    wilson_low: f64,
    wilson_high: f64,
    /// "timeout 3, touched_wall 2".
    failures: String,
}

/// `table1.csv`: one row per participant and method.
pub(super) fn table1(path: &Path, cells: &[SuccessCell]) -> LearningResult<PathBuf> {
    write_rows(
        path,
        cells.iter().map(|c| Table1Row {
            participant: &c.participant,
            method: c.method.slug(),
            successes: c.success.successes,
            trials: c.success.trials,
            success_rate: c.success.rate,
            wilson_low: c.success.low,
            wilson_high: c.success.high,
            failures: failures_text(c),
        }),
    )
}

#[derive(Serialize)]
struct FeasibilityCsvRow<'a> {
    participant: &'a str,
    condition: &'a str,
    /// 1-based, within the participant's condition.
    index: usize,
    mean_w: f64,
}

/// `feasibility.csv`: one row per demonstration.
pub(super) fn feasibility(path: &Path, rows: &[FeasibilityRow]) -> LearningResult<PathBuf> {
    write_rows(
        path,
        rows.iter().flat_map(|r| {
            Condition::BOTH.into_iter().flat_map(move |c| {
                r.values(c)
                    .iter()
                    .enumerate()
                    .map(move |(i, w)| FeasibilityCsvRow {
                        participant: &r.participant,
                        condition: c.as_str(),
                        index: i + 1,
                        mean_w: *w,
                    })
            })
        }),
    )
}

#[derive(Serialize)]
struct TransitionCsvRow {
    index: usize,
    mean_w_with_feedback: f64,
    sd_with_feedback: f64,
    participants_with_feedback: usize,
    mean_w_without_feedback: f64,
    sd_without_feedback: f64,
    participants_without_feedback: usize,
}

/// `transition.csv`: one row per demonstration index.
pub(super) fn transition(path: &Path, points: &[TransitionPoint]) -> LearningResult<PathBuf> {
    write_rows(
        path,
        points.iter().map(|p| TransitionCsvRow {
            index: p.index,
            mean_w_with_feedback: p.with_feedback.0,
            sd_with_feedback: p.with_feedback.1,
            participants_with_feedback: p.with_feedback.2,
            mean_w_without_feedback: p.without_feedback.0,
            sd_without_feedback: p.without_feedback.1,
            participants_without_feedback: p.without_feedback.2,
        }),
    )
}
