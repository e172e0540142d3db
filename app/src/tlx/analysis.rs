//! The workload table of the paper (its Table II): per subscale and condition the mean ± SD of
//! the ratings, raw and weighted TLX, and per row the paired t-test and the Wilcoxon
//! signed-rank test of "with feedback" against "without feedback" over the participants who
//! answered both. Values are reported on one scale (ratings given on the other are converted,
//! ends to ends).

use std::fmt::Write as _;

use fabco_learning::stats::{PairedTest, WilcoxonTest, mean_sd, paired_t_test, wilcoxon_signed_rank};
use serde::Serialize;

use super::{Subscale, TlxScale};
use crate::domain::Condition;
use crate::store::QuestionnaireRow;

/// One row of the table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WorkloadRow {
    /// A subscale's label, "Raw TLX" or "Weighted TLX".
    pub measure: String,
    /// Participants in each condition.
    pub n_with: usize,
    /// Participants without feedback.
    pub n_without: usize,
    /// Mean and SD with feedback.
    pub with_feedback: (f64, f64),
    /// Mean and SD without feedback.
    pub without_feedback: (f64, f64),
    /// Paired over participants with both (None: fewer than two pairs or no spread).
    pub paired_t: Option<PairedTest>,
    /// The same pairs, Wilcoxon signed-rank.
    pub wilcoxon: Option<WilcoxonTest>,
}

impl WorkloadRow {
    /// ((mean, SD), participants) with feedback (`true`) or without.
    pub fn side(&self, with_feedback: bool) -> ((f64, f64), usize) {
        if with_feedback {
            (self.with_feedback, self.n_with)
        } else {
            (self.without_feedback, self.n_without)
        }
    }
}

/// The finished, newest questionnaire per (participant, condition) of `all`.
pub fn newest_finished(all: &[QuestionnaireRow]) -> Vec<&QuestionnaireRow> {
    let mut out: Vec<&QuestionnaireRow> = Vec::new();
    for q in all.iter().filter(|q| q.finished_at_unix_s.is_some()) {
        match out
            .iter_mut()
            .find(|o| o.participant_id == q.participant_id && o.condition == q.condition)
        {
            Some(o) if o.version < q.version => *o = q,
            Some(_) => {}
            None => out.push(q),
        }
    }
    out
}

/// Which standard deviation the workload table reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SdKind {
    /// Divided by n − 1 (the sample SD).
    #[default]
    Sample,
    /// Divided by n (the population SD; what the paper's NASA-TLX table reproduces with).
    Population,
}

impl SdKind {
    /// "SD (n − 1)" / "SD (n)".
    pub fn label(self) -> &'static str {
        match self {
            Self::Sample => "SD (n − 1)",
            Self::Population => "SD (n)",
        }
    }
}

/// The workload table from finished questionnaires, reported on `scale` with the sample SD.
pub fn workload_table(all: &[QuestionnaireRow], scale: TlxScale) -> Vec<WorkloadRow> {
    workload_table_with(all, scale, SdKind::Sample)
}

/// [`workload_table`] with the SD of `sd`.
pub fn workload_table_with(all: &[QuestionnaireRow], scale: TlxScale, sd: SdKind) -> Vec<WorkloadRow> {
    let spread = |v: &[f64]| {
        let (m, s) = mean_sd(v);
        let n = v.len() as f64;
        match sd {
            SdKind::Sample => (m, s),
            SdKind::Population if v.len() == 1 => (m, 0.0),
            SdKind::Population => (m, s * ((n - 1.0) / n).sqrt()),
        }
    };
    // Each finished questionnaire's eight measures on `scale`, scored once: the six ratings,
    // raw TLX, weighted TLX (None without the pairs).
    let measures: Vec<(&QuestionnaireRow, [Option<f64>; 8])> = newest_finished(all)
        .into_iter()
        .filter_map(|q| {
            let ratings = q.ratings.complete().ok()?;
            let score = q.score().ok();
            let on = |v: f64| v / q.settings.scale.max_value() * scale.max_value();
            let mut m = [None; 8];
            for (k, r) in ratings.iter().enumerate() {
                m[k] = Some(r.value_on(scale));
            }
            m[6] = score.map(|s| on(s.raw));
            m[7] = score.and_then(|s| s.weighted).map(on);
            Some((q, m))
        })
        .collect();
    let names: Vec<String> = Subscale::ALL
        .iter()
        .map(|s| s.label().to_owned())
        .chain(["Raw TLX".to_owned(), "Weighted TLX".to_owned()])
        .collect();
    names
        .iter()
        .enumerate()
        .map(|(m, measure)| {
            let values = |c: Condition| -> Vec<(i64, f64)> {
                measures
                    .iter()
                    .filter(|(q, _)| q.condition == c)
                    .filter_map(|(q, values)| values[m].map(|v| (q.participant_id, v)))
                    .collect()
            };
            let with = values(Condition::WithFeedback);
            let without = values(Condition::WithoutFeedback);
            let (a, b): (Vec<f64>, Vec<f64>) = with
                .iter()
                .filter_map(|(p, v)| without.iter().find(|(q, _)| q == p).map(|(_, w)| (*v, *w)))
                .unzip();
            let only = |x: &[(i64, f64)]| x.iter().map(|(_, v)| *v).collect::<Vec<_>>();
            WorkloadRow {
                measure: measure.clone(),
                n_with: with.len(),
                n_without: without.len(),
                with_feedback: spread(&only(&with)),
                without_feedback: spread(&only(&without)),
                paired_t: paired_t_test(&a, &b),
                wilcoxon: wilcoxon_signed_rank(&a, &b),
            }
        })
        .collect()
}

