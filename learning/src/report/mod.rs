//! The study's report, written once: Table I (success per participant and method with 95 %
//! Wilson intervals and failure reasons), the feasibility of the demonstrations with vs without
//! feedback (per-demonstration mean w, mean ± SD, Welch's t-test), its transition over the
//! demonstrations, and the sentences that say which models scored w; as Markdown and CSV.
//!
//! Two adapters fill [`StudyTables`]: a simulated study's results in memory
//! (`StudyResults::tables`, in `crate::study`) and the app's store (`fabco::results`). The
//! transition figure is drawn by the app from [`StudyTables::transition`].

mod csv_files;
mod markdown;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::condition::Condition;
use crate::error::{LearningResult, io_err};
use crate::policy::Method;
use crate::stats::{Proportion, WelchTest, mean_sd, welch_t_test};

pub(crate) use csv_files::write_rows;
pub use markdown::{failures_text, mean_sd_text, success_text};

/// A cell of Table I: one participant's policy of one method over its trials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SuccessCell {
    /// Participant.
    pub participant: String,
    /// Method.
    pub method: Method,
    /// Success rate with its 95 % Wilson interval.
    pub success: Proportion,
    /// Failure reasons and counts.
    pub failures: Vec<(String, usize)>,
}

/// One participant's feasibility in both conditions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FeasibilityRow {
    /// Participant code.
    pub participant: String,
    /// Per-demonstration mean w of the demonstrations with feedback, in their order.
    pub with_feedback: Vec<f64>,
    /// The same without feedback.
    pub without_feedback: Vec<f64>,
    /// Welch's t-test (with − without); `None` with fewer than 2 on a side.
    pub welch: Option<WelchTest>,
}

impl FeasibilityRow {
    /// A participant's row from their per-demonstration mean w in each condition.
    pub fn new(participant: String, with_feedback: Vec<f64>, without_feedback: Vec<f64>) -> Self {
        Self {
            welch: welch_t_test(&with_feedback, &without_feedback),
            participant,
            with_feedback,
            without_feedback,
        }
    }

    /// The values of `condition`.
    pub fn values(&self, condition: Condition) -> &[f64] {
        match condition {
            Condition::WithFeedback => &self.with_feedback,
            Condition::WithoutFeedback => &self.without_feedback,
        }
    }

    /// Mean and SD of `condition`.
    pub fn side(&self, condition: Condition) -> (f64, f64) {
        mean_sd(self.values(condition))
    }
}

/// Rows per participant, in the order each first appears in `demonstrations` (participant,
/// condition, per-demonstration mean w, in demonstration order); participants without a value
/// are left out.
pub fn feasibility_rows<'a>(
    demonstrations: impl IntoIterator<Item = (&'a str, Condition, f64)>,
) -> Vec<FeasibilityRow> {
    let mut sides: Vec<(String, [Vec<f64>; 2])> = Vec::new();
    for (participant, condition, w) in demonstrations {
        let k = usize::from(condition == Condition::WithoutFeedback);
        match sides.iter_mut().find(|(p, _)| p == participant) {
            Some((_, s)) => s[k].push(w),
            None => {
                let mut s = [Vec::new(), Vec::new()];
                s[k].push(w);
                sides.push((participant.to_owned(), s));
            }
        }
    }
    sides
        .into_iter()
        .map(|(p, [with, without])| FeasibilityRow::new(p, with, without))
        .collect()
}

/// Mean w at one demonstration index across participants.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TransitionPoint {
    /// 1-based demonstration index within the condition.
    pub index: usize,
    /// With feedback: mean over participants, SD, participants.
    pub with_feedback: (f64, f64, usize),
    /// Without feedback: the same.
    pub without_feedback: (f64, f64, usize),
}

impl TransitionPoint {
    /// Mean, SD and participants of `condition`.
    pub fn side(&self, condition: Condition) -> (f64, f64, usize) {
        match condition {
            Condition::WithFeedback => self.with_feedback,
            Condition::WithoutFeedback => self.without_feedback,
        }
    }
}

/// The transition: at each index k, the k-th demonstration's mean w of every participant
/// who has one, per condition.
pub fn transition(rows: &[FeasibilityRow]) -> Vec<TransitionPoint> {
    let n = rows
        .iter()
        .map(|r| r.with_feedback.len().max(r.without_feedback.len()))
        .max()
        .unwrap_or(0);
    let at = |k: usize, condition: Condition| {
        let v: Vec<f64> = rows
            .iter()
            .filter_map(|r| r.values(condition).get(k).copied())
            .collect();
        let (m, sd) = mean_sd(&v);
        (m, sd, v.len())
    };
    (0..n)
        .map(|k| TransitionPoint {
            index: k + 1,
            with_feedback: at(k, Condition::WithFeedback),
            without_feedback: at(k, Condition::WithoutFeedback),
        })
        .collect()
}

/// A feasibility table beside the main one (the same demonstrations under another scoring).
#[derive(Debug, Clone, PartialEq)]
pub struct ExtraFeasibility {
    /// Its Markdown heading, without the `## `.
    pub title: String,
    /// Its rows.
    pub rows: Vec<FeasibilityRow>,
}

/// Everything of a study's report that both a simulated study and a store have.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StudyTables {
    /// What Table I's trials are, for its heading ("evaluation job 3", "seed 1, 4 trials per
    /// policy"); `None`: no Table I yet.
    pub table1_source: Option<String>,
    /// Table I's cells, a participant's methods together in the paper's order.
    pub table1: Vec<SuccessCell>,
    /// Which models scored w, a sentence each (a line starting `- ` is a list item).
    pub scoring_lines: Vec<String>,
    /// Where the main feasibility table's w comes from, for its heading ("as the bench scored
    /// them", "one scoring for the whole study").
    pub feasibility_source: String,
    /// The main feasibility table.
    pub feasibility: Vec<FeasibilityRow>,
    /// Tables beside it (the policies' scoring when it is not the one shown).
    pub extra_feasibility: Vec<ExtraFeasibility>,
}

impl StudyTables {
    /// The transition of the main feasibility table.
    pub fn transition(&self) -> Vec<TransitionPoint> {
        transition(&self.feasibility)
    }

    /// Write `table1.md` and `table1.csv` (when there is a Table I), `feasibility.md`,
    /// `feasibility.csv` (one row per demonstration), `transition.md` and `transition.csv` into
    /// `dir`; returns the files written.
    pub fn write(&self, dir: &Path) -> LearningResult<Vec<PathBuf>> {
        std::fs::create_dir_all(dir).map_err(io_err(dir))?;
        let mut written = Vec::new();
        let mut text = |name: &str, body: String| -> LearningResult<()> {
            let path = dir.join(name);
            std::fs::write(&path, body).map_err(io_err(&path))?;
            written.push(path);
            Ok(())
        };
        if self.table1_source.is_some() {
            text("table1.md", self.table1_markdown())?;
        }
        text("feasibility.md", self.feasibility_markdown())?;
        text("transition.md", self.transition_markdown())?;
        if self.table1_source.is_some() {
            written.push(csv_files::table1(&dir.join("table1.csv"), &self.table1)?);
        }
        written.push(csv_files::feasibility(
            &dir.join("feasibility.csv"),
            &self.feasibility,
        )?);
        written.push(csv_files::transition(
            &dir.join("transition.csv"),
            &self.transition(),
        )?);
        Ok(written)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_keep_the_order_of_first_appearance_and_the_transition_counts_each_index() {
        let rows = feasibility_rows([
            ("P2", Condition::WithoutFeedback, 0.2),
            ("P1", Condition::WithFeedback, 0.9),
            ("P2", Condition::WithFeedback, 0.8),
            ("P1", Condition::WithFeedback, 0.7),
            ("P2", Condition::WithoutFeedback, 0.4),
        ]);
        assert_eq!(
            rows.iter().map(|r| r.participant.as_str()).collect::<Vec<_>>(),
            ["P2", "P1"]
        );
        assert_eq!(rows[0].without_feedback, [0.2, 0.4]);
        assert_eq!(rows[1].with_feedback, [0.9, 0.7]);
        assert!(rows[1].without_feedback.is_empty() && rows[1].welch.is_none());
        let t = transition(&rows);
        assert_eq!(t.len(), 2);
        // Index 1 with feedback: P2's 0.8 and P1's 0.9.
        assert_eq!(t[0].with_feedback.2, 2);
        assert!((t[0].with_feedback.0 - 0.85).abs() < 1e-12);
        // Index 2 without feedback: only P2's 0.4 (one value has no SD).
        let (mean, sd, n) = t[1].without_feedback;
        assert!(
            (mean - 0.4).abs() < 1e-12 && sd.is_nan() && n == 1,
            "{mean} {sd} {n}"
        );
    }
}