/// The table as Markdown, in the paper's layout (one row per subscale, then raw and weighted).
pub fn workload_markdown(rows: &[WorkloadRow], scale: TlxScale) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| NASA-TLX ({}, max {}) | with feedback | without feedback | paired t | p | Wilcoxon W+ | p |",
        scale.name(),
        scale.max_value()
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    let ms = |((m, sd), n): ((f64, f64), usize)| {
        if n == 0 {
            "–".to_owned()
        } else {
            format!("{m:.2} ± {sd:.2} (n {n})")
        }
    };
    for r in rows {
        let (t, pt) = r.paired_t.map_or(("–".into(), "–".into()), |t| {
            (format!("{:.2}", t.t), format!("{:.4}", t.p_two_sided))
        });
        let (w, pw) = r.wilcoxon.map_or(("–".into(), "–".into()), |w| {
            (
                format!("{:.1}", w.w_plus),
                format!("{:.4}{}", w.p_two_sided, if w.exact { " (exact)" } else { "" }),
            )
        });
        let _ = writeln!(
            s,
            "| {} | {} | {} | {t} | {pt} | {w} | {pw} |",
            r.measure,
            ms(r.side(true)),
            ms(r.side(false))
        );
    }
    s
}

/// One CSV row per answer (every version, finished or not), as given.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnswerRow {
    /// Questionnaire row id.
    pub questionnaire_id: i64,
    /// Participant row id.
    pub participant_id: i64,
    /// with_feedback / without_feedback.
    pub condition: &'static str,
    /// Version of the questionnaire.
    pub version: i64,
    /// Scale name.
    pub scale: &'static str,
    /// "rating" or "pair".
    pub kind: &'static str,
    /// The subscale rated, or the pair as "left|right".
    pub item: String,
    /// Rating position on its scale (ratings only).
    pub position: Option<u8>,
    /// Rating value on its scale (ratings only).
    pub value: Option<f64>,
    /// The subscale chosen (pairs only).
    pub chosen: Option<&'static str>,
    /// True once the questionnaire was finished.
    pub finished: bool,
}

/// Every answer of every questionnaire.
pub fn answer_rows(all: &[QuestionnaireRow]) -> Vec<AnswerRow> {
    let mut out = Vec::new();
    for q in all {
        let base = |kind, item: String| AnswerRow {
            questionnaire_id: q.id,
            participant_id: q.participant_id,
            condition: q.condition.as_str(),
            version: q.version,
            scale: q.settings.scale.name(),
            kind,
            item,
            position: None,
            value: None,
            chosen: None,
            finished: q.finished_at_unix_s.is_some(),
        };
        for s in Subscale::ALL {
            if let Some(r) = q.ratings.0[s.index()] {
                out.push(AnswerRow {
                    position: Some(r.position),
                    value: Some(r.value()),
                    ..base("rating", s.key().to_owned())
                });
            }
        }
        for (p, c) in q.pairs.iter().zip(&q.choices) {
            if let Some(c) = c {
                out.push(AnswerRow {
                    chosen: Some(c.key()),
                    ..base("pair", format!("{}|{}", p.left.key(), p.right.key()))
                });
            }
        }
    }
    out
}
